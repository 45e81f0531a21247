"""Pictures of a time series written by :class:`~landlab_lava.io.netcdf.NetCDFWriter`.

Functions
---------
grid_from_output
    The raster grid of a series file, with the fields of one slice.
render_maps
    PNG maps of lava thickness, surface temperature and arrival time over a
    hillshade, at one slice.
render_animation
    A GIF of the lava thickness over time.

Files are written next to the series (``<stem>_thickness.png``,
``<stem>_surface_temperature.png``, ``<stem>_arrival_time.png``,
``<stem>_thickness.gif``), each under a temporary name and then renamed.
Figures use the Agg canvas; :mod:`matplotlib.pyplot` is not used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .maps import _safe_write, hillshade, plot_lava_map
from .netcdf import open_output

__all__ = ["grid_from_output", "render_maps", "render_animation", "MAPS"]

#: The maps :func:`render_maps` draws: file suffix, field, colour map, title.
MAPS = (
    ("thickness", "lava__thickness", "YlOrRd", "Lava thickness"),
    ("surface_temperature", "lava_surface__temperature", "inferno",
     "Lava surface temperature"),
    ("arrival_time", "lava__arrival_time", "viridis_r", "Lava arrival time"),
)


def grid_from_output(ds, slice=-1):
    """The raster grid of a series, with the node fields of one slice.

    Parameters
    ----------
    ds : xarray.Dataset
        A series opened with :func:`~landlab_lava.io.netcdf.open_output`.
    slice : int, optional
        Index of the time slice (default the last).

    Returns
    -------
    landlab.RasterModelGrid
        Node status from the file where it has one; the elevation of closed
        nodes is NaN (so a hillshade ignores NODATA values).
    """
    from landlab import RasterModelGrid
    from landlab.grid.nodestatus import NodeStatus

    x = np.asarray(ds["x"].values, dtype=float)
    y = np.asarray(ds["y"].values, dtype=float)
    dx = float(x[1] - x[0]) if x.size > 1 else 1.0
    dy = float(y[1] - y[0]) if y.size > 1 else 1.0
    grid = RasterModelGrid((y.size, x.size), xy_spacing=(dx, dy),
                           xy_of_lower_left=(float(x[0]), float(y[0])))
    if "status_at_node" in ds:
        grid.status_at_node[:] = np.asarray(ds["status_at_node"].values)
    at = ds.isel(time=slice) if "time" in ds.dims else ds
    for name, var in at.data_vars.items():
        if var.dims == ("y", "x"):
            values = np.asarray(var.values, dtype=float).ravel().copy()
            grid.add_field(name, values, at="node", units=var.attrs.get("units", "-"))
    if "topographic__elevation" in grid.at_node:
        grid.at_node["topographic__elevation"][grid.status_at_node == NodeStatus.CLOSED] = np.nan
    return grid


def _attrs(ds):
    return {name: {"units": var.attrs.get("units", "1"),
                   "long_name": var.attrs.get("long_name", name)}
            for name, var in ds.data_vars.items()}


def _check(ds, path):
    if "time" not in ds.dims or ds.sizes["time"] == 0:
        raise ValueError(f"{Path(path).name} holds no complete time slice")
    if "topographic__elevation" not in ds:
        raise ValueError(f"{Path(path).name} has no topographic__elevation to shade")


def render_maps(path, slice=-1, dpi=150):
    """Draw PNG maps of one slice of a series file next to it.

    Parameters
    ----------
    path : str or os.PathLike
        The series file (``<stem>.nc``).
    slice : int, optional
        Index of the time slice (default the last).
    dpi : int, optional
        Resolution of the PNGs.

    Returns
    -------
    list of pathlib.Path
        The PNGs written: ``<stem>_thickness.png``,
        ``<stem>_surface_temperature.png``, ``<stem>_arrival_time.png``
        (those whose field is in the file).

    Raises
    ------
    ValueError
        If the file holds no complete slice or no elevation.
    FileNotFoundError
        If there is no file at ``path``.
    """
    path = Path(path)
    written = []
    with open_output(path) as ds:
        _check(ds, path)
        time = float(ds["time"].values[slice])
        grid = grid_from_output(ds, slice)
        attrs = _attrs(ds)
    for suffix, field, cmap, title in MAPS:
        if field not in grid.at_node:
            continue
        values = grid.at_node[field]
        where = np.isfinite(values) if field == "lava__arrival_time" else None
        target = path.with_name(f"{path.stem}_{suffix}.png")
        plot_lava_map(grid, field, path=target, title=f"{title} at t = {time:.4g} s",
                      cmap=cmap, attrs=attrs, dpi=dpi, where=where)
        written.append(target)
    return written


def render_animation(path, field="lava__thickness", fps=5, max_frames=100, dpi=100):
    """Draw a GIF of a field over time next to a series file.

    Parameters
    ----------
    path : str or os.PathLike
        The series file (``<stem>.nc``).
    field : str, optional
        The node field to animate (default the lava thickness).
    fps : float, optional
        Frames per second of the GIF.
    max_frames : int, optional
        At most this many frames: the slices are subsampled evenly (the last
        one always shown).
    dpi : int, optional
        Resolution of the frames.

    Returns
    -------
    pathlib.Path
        The GIF written, ``<stem>_<suffix>.gif`` (``<stem>_thickness.gif``
        for the thickness).

    Raises
    ------
    ValueError
        If the file holds no complete slice, or not ``field``.
    """
    from matplotlib.animation import PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not (isinstance(max_frames, int) and max_frames >= 1):
        raise ValueError(f"max_frames: expected an integer >= 1, got {max_frames!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps: must be a number > 0, got {fps!r}")
    path = Path(path)
    suffix, cmap = next(((s, c) for s, f, c, _ in MAPS if f == field), (field, "YlOrRd"))
    target = path.with_name(f"{path.stem}_{suffix}.gif")
    with open_output(path) as ds:
        _check(ds, path)
        if field not in ds:
            raise ValueError(f"{path.name} has no field {field!r}")
        n = ds.sizes["time"]
        frames = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
        grid = grid_from_output(ds, -1)
        values = np.asarray(ds[field].isel(time=frames).values, dtype=float)
        times = np.asarray(ds["time"].values[frames], dtype=float)
        units = ds[field].attrs.get("units", "1")
        long_name = ds[field].attrs.get("long_name", field)

    z = grid.at_node["topographic__elevation"].reshape(grid.shape)
    x = grid.x_of_node.reshape(grid.shape)[0, :]
    y = grid.y_of_node.reshape(grid.shape)[:, 0]
    extent = (x[0] - grid.dx / 2, x[-1] + grid.dx / 2, y[0] - grid.dy / 2, y[-1] + grid.dy / 2)
    finite = np.isfinite(z)
    shade = hillshade(np.where(finite, z, np.nanmin(z) if finite.any() else 0.0),
                      (grid.dy, grid.dx))
    shown = np.isfinite(values) & (values > 0)
    vmax = float(values[shown].max()) if shown.any() else 1.0

    fig = Figure(figsize=(6.0, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent,
              interpolation="nearest")
    image = ax.imshow(np.ma.masked_where(~shown[0], values[0]), cmap=cmap, vmin=0.0,
                      vmax=vmax, origin="lower", extent=extent, interpolation="nearest",
                      alpha=0.9)
    bar = fig.colorbar(image, ax=ax, shrink=0.85)
    bar.set_label(f"{field} ({units})")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    title = ax.set_title("")

    writer = PillowWriter(fps=fps)

    def draw(tmp):
        with writer.saving(fig, str(tmp), dpi):
            for k in range(len(frames)):
                image.set_data(np.ma.masked_where(~shown[k], values[k]))
                title.set_text(f"{long_name}\nt = {times[k]:.4g} s")
                writer.grab_frame()

    _safe_write(target, draw, suffix=".gif")
    return target

