"""Maps and netCDF files of the node fields of a Landlab raster grid.

Functions
---------
hillshade
    Shaded relief of a 2-D elevation array, in [0, 1].
plot_lava_map
    Hillshade in grey with a lava field coloured on top; optionally a PNG.
write_fields_netcdf
    Node fields to a netCDF file through xarray, written safely (temporary
    file in the same folder, then renamed).

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg
canvas; :mod:`matplotlib.pyplot` is never imported, so nothing here opens a
window or changes the global backend.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np

__all__ = ["hillshade", "plot_lava_map", "write_fields_netcdf", "FIELD_ATTRS"]

#: Units and long names of the fields of the public contract (DESIGN section
#: 2), used when neither the caller nor the grid says better.
FIELD_ATTRS = {
    "topographic__elevation": {
        "units": "m",
        "long_name": "Land surface topographic elevation",
    },
    "lava__thickness": {
        "units": "m",
        "long_name": "Lava above the ground at the node, liquid and solid",
    },
    "lava_surface__temperature": {
        "units": "degC",
        "long_name": "Temperature of the lava's top surface",
    },
    "lava__mean_temperature": {
        "units": "degC",
        "long_name": "Thickness-averaged temperature of the lava",
    },
    "lava__max_thickness": {
        "units": "m",
        "long_name": "Largest lava thickness seen so far",
    },
    "lava__arrival_time": {
        "units": "s",
        "long_name": "First time the lava thickness passed the threshold",
    },
    "lava_deposit__thickness": {
        "units": "m",
        "long_name": "Thickness of solidified lava",
    },
}


def hillshade(z, dx, azimuth=315.0, altitude=45.0):
    """Shaded relief of an elevation array, lit by a distant source.

    Rows of ``z`` run along +y (south to north, as in Landlab's node order),
    columns along +x (west to east).

    Parameters
    ----------
    z : array_like of float, shape (n_rows, n_cols)
        Elevation (m). NaN propagates to the neighbouring shades.
    dx : float or (float, float)
        Node spacing (m), or ``(dy, dx)`` when they differ; > 0.
    azimuth : float, optional
        Direction the light comes from, in degrees clockwise from north
        (+y); the default 315 lights from the north-west.
    altitude : float, optional
        Angle of the light above the horizon, in degrees, in [0, 90].

    Returns
    -------
    ndarray of float, shape (n_rows, n_cols)
        The cosine of the angle between the surface normal and the light,
        clipped to [0, 1]: 1 faces the light, 0 is in shadow.

    Raises
    ------
    ValueError
        If ``z`` is not 2-D with at least 2 nodes each way, or ``dx``,
        ``azimuth`` or ``altitude`` is out of range.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.io.maps import hillshade
    >>> flat = hillshade(np.zeros((3, 3)), 1.0, altitude=30.0)
    >>> bool(np.allclose(flat, 0.5))
    True
    >>> ramp = np.tile(np.arange(4.0), (3, 1))  # rises toward the east
    >>> bool((hillshade(ramp, 1.0, azimuth=90.0) < hillshade(ramp, 1.0, azimuth=270.0)).all())
    True
    """
    z = np.asarray(z, dtype=float)
    if z.ndim != 2 or min(z.shape) < 2:
        raise ValueError(f"z: expected a 2-D array at least 2 x 2, got shape {z.shape}")
    spacing = np.broadcast_to(np.asarray(dx, dtype=float), (2,))
    if not (np.all(np.isfinite(spacing)) and np.all(spacing > 0.0)):
        raise ValueError(f"dx: must be > 0 and finite, got {dx!r}")
    if not np.isfinite(azimuth):
        raise ValueError(f"azimuth: must be finite, got {azimuth!r}")
    if not (np.isfinite(altitude) and 0.0 <= altitude <= 90.0):
        raise ValueError(f"altitude: must be in [0, 90] degrees, got {altitude!r}")

    dz_dy, dz_dx = np.gradient(z, spacing[0], spacing[1])
    az = np.deg2rad(azimuth)
    alt = np.deg2rad(altitude)
    light = np.array([np.sin(az) * np.cos(alt), np.cos(az) * np.cos(alt), np.sin(alt)])
    # Unit normal (-dz/dx, -dz/dy, 1) / norm, dotted with the light.
    shade = (-dz_dx * light[0] - dz_dy * light[1] + light[2]) / np.sqrt(
        1.0 + dz_dx**2 + dz_dy**2
    )
    return np.clip(shade, 0.0, 1.0)


def _node_array(grid, name):
    """The node field ``name`` of ``grid`` as a 2-D (rows, cols) array."""
    if name not in grid.at_node:
        raise ValueError(
            f"field: {name!r} is not a node field of the grid "
            f"(it has {sorted(grid.at_node.keys())})"
        )
    return np.asarray(grid.at_node[name]).reshape(grid.shape)


def _check_raster(grid):
    shape = getattr(grid, "shape", None)
    if shape is None or len(shape) != 2 or int(np.prod(shape)) != grid.number_of_nodes:
        raise ValueError("grid: expected a landlab RasterModelGrid")


def _grid_units(grid, name):
    """Units the grid records for a node field, or None if unknown."""
    try:
        units = grid.at_node.units[name]
    except (AttributeError, KeyError):
        return None
    return None if units in (None, "", "?", "-") else str(units)


def _field_attrs(grid, name, attrs=None):
    """``{"units": ..., "long_name": ...}`` for a node field.

    Looked up in ``attrs`` (either ``{"units", "long_name"}`` dicts, or a
    component's ``_info`` whose ``doc`` becomes the long name), then the
    units the grid records, then :data:`FIELD_ATTRS`, then defaults.
    """
    entry = dict((attrs or {}).get(name) or {})
    known = FIELD_ATTRS.get(name, {})
    units = entry.get("units") or _grid_units(grid, name) or known.get("units") or "1"
    long_name = (
        entry.get("long_name")
        or entry.get("doc")
        or known.get("long_name")
        or name.replace("__", " ").replace("_", " ")
    )
    return {"units": str(units), "long_name": " ".join(str(long_name).split())}


def _coordinates(grid):
    """1-D x and y of the raster's columns and rows (m)."""
    x = np.asarray(grid.x_of_node, dtype=float).reshape(grid.shape)[0, :]
    y = np.asarray(grid.y_of_node, dtype=float).reshape(grid.shape)[:, 0]
    return x, y


#: Temporary files are ``.<name>.tmp-<pid>-<random><suffix>`` beside ``<name>``.
TEMPORARY_TAG = ".tmp-"


def _temporary_sibling(path, suffix=".tmp"):
    """A fresh hidden name in the same folder as ``path``, carrying the
    writer's process id, so that a later run can tell a stray temporary file
    left by a killed process (:func:`remove_stale_temporaries`)."""
    path = Path(path)
    return path.with_name(
        f".{path.name}{TEMPORARY_TAG}{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")


def _process_alive(pid):
    """Whether a process with this id runs on this machine."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    except OSError:
        return False
    return True


def remove_stale_temporaries(paths, *, any_owner=False):
    """Remove the temporary files that writes of ``paths`` left behind when
    their process was killed (SIGKILL, power loss) before renaming them.

    Parameters
    ----------
    paths : iterable of path
        Files whose temporary siblings to look for.
    any_owner : bool, optional
        Remove them whatever process made them (the caller holds the
        folder's lock, so no live writer can own them); by default only
        those of processes that no longer run, and those of the format
        before the process id was in the name.

    Returns
    -------
    list of pathlib.Path
        The files removed.
    """
    import re

    removed = []
    for path in paths:
        path = Path(path)
        folder = path.parent
        if not folder.is_dir():
            continue
        new = re.compile(re.escape(f".{path.name}{TEMPORARY_TAG}") + r"(\d+)-[0-9a-f]{8}")
        old = re.compile(re.escape(f".{path.name}.") + r"[0-9a-f]{12}(\.\w+)?$")
        for entry in folder.iterdir():
            name = entry.name
            if not name.startswith(f".{path.name}."):
                continue
            match = new.match(name)
            if match:
                stale = any_owner or not _process_alive(int(match.group(1)))
            else:
                stale = bool(old.match(name))
            if stale and entry.is_file():
                try:
                    entry.unlink()
                except FileNotFoundError:
                    continue
                removed.append(entry)
    return removed


def _safe_write(path, write, suffix=".tmp"):
    """Call ``write(tmp)`` on a temporary sibling of ``path``, then rename it.

    The temporary file is removed if ``write`` fails, so a failed write
    leaves neither a partial ``path`` nor a stray file. ``suffix`` is the
    temporary file's extension, for writers that choose a format from it.
    """
    path = Path(path)
    tmp = _temporary_sibling(path, suffix)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        raise
    return path


def plot_lava_map(
    grid,
    field="lava__thickness",
    ax=None,
    path=None,
    title=None,
    *,
    cmap="inferno",
    attrs=None,
    dpi=150,
    where=None,
    vmin=None,
    vmax=None,
):
    """Map of a lava field over the hillshaded topography.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        A raster grid with the node fields ``topographic__elevation`` and
        ``field``.
    field : str, optional
        The node field to colour; it is drawn where it is > 0 and masked
        (transparent) elsewhere, NaN included.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; by default a new figure (Agg canvas) is made.
    path : str or os.PathLike, optional
        If given, the figure is saved there as a PNG (safe write: temporary
        file in the same folder, then renamed).
    title : str, optional
        Title of the axes; by default the field's long name.
    cmap : str or matplotlib.colors.Colormap, optional
        Colour map of the lava field.
    attrs : dict, optional
        Units and long names by field name (see :func:`write_fields_netcdf`),
        for the colour bar's label.
    dpi : int, optional
        Resolution of the saved PNG.
    where : array_like of bool, optional
        The nodes to colour (node order or the grid's shape); by default
        those where ``field`` is > 0. Pass ``np.isfinite(values)`` for a
        field such as an arrival time, whose 0 is a value.
    vmin, vmax : float, optional
        Range of the colour map; by default that of the coloured values
        (from 0 for a field in m).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (``ax.figure`` is the figure).

    Raises
    ------
    ValueError
        If the grid is not a raster or lacks one of the fields.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    _check_raster(grid)
    z = _node_array(grid, "topographic__elevation").astype(float)
    values = _node_array(grid, field).astype(float)
    meta = _field_attrs(grid, field, attrs)

    if ax is None:
        fig = Figure(figsize=(7.0, 6.0), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
    fig = ax.figure

    x, y = _coordinates(grid)
    dx = float(x[1] - x[0]) if x.size > 1 else float(grid.dx)
    dy = float(y[1] - y[0]) if y.size > 1 else float(grid.dy)
    extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)

    shade = hillshade(np.where(np.isfinite(z), z, np.nanmin(z)), (dy, dx))
    ax.imshow(
        shade, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=extent,
        interpolation="nearest",
    )

    if where is None:
        shown = values > 0.0
    else:
        shown = np.asarray(where, dtype=bool).reshape(values.shape) & np.isfinite(values)
    lava = np.ma.masked_where(~shown, values)
    if lava.count():
        low, high = float(lava.min()), float(lava.max())
        if meta["units"] == "m" or high <= low:
            low = min(0.0, low)  # thicknesses read from zero
    else:
        low, high = 0.0, 1.0
    vmin = low if vmin is None else float(vmin)
    vmax = high if vmax is None else float(vmax)
    if not vmax > vmin:
        vmax = vmin + 1.0
    image = ax.imshow(
        lava, cmap=cmap, vmin=vmin, vmax=vmax, origin="lower", extent=extent,
        interpolation="nearest", alpha=0.9,
    )
    bar = fig.colorbar(image, ax=ax, shrink=0.85)
    bar.set_label(f"{field} ({meta['units']})")

    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(meta["long_name"] if title is None else title)

    if path is not None:
        _safe_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi))
    return ax
