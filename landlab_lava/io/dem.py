"""Digital elevation models onto Landlab raster grids.

Functions
---------
read_dem
    One entry point: GeoTIFF and any raster GDAL reads (through
    :mod:`rasterio`), ESRI ASCII and netCDF; the CRS and transform kept as
    ``grid.georef`` (:mod:`landlab_lava.io.georef`); a lon/lat DEM
    reprojected to the UTM zone of its centre (or refused).
read_esri_ascii
    An ESRI ASCII grid through :func:`landlab.io.esri_ascii.loads`, NODATA
    nodes closed.
read_netcdf_dem
    A netCDF DEM: a Landlab file (``landlab.io.netcdf.from_netcdf``) or a
    CF raster with 1-D ``x``/``y`` coordinates.
read_sample_dem
    matplotlib's sample DEM ``jacksboro_fault_dem.npz``, in metres.
sample_geotiff
    The path of the GeoTIFF DEM shipped with the package (SRTM, public
    domain; ``landlab_lava/data/README.md``).
crop_grid
    A window of a grid, as a new grid with the same node status.

Every function returns a :class:`landlab.RasterModelGrid` with the node
field ``topographic__elevation`` (m). Nodes without data (NODATA, NaN) are
closed, so the solver sees them as walls, never as terrain at -9999 m
(:func:`read_dem` also puts NaN in the elevation there). A DEM whose file
says it is in longitude and latitude (a ``.prj`` beside an ESRI ASCII
grid, the grid mapping of a netCDF file, the CRS of a GeoTIFF) is never
read as metres: :func:`read_dem` reprojects it, the other readers refuse
it with a ValueError that says so.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
from landlab import RasterModelGrid
from landlab.grid.nodestatus import NodeStatus

__all__ = ["read_dem", "ReprojectionWarning", "sample_geotiff", "read_esri_ascii", "read_netcdf_dem", "read_sample_dem", "crop_grid",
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
        file are the nodes of the grid. With a ``.prj`` beside the file, its
        CRS is kept as ``grid.georef`` (see :mod:`landlab_lava.io.georef`).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the file is not a valid ESRI ASCII grid, or its ``.prj`` says it
        is in longitude and latitude (read it with :func:`read_dem`, which
        reprojects it).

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
    path = Path(path)
    grid = _read_esri_ascii_any(path, nodata)
    crs = _sidecar_crs(path)
    if _is_geographic(crs):
        raise ValueError(_GEOGRAPHIC_REFUSED.format(
            name=path.name, crs=crs.name, what=_not_metres(crs),
            where=f"{path.with_suffix('.prj').name} says"))
    _attach(grid, crs, path)
    return grid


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

    Notes
    -----
    The CRS is taken from the variable's CF ``grid_mapping`` (a variable
    with ``crs_wkt`` or ``spatial_ref``, as written by
    :class:`~landlab_lava.io.netcdf.NetCDFWriter` and GDAL), else from a
    ``spatial_ref`` or ``crs`` variable, and kept as ``grid.georef``.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If the variable is missing or the layout is not understood, or the
        file is in longitude and latitude (its grid mapping, or coordinate
        units in degrees); :func:`read_dem` reprojects such a file.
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
        crs, degrees = _netcdf_crs(ds, variable if not landlab_file else f"at_node:{variable}")
    if degrees or _is_geographic(crs):
        name = crs.name if crs is not None else "degrees"
        what = _not_metres(crs) or "longitude and latitude"
        raise ValueError(_GEOGRAPHIC_REFUSED.format(
            name=path.name, crs=name, what=what,
            where="its grid mapping or coordinate units say"))
    if landlab_file:
        from landlab.io.netcdf import from_netcdf

        grid = from_netcdf(path, include=f"at_node:{variable}")
        if not isinstance(grid, RasterModelGrid):
            raise ValueError(f"{path.name}: expected a raster grid")
        z = np.asarray(grid.at_node[variable], dtype=float).ravel().copy()
        if variable != _FIELD:
            grid.at_node.pop(variable)
        grid.add_field(_FIELD, z, at="node", units="m", clobber=True)
        grid = _close_missing(grid)
        _attach(grid, crs, path)
        return grid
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
    grid = _close_missing(grid)
    _attach(grid, crs, path)
    return grid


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


#: File name of the GeoTIFF DEM shipped in ``landlab_lava/data``.
SAMPLE_GEOTIFF = "big_tujunga_srtm_30m.tif"


def sample_geotiff():
    """The path of the sample GeoTIFF DEM shipped with landlab-lava.

    A 2.4 km square window of a 30 m SRTM DEM of the Big Tujunga
    catchment, California, in UTM zone 11N (EPSG:32611); public domain
    (source and licence in ``landlab_lava/data/README.md``).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> from landlab_lava.io.dem import read_dem, sample_geotiff
    >>> grid = read_dem(sample_geotiff())
    >>> grid.shape, float(grid.dx), grid.georef.crs_name
    ((80, 80), 30.0, 'EPSG:32611')
    """
    from importlib.resources import files

    path = Path(str(files("landlab_lava") / "data" / SAMPLE_GEOTIFF))
    if not path.is_file():
        raise FileNotFoundError(f"the sample DEM is not installed: {str(path)!r}")
    return path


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

    A georeference (``grid.georef``) is carried over, with the window's
    transform.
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
    out = _close_missing(out)
    georef = getattr(grid, "georef", None)
    if georef is not None:
        from .georef import GeoReference, raster_transform, set_georef

        set_georef(out, GeoReference(georef.crs, raster_transform(out), georef.source,
                                     georef.note))
    return out


# ------------------------------------------------------------------ CRS helpers
_GEOGRAPHIC_REFUSED = (
    "{name} is in {what} ({where} {crs}): its spacings are not metres; read it with "
    "landlab_lava.io.read_dem(path), which reprojects it to the UTM zone of its centre, "
    "or reproject it yourself (e.g. gdalwarp -t_srs EPSG:326NN)")


class ReprojectionWarning(UserWarning):
    """:func:`read_dem` reprojected a lon/lat DEM; the message says to what."""


def _is_geographic(crs):
    """Whether a CRS's horizontal coordinates are not metres (lon/lat, feet, ...)."""
    return _not_metres(crs) is not None


def _not_metres(crs):
    """What a CRS's horizontal coordinates are if not metres, else None.

    Examples
    --------
    >>> from pyproj import CRS
    >>> _not_metres(CRS.from_epsg(4326)), _not_metres(CRS.from_epsg(32633))
    ('longitude and latitude', None)
    >>> _not_metres(CRS.from_epsg(2227))  # California zone 3, US survey feet
    'units of US survey foot'
    """
    if crs is None:
        return None
    if crs.is_geographic:
        return "longitude and latitude"
    for axis in crs.axis_info[:2]:
        if not math.isclose(axis.unit_conversion_factor, 1.0, rel_tol=1e-12) or (
                axis.unit_name not in ("metre", "meter", "m")):
            return f"units of {axis.unit_name}"
    return None


def _sidecar_crs(path):
    """The CRS of the ``.prj`` beside ``path``, or None (a warning if unreadable)."""
    prj = Path(path).with_suffix(".prj")
    if not prj.is_file():
        return None
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    text = prj.read_text(errors="replace").strip()
    try:
        return CRS.from_user_input(text)
    except CRSError:
        warnings.warn(f"{prj.name}: not a CRS pyproj reads (WKT expected); the DEM's CRS "
                      "is unknown and the outputs will carry none", stacklevel=3)
        return None


def _netcdf_crs(ds, variable):
    """``(crs or None, degrees)`` of a netCDF DEM: its CF grid mapping, and
    whether its x/y coordinates are in degrees."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    names = []
    if variable in ds.variables:
        mapping = ds[variable].attrs.get("grid_mapping")
        if isinstance(mapping, str):
            names.append(mapping.split(":")[0].split()[0])
    names += ["spatial_ref", "crs"]
    crs = None
    for name in names:
        if name not in ds.variables:
            continue
        attrs = dict(ds[name].attrs)
        try:
            if "crs_wkt" in attrs or "spatial_ref" in attrs:
                crs = CRS.from_wkt(attrs.get("crs_wkt") or attrs["spatial_ref"])
            elif "grid_mapping_name" in attrs:
                crs = CRS.from_cf(attrs)
        except CRSError as error:
            raise ValueError(f"netCDF grid mapping {name!r} is not a CRS pyproj reads "
                             f"({error})") from None
        if crs is not None:
            break
    degrees = False
    for name in ("x", "y", "lon", "lat", "longitude", "latitude"):
        if name in ds.variables:
            units = str(ds[name].attrs.get("units", "")).lower()
            if units.startswith("degree"):
                degrees = True
    return crs, degrees


def _attach(grid, crs, path, note=""):
    from .georef import GeoReference, raster_transform, set_georef

    wkt = None if crs is None else crs.to_wkt()
    set_georef(grid, GeoReference(wkt, raster_transform(grid), source=str(path), note=note))


def _grid_to_raster(grid):
    """North-up elevation (NaN where closed) and transform of a grid."""
    from .georef import raster_transform

    z = np.array(grid.at_node[_FIELD], dtype=float)
    z[grid.status_at_node == NodeStatus.CLOSED] = np.nan
    return z.reshape(grid.shape)[::-1].copy(), raster_transform(grid)


def _grid_from_raster(z, transform, crs, path, note="", name="the DEM"):
    """A grid from a raster in image order (row 0 at the top when e < 0)."""
    a, b, c, d, e, f = (float(v) for v in transform[:6])
    if b != 0.0 or d != 0.0:
        raise ValueError(
            f"{name}: its raster is rotated or sheared (transform {tuple(transform[:6])}); "
            "a Landlab grid is north-up: warp it first (gdalwarp)")
    if a == 0.0 or e == 0.0:
        raise ValueError(f"{name}: its transform has a zero pixel size {tuple(transform[:6])}")
    z = np.asarray(z, dtype=float)
    n_rows, n_cols = z.shape
    if n_rows < 3 or n_cols < 3:
        raise ValueError(f"{name}: need at least 3 x 3 nodes, got {n_rows} x {n_cols}")
    if a < 0:  # columns running west: turn them round
        z, c, a = z[:, ::-1], c + a * n_cols, -a
    if e < 0:  # the usual north-up raster: row 0 is the top; Landlab's row 0 is the south
        z = z[::-1]
        y0 = f + e * (n_rows - 0.5)
    else:
        y0 = f + 0.5 * e
    grid = RasterModelGrid(z.shape, xy_spacing=(a, abs(e)), xy_of_lower_left=(c + 0.5 * a, y0))
    grid.add_field(_FIELD, np.ascontiguousarray(z).ravel().copy(), at="node", units="m")
    grid = _close_missing(grid)
    _attach(grid, crs, path, note)
    return grid


def _utm_for(crs, lon_lat):
    """The WGS 84 UTM CRS of the zone holding ``lon_lat`` (a point in ``crs``)."""
    from pyproj import CRS, Transformer

    lon, lat = Transformer.from_crs(crs, CRS.from_epsg(4326), always_xy=True).transform(
        *lon_lat)
    zone = min(60, max(1, int(math.floor((lon + 180.0) / 6.0)) + 1))
    return CRS.from_epsg((32600 if lat >= 0 else 32700) + zone), lon, lat


def _reproject(z, transform, crs, resolution, name):
    """Reproject a lon/lat raster (NaN for no data) to the UTM zone of its centre."""
    from affine import Affine
    from rasterio.transform import array_bounds
    from rasterio.warp import Resampling, calculate_default_transform, reproject

    n_rows, n_cols = z.shape
    t = Affine(*transform[:6])
    centre = (t.c + 0.5 * n_cols * t.a + 0.5 * n_rows * t.b,
              t.f + 0.5 * n_cols * t.d + 0.5 * n_rows * t.e)
    utm, lon, lat = _utm_for(crs, centre)
    left, bottom, right, top = array_bounds(n_rows, n_cols, t)
    left, right = sorted((left, right))
    bottom, top = sorted((bottom, top))
    src_crs = crs.to_wkt()
    if resolution is None:
        guess, _, _ = calculate_default_transform(src_crs, utm.to_wkt(), n_cols, n_rows,
                                                  left, bottom, right, top)
        resolution = min(abs(guess.a), abs(guess.e))
    dst_t, width, height = calculate_default_transform(
        src_crs, utm.to_wkt(), n_cols, n_rows, left, bottom, right, top,
        resolution=(resolution, resolution))
    out = np.full((height, width), np.nan)
    reproject(np.ascontiguousarray(z, dtype=float), out, src_transform=t, src_crs=src_crs,
              src_nodata=np.nan, dst_transform=dst_t, dst_crs=utm.to_wkt(),
              dst_nodata=np.nan, resampling=Resampling.bilinear)
    code = utm.to_authority()
    note = (f"{name} is in {_not_metres(crs)} ({crs.name}); reprojected (bilinear) to "
            f"{code[0]}:{code[1]} ({utm.name}), the UTM zone of its centre "
            f"({lon:.4f} E, {lat:.4f} N), {resolution:g} m pixels, {height} x {width} nodes")
    return out, tuple(dst_t)[:6], utm, note


_NETCDF_SUFFIXES = (".nc", ".nc4", ".cdf", ".netcdf")


def read_dem(path, nodata=None, crs=None, geographic="reproject", resolution=None, band=1,
             variable=_FIELD):
    """Read a DEM of any common format onto a raster grid, keeping its CRS.

    GeoTIFF and every other raster GDAL reads go through :mod:`rasterio`;
    ESRI ASCII (``.asc``) through :func:`read_esri_ascii` (its CRS from the
    ``.prj`` beside it) and netCDF (``.nc``) through :func:`read_netcdf_dem`
    (its CRS from the CF grid mapping).

    Parameters
    ----------
    path : str or os.PathLike
        The DEM file.
    nodata : float, optional
        A value that marks missing data, besides the one the file declares
        (and NaN).
    crs : str or pyproj.CRS, optional
        The CRS to assume when the file declares none (e.g.
        ``"EPSG:32633"``); it is an error to give one that contradicts the
        file's.
    geographic : {"reproject", "refuse"}, optional
        What to do with a DEM in longitude and latitude (or another CRS
        whose coordinates are not metres, e.g. US survey feet): reproject it
        (bilinear) to the WGS 84 UTM zone of its centre, with a
        :class:`ReprojectionWarning` and ``grid.georef.note`` saying so
        (default), or raise a ValueError.
    resolution : float, optional
        Pixel size (m) of a reprojected DEM; by default the finer of the
        two sizes GDAL's default transform gives (about the source pixel's
        north-south size). Ignored for a projected DEM.
    band : int, optional
        The band of a GDAL raster (from 1).
    variable : str, optional
        The elevation variable of a netCDF file.

    Returns
    -------
    landlab.RasterModelGrid
        With ``topographic__elevation`` (m) at nodes: the pixel centres of
        the DEM, row 0 at the south, coordinates in the DEM's projected CRS
        (metres: a vent given in that CRS is a grid position as it is).
        Nodes without data are closed and hold NaN. ``grid.georef`` is a
        :class:`~landlab_lava.io.georef.GeoReference` (CRS as WKT, or None
        if unknown; transform of the north-up raster; source; note).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If an argument is out of range, the file is not a raster GDAL
        reads, its raster is rotated, it has fewer than 3 x 3 pixels or no
        pixel with data, or it is in longitude and latitude and
        ``geographic="refuse"``.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np, rasterio
    >>> from affine import Affine
    >>> from landlab_lava.io import read_dem
    >>> path = os.path.join(tempfile.mkdtemp(), "dem.tif")
    >>> z = np.array([[4.0, 4.0, 4.0, 4.0], [3.0, -9999.0, 3.0, 3.0],
    ...               [2.0, 2.0, 2.0, 2.0], [1.0, 1.0, 1.0, 1.0]])  # image order: north on top
    >>> with rasterio.open(path, "w", driver="GTiff", height=4, width=4, count=1,
    ...                    dtype="float64", crs="EPSG:32633", nodata=-9999.0,
    ...                    transform=Affine(10.0, 0.0, 500000.0, 0.0, -10.0, 4000040.0)) as dst:
    ...     dst.write(z, 1)
    >>> grid = read_dem(path)
    >>> grid.at_node["topographic__elevation"].reshape(grid.shape)[0].tolist()  # south row
    [1.0, 1.0, 1.0, 1.0]
    >>> node = grid.shape[1] * 2 + 1  # row 2 from the south, column 1: the NODATA pixel
    >>> int(grid.status_at_node[node]), bool(np.isnan(grid.at_node["topographic__elevation"][node]))
    (4, True)
    >>> grid.georef.epsg, float(grid.x_of_node[0]), float(grid.y_of_node[0])
    (32633, 500005.0, 4000005.0)
    """
    path = Path(path)
    if geographic not in ("reproject", "refuse"):
        raise ValueError(f"geographic: must be 'reproject' or 'refuse', got {geographic!r}")
    if resolution is not None and (isinstance(resolution, bool) or not isinstance(
            resolution, (int, float)) or not (math.isfinite(resolution) and resolution > 0)):
        raise ValueError(f"resolution: must be a number > 0 (m), got {resolution!r}")
    if isinstance(band, bool) or not isinstance(band, int) or band < 1:
        raise ValueError(f"band: must be an integer >= 1, got {band!r}")
    if nodata is not None and (isinstance(nodata, bool) or not isinstance(nodata, (int, float))):
        raise ValueError(f"nodata: must be a number, got {nodata!r}")
    given = None
    if crs is not None:
        from .georef import _crs

        given = _crs(crs, "crs")
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {str(path)!r}")
    suffix = path.suffix.lower()
    if suffix == ".asc":
        grid = _read_esri_ascii_any(path, nodata)
        file_crs = _sidecar_crs(path)
        z, transform = _grid_to_raster(grid)
    elif suffix in _NETCDF_SUFFIXES:
        grid, file_crs = _read_netcdf_any(path, variable)
        z, transform = _grid_to_raster(grid)
    else:
        z, transform, file_crs = _read_gdal(path, band, nodata)
        grid = None
    if given is not None and file_crs is not None and not given.equals(
            file_crs, ignore_axis_order=True):
        raise ValueError(f"crs: {path.name} declares {file_crs.name}, not {given.name}; "
                         "leave crs out to use the file's")
    crs = file_crs if file_crs is not None else given
    if nodata is not None:
        z = np.where(z == nodata, np.nan, z)
    note = ""
    if _is_geographic(crs):
        if geographic == "refuse":
            raise ValueError(_GEOGRAPHIC_REFUSED.format(name=path.name, crs=crs.name,
                                                        what=_not_metres(crs),
                                                        where="its CRS is")
                             + "; or pass geographic='reproject'")
        z, transform, crs, note = _reproject(z, transform, crs, resolution, path.name)
        warnings.warn(note, ReprojectionWarning, stacklevel=2)
    if grid is not None and not note:
        # keep the reader's grid (and the node status of a Landlab file), NaN where closed
        values = grid.at_node[_FIELD]
        if nodata is not None:
            values[values == nodata] = np.nan
        grid = _close_missing(grid)
        values[grid.status_at_node == NodeStatus.CLOSED] = np.nan
        _attach(grid, crs, path)
        return grid
    return _grid_from_raster(z, transform, crs, path, note, name=path.name)


def _read_esri_ascii_any(path, nodata):
    """read_esri_ascii without the lon/lat refusal (read_dem decides)."""
    from landlab.io import esri_ascii

    text = path.read_text()
    try:
        info = esri_ascii.parse(text)
        grid = esri_ascii.loads(text, at="node", name=_FIELD)
    except (esri_ascii.EsriAsciiError, ValueError, TypeError) as error:
        raise ValueError(f"{path.name} is not a valid ESRI ASCII grid: {error}") from None
    file_nodata = info.get("nodata_value")
    z = grid.at_node[_FIELD]
    for value in (file_nodata, nodata):
        if value is not None:
            grid.set_nodata_nodes_to_closed(z, value)
    return _close_missing(grid)


def _read_netcdf_any(path, variable):
    """read_netcdf_dem without the lon/lat refusal: ``(grid, crs)``."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        name = variable if variable in ds.variables else f"at_node:{variable}"
        crs, degrees = _netcdf_crs(ds, name)
        if degrees and crs is None:
            from pyproj import CRS

            crs = CRS.from_epsg(4326)  # CF: coordinates in degrees_east/north on WGS 84
    geographic = _is_geographic(crs)
    if geographic:
        # read_netcdf_dem refuses lon/lat; read it as a plain raster here
        with xr.open_dataset(path) as ds:
            da = ds[variable]
            if "time" in da.dims:
                da = da.isel(time=-1)
            xname, yname = da.dims[-1], da.dims[-2]
            x = np.asarray(ds[xname].values, dtype=float)
            y = np.asarray(ds[yname].values, dtype=float)
            z = np.asarray(da.values, dtype=float)
        if y.size > 1 and y[1] < y[0]:
            y, z = y[::-1], z[::-1, :]
        if x.size > 1 and x[1] < x[0]:
            x, z = x[::-1], z[:, ::-1]
        for name, c in ((xname, x), (yname, y)):
            if c.size < 3:
                raise ValueError(f"{path.name}: need at least 3 nodes along {name}")
            step = np.diff(c)
            if not np.allclose(step, step[0], rtol=1e-6, atol=0.0):
                raise ValueError(f"{path.name}: coordinate {name} is not evenly spaced")
        dx, dy = float(x[1] - x[0]), float(y[1] - y[0])
        grid = RasterModelGrid(z.shape, xy_spacing=(dx, dy),
                               xy_of_lower_left=(float(x[0]), float(y[0])))
        grid.add_field(_FIELD, z.ravel().copy(), at="node", units="m")
        return _close_missing(grid), crs
    return read_netcdf_dem(path, variable), crs


def _read_gdal(path, band, nodata):
    """``(z in image order with NaN, transform, crs or None)`` through rasterio."""
    import rasterio
    from affine import Affine
    from pyproj import CRS
    from rasterio.errors import NotGeoreferencedWarning, RasterioIOError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        try:
            src = rasterio.open(path)
        except RasterioIOError as error:
            raise ValueError(f"{path.name} is not a raster GDAL reads ({error})") from None
    with src:
        if band > src.count:
            raise ValueError(f"band: {path.name} has {src.count} band(s), got band={band}")
        data = src.read(band, masked=True)
        transform = src.transform
        crs = CRS.from_wkt(src.crs.to_wkt()) if src.crs is not None else None
    if transform == Affine.identity() and crs is None:
        raise ValueError(f"{path.name} has no georeferencing (no transform, no CRS); give it "
                         "one first (e.g. gdal_translate -a_srs EPSG:... -a_ullr ...)")
    z = np.ma.filled(data.astype(float), np.nan)
    return z, tuple(transform)[:6], crs
