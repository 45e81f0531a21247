"""Digital elevation models onto Landlab raster grids.

Functions
---------
read_esri_ascii
    An ESRI ASCII grid through :func:`landlab.io.esri_ascii.loads`, NODATA
    nodes closed.
read_netcdf_dem
    A netCDF DEM: a Landlab file (``landlab.io.netcdf.from_netcdf``) or a
    CF raster with 1-D ``x``/``y`` coordinates.
read_sample_dem
    matplotlib's sample DEM ``jacksboro_fault_dem.npz``, in metres.
crop_grid
    A window of a grid, as a new grid with the same node status.

Every function returns a :class:`landlab.RasterModelGrid` with the node
field ``topographic__elevation`` (m). Nodes without data (NODATA, NaN) are
closed, so the solver sees them as walls, never as terrain at -9999 m.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from landlab import RasterModelGrid
from landlab.grid.nodestatus import NodeStatus

__all__ = ["read_esri_ascii", "read_netcdf_dem", "read_sample_dem", "crop_grid",
           "SAMPLE_DEM", "METRES_PER_DEGREE"]

#: File name of matplotlib's sample DEM (Jacksboro fault, Tennessee, USA).
SAMPLE_DEM = "jacksboro_fault_dem.npz"

#: Metres per degree of latitude (the value matplotlib's hillshading example uses).
METRES_PER_DEGREE = 111200.0

_FIELD = "topographic__elevation"


def _close_missing(grid, nodata=None):
    """Close the nodes whose elevation is NaN or ``nodata``."""
    z = grid.at_node[_FIELD]
    missing = ~np.isfinite(z)
    if nodata is not None:
        missing |= z == nodata
    if missing.any():
        grid.status_at_node[missing] = NodeStatus.CLOSED
    if not (grid.status_at_node == NodeStatus.CORE).any():
        raise ValueError("the DEM has no core node with data")
    return grid


def read_esri_ascii(path, nodata=None):
    """Read an ESRI ASCII DEM onto the nodes of a raster grid.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.asc`` file.
    nodata : float, optional
        The value that marks missing data; by default the file's
        ``NODATA_VALUE`` (if any). Those nodes, and NaN ones, are closed
        with ``grid.set_nodata_nodes_to_closed``.

    Returns
    -------
    landlab.RasterModelGrid
        With ``topographic__elevation`` at nodes; the cell centres of the
        file are the nodes of the grid.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the file is not a valid ESRI ASCII grid.

    Examples
    --------
    >>> import os, tempfile
    >>> from landlab_lava.io.dem import read_esri_ascii
    >>> text = '''NCOLS 4
    ... NROWS 4
    ... XLLCENTER 0.0
    ... YLLCENTER 0.0
    ... CELLSIZE 10.0
    ... NODATA_VALUE -9999
    ... 1 2 3 4
    ... 5 6 -9999 8
    ... 9 10 11 12
    ... 13 14 15 16
    ... '''
    >>> path = os.path.join(tempfile.mkdtemp(), "dem.asc")
    >>> with open(path, "w") as stream:
    ...     _ = stream.write(text)
    >>> grid = read_esri_ascii(path)
    >>> grid.at_node["topographic__elevation"].reshape(grid.shape)[2].tolist()  # row 0: south
    [5.0, 6.0, -9999.0, 8.0]
    >>> grid.status_at_node.reshape(grid.shape)[2]  # NODATA: closed (4)
    array([1, 0, 4, 1], dtype=uint8)
    """
    from landlab.io import esri_ascii

    path = Path(path)
    text = path.read_text()
    try:
        info = esri_ascii.parse(text)
        grid = esri_ascii.loads(text, at="node", name=_FIELD)
    except (esri_ascii.EsriAsciiError, ValueError, TypeError) as error:
        raise ValueError(f"{path.name} is not a valid ESRI ASCII grid: {error}") from None
    if nodata is None:
        nodata = info.get("nodata_value")
    z = grid.at_node[_FIELD]
    if nodata is not None:
        grid.set_nodata_nodes_to_closed(z, nodata)
    return _close_missing(grid, nodata)


def read_netcdf_dem(path, variable=_FIELD):
    """Read a DEM from a netCDF file.

    Two layouts are understood: a Landlab file (global attribute
    ``grid_type``, read with :func:`landlab.io.netcdf.from_netcdf`, node
    status kept), and a CF raster: a 2-D variable on dims ``(y, x)`` with
    1-D, evenly spaced coordinates ``x`` and ``y`` in metres (node
    positions; ``y`` may decrease, as in image order). A variable on
    ``(time, y, x)`` (a :class:`~landlab_lava.io.netcdf.NetCDFWriter`
    series) gives its last slice.

    Parameters
    ----------
    path : str or os.PathLike
        The netCDF file.
    variable : str, optional
        The elevation variable; for a Landlab file the node field's name.

    Returns
    -------
    landlab.RasterModelGrid

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the variable is missing or the layout is not understood.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {str(path)!r}")
    with xr.open_dataset(path) as ds:
        landlab_file = "grid_type" in ds.attrs and f"at_node:{variable}" in ds.variables
        if not landlab_file:
            if variable not in ds.variables:
                names = sorted(str(v) for v in ds.data_vars)
                raise ValueError(f"{path.name} has no variable {variable!r} (it has {names})")
            da = ds[variable]
            if "time" in da.dims:
                da = da.isel(time=-1)
            if da.dims != ("y", "x") or "x" not in ds.coords or "y" not in ds.coords:
                raise ValueError(
                    f"{path.name}: {variable!r} must be on dims (y, x) with coordinates "
                    f"x and y, got dims {da.dims}")
            x = np.asarray(ds["x"].values, dtype=float)
            y = np.asarray(ds["y"].values, dtype=float)
            z = np.asarray(da.values, dtype=float)
    if landlab_file:
        from landlab.io.netcdf import from_netcdf

        grid = from_netcdf(path, include=f"at_node:{variable}")
        if not isinstance(grid, RasterModelGrid):
            raise ValueError(f"{path.name}: expected a raster grid")
        z = np.asarray(grid.at_node[variable], dtype=float).ravel().copy()
        if variable != _FIELD:
            grid.at_node.pop(variable)
        grid.add_field(_FIELD, z, at="node", units="m", clobber=True)
        return _close_missing(grid)
    if y.size > 1 and y[1] < y[0]:
        y, z = y[::-1], z[::-1, :]
    if x.size > 1 and x[1] < x[0]:
        x, z = x[::-1], z[:, ::-1]
    spacing = []
    for name, c in (("x", x), ("y", y)):
        if c.size < 3:
            raise ValueError(f"{path.name}: need at least 3 nodes along {name}")
        step = np.diff(c)
        if not np.allclose(step, step[0], rtol=1e-6, atol=0.0):
            raise ValueError(f"{path.name}: coordinate {name} is not evenly spaced")
        spacing.append(float(step[0]))
    grid = RasterModelGrid(z.shape, xy_spacing=tuple(spacing),
                           xy_of_lower_left=(float(x[0]), float(y[0])))
    grid.add_field(_FIELD, z.ravel().copy(), at="node", units="m")
    return _close_missing(grid)


def read_sample_dem(name=SAMPLE_DEM):
    """matplotlib's sample DEM as a raster grid in metres.

    The Jacksboro fault DEM (Tennessee, USA) is a 344 x 403 array of
    elevations (m) on a grid of 3 arc seconds. Its rows run from north to
    south; here they are flipped into Landlab's order (row 0 south) and the
    spacings converted to metres, ``dy = 111200 m * dy[deg]`` and
    ``dx = dy[m] * cos(latitude)`` at the DEM's central latitude (as in
    matplotlib's hillshading example), about 74 m by 93 m. The lower-left
    node is at (0, 0).

    Parameters
    ----------
    name : str, optional
        A sample-data ``.npz`` with the arrays ``elevation``, ``dx``, ``dy``
        (degrees), ``ymin`` and ``ymax`` (latitudes).

    Returns
    -------
    landlab.RasterModelGrid

    Examples
    --------
    >>> from landlab_lava.io.dem import read_sample_dem
    >>> grid = read_sample_dem()
    >>> grid.shape
    (344, 403)
    >>> print(f"{grid.dx:.1f} {grid.dy:.1f}")
    74.4 92.7
    """
    from matplotlib import cbook

    try:
        dem = cbook.get_sample_data(name)
    except (OSError, ValueError) as error:
        raise FileNotFoundError(f"matplotlib has no sample data {name!r} ({error})") from None
    with dem:
        z = np.flipud(np.asarray(dem["elevation"], dtype=float))
        latitude = 0.5 * (float(dem["ymin"]) + float(dem["ymax"]))
        dy = METRES_PER_DEGREE * float(dem["dy"])
        dx = METRES_PER_DEGREE * float(dem["dx"]) * math.cos(math.radians(latitude))
    grid = RasterModelGrid(z.shape, xy_spacing=(dx, dy))
    grid.add_field(_FIELD, z.ravel().copy(), at="node", units="m")
    return _close_missing(grid)


def crop_grid(grid, window):
    """The nodes of ``grid`` inside a window, as a new grid.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        With ``topographic__elevation`` at nodes.
    window : ((float, float), (float, float))
        ``((x0, x1), (y0, y1))`` in the grid's coordinates (m); the nodes
        with ``x0 <= x <= x1`` and ``y0 <= y <= y1`` are kept.

    Returns
    -------
    landlab.RasterModelGrid
        The window, keeping the lower-left position of its first node; the
        closed nodes of ``grid`` stay closed; its perimeter gets Landlab's
        default (open) status unless closed.

    Raises
    ------
    ValueError
        If the window holds fewer than 3 x 3 nodes.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava.io.dem import crop_grid
    >>> grid = RasterModelGrid((5, 6), xy_spacing=10.0)
    >>> _ = grid.add_field("topographic__elevation", grid.x_of_node.copy(), at="node")
    >>> small = crop_grid(grid, ((10.0, 40.0), (0.0, 25.0)))
    >>> small.shape, tuple(float(v) for v in small.xy_of_lower_left)
    ((3, 4), (10.0, 0.0))
    """
    try:
        (x0, x1), (y0, y1) = window
        x0, x1, y0, y1 = (float(v) for v in (x0, x1, y0, y1))
    except (TypeError, ValueError):
        raise ValueError(f"window: expected ((x0, x1), (y0, y1)) in m, got {window!r}") from None
    x = np.asarray(grid.x_of_node).reshape(grid.shape)[0, :]
    y = np.asarray(grid.y_of_node).reshape(grid.shape)[:, 0]
    eps = 1e-9 * max(grid.dx, grid.dy)
    cols = np.flatnonzero((x >= x0 - eps) & (x <= x1 + eps))
    rows = np.flatnonzero((y >= y0 - eps) & (y <= y1 + eps))
    if cols.size < 3 or rows.size < 3:
        raise ValueError(
            f"window: {window!r} holds {rows.size} x {cols.size} nodes; it needs at "
            f"least 3 x 3 (the DEM spans x {x[0]:g} to {x[-1]:g} m, y {y[0]:g} to "
            f"{y[-1]:g} m)")
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    z = np.asarray(grid.at_node[_FIELD]).reshape(grid.shape)[r0:r1, c0:c1]
    closed = (np.asarray(grid.status_at_node).reshape(grid.shape)[r0:r1, c0:c1]
              == NodeStatus.CLOSED)
    out = RasterModelGrid(z.shape, xy_spacing=(grid.dx, grid.dy),
                          xy_of_lower_left=(float(x[c0]), float(y[r0])))
    out.add_field(_FIELD, z.ravel().copy(), at="node", units="m")
    out.status_at_node[closed.ravel()] = NodeStatus.CLOSED
    return _close_missing(out)
