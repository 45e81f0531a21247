"""Where a Landlab raster grid sits on the Earth: its CRS and transform.

A grid read by :func:`landlab_lava.io.read_dem` carries a
:class:`GeoReference` as the attribute ``grid.georef``; read it with
:func:`get_georef` (None for a grid that has none) and set it with
:func:`set_georef`. The grid's own coordinates are the DEM's projected
coordinates (metres in its CRS): node ``(row, col)`` is the centre of the
DEM's pixel, ``grid.x_of_node`` an easting and ``grid.y_of_node`` a
northing, so a vent given in the DEM's CRS needs no conversion and
:func:`to_grid_xy` converts one given in any other CRS (lon/lat by
default).

The transform is the affine map of the north-up raster that GIS files use
(``rasterio``/GDAL order ``(a, b, c, d, e, f)``: ``x = a col + b row + c``,
``y = d col + e row + f`` at pixel corners, ``e < 0``), the one
:func:`raster_transform` computes from the grid's spacing and lower-left
node; Landlab's rows run from the south, so row ``r`` of the grid is row
``n_rows - 1 - r`` of the raster.

Nothing here needs GDAL; :mod:`pyproj` is imported only to convert
coordinates or describe a CRS.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["GeoReference", "get_georef", "set_georef", "raster_transform",
           "to_grid_xy", "GEOREF_ATTRIBUTE"]

#: The attribute of a grid that holds its :class:`GeoReference`.
GEOREF_ATTRIBUTE = "georef"


@dataclasses.dataclass(frozen=True)
class GeoReference:
    """The CRS of a grid, the transform of its raster and where it came from.

    Parameters
    ----------
    crs : str or None
        The coordinate reference system as WKT (``pyproj.CRS.to_wkt()``),
        or None if the source file had none (then the outputs carry none).
        Always projected (metres): a geographic DEM is reprojected, or
        refused, by :func:`~landlab_lava.io.read_dem`.
    transform : tuple of 6 floats
        The affine transform of the north-up raster, GDAL/rasterio order
        ``(a, b, c, d, e, f)`` (see the module's documentation).
    source : str, optional
        The file read, for the record.
    note : str, optional
        What was done on reading (e.g. the reprojection chosen).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava.io.georef import GeoReference, raster_transform, set_georef
    >>> grid = RasterModelGrid((3, 4), xy_spacing=10.0, xy_of_lower_left=(500005.0, 4000005.0))
    >>> raster_transform(grid)
    (10.0, 0.0, 500000.0, 0.0, -10.0, 4000030.0)
    >>> georef = set_georef(grid, GeoReference("EPSG:32633", raster_transform(grid)))
    >>> grid.georef.epsg
    32633
    """

    crs: str | None
    transform: tuple
    source: str = ""
    note: str = ""

    def __post_init__(self):
        t = tuple(float(v) for v in self.transform)
        if len(t) != 6 or not all(math.isfinite(v) for v in t):
            raise ValueError(f"transform: expected 6 finite numbers (a, b, c, d, e, f), "
                             f"got {self.transform!r}")
        object.__setattr__(self, "transform", t)
        if self.crs is not None:
            object.__setattr__(self, "crs", _crs(self.crs, "crs").to_wkt())

    @property
    def pyproj_crs(self):
        """The CRS as a :class:`pyproj.CRS` (None if unknown)."""
        return None if self.crs is None else _crs(self.crs, "crs")

    @property
    def epsg(self):
        """The EPSG code of the CRS, or None."""
        crs = self.pyproj_crs
        return None if crs is None else crs.to_epsg()

    @property
    def crs_name(self):
        """A short name of the CRS (``"EPSG:32633"`` or its name; ``"unknown"``)."""
        crs = self.pyproj_crs
        if crs is None:
            return "unknown"
        code = crs.to_authority()
        return f"{code[0]}:{code[1]}" if code else crs.name


def _crs(value, name):
    """A :class:`pyproj.CRS` from anything pyproj reads, or a ValueError."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(value)
    except (CRSError, TypeError) as error:
        raise ValueError(f"{name}: not a coordinate reference system pyproj knows "
                         f"({value!r}: {error})") from None


def raster_transform(grid):
    """The north-up raster transform of a grid's nodes as pixel centres.

    Parameters
    ----------
    grid : landlab.RasterModelGrid

    Returns
    -------
    tuple of 6 floats
        ``(dx, 0, x_left_edge, 0, -dy, y_top_edge)``.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> raster_transform(RasterModelGrid((2, 3), xy_spacing=(2.0, 5.0)))
    (2.0, 0.0, -1.0, 0.0, -5.0, 7.5)
    """
    x0, y0 = (float(v) for v in grid.xy_of_lower_left)
    dx, dy = float(grid.dx), float(grid.dy)
    n_rows = grid.shape[0]
    return (dx, 0.0, x0 - 0.5 * dx, 0.0, -dy, y0 + (n_rows - 0.5) * dy)


def get_georef(grid):
    """The :class:`GeoReference` of a grid, or None if it has none.

    Raises
    ------
    ValueError
        If the grid has one but its geometry no longer matches the
        transform (a grid rebuilt or resized after reading).

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> get_georef(RasterModelGrid((3, 3))) is None
    True
    """
    georef = getattr(grid, GEOREF_ATTRIBUTE, None)
    if georef is None:
        return None
    if not isinstance(georef, GeoReference):
        raise ValueError(f"grid.{GEOREF_ATTRIBUTE}: expected a GeoReference, got "
                         f"{type(georef).__name__}")
    if not np.allclose(georef.transform, raster_transform(grid), rtol=1e-12, atol=1e-6):
        raise ValueError(
            f"grid.{GEOREF_ATTRIBUTE}: its transform {georef.transform} does not match the "
            f"grid's spacing and lower-left node {raster_transform(grid)}; set a new one "
            "with landlab_lava.io.georef.set_georef")
    return georef


def set_georef(grid, georef):
    """Attach ``georef`` to ``grid`` (as ``grid.georef``) and return it.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
    georef : GeoReference, str or pyproj.CRS, or None
        A GeoReference whose transform matches the grid, or a CRS alone
        (the transform is then the grid's own), or None to remove it.

    Returns
    -------
    GeoReference or None
    """
    if georef is not None and not isinstance(georef, GeoReference):
        georef = GeoReference(_crs(georef, "georef").to_wkt(), raster_transform(grid))
    setattr(grid, GEOREF_ATTRIBUTE, georef)
    if georef is not None:
        get_georef(grid)  # checks the transform
    return georef


def to_grid_xy(grid, x, y, crs="EPSG:4326"):
    """Grid coordinates (m, the DEM's CRS) of points given in ``crs``.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        A grid with a :class:`GeoReference` whose CRS is known.
    x, y : float or array_like
        The points: for a geographic CRS, ``x`` is the longitude and ``y``
        the latitude in degrees (whatever the CRS's own axis order).
    crs : str or pyproj.CRS, optional
        Their CRS; lon/lat WGS 84 by default.

    Returns
    -------
    (float, float) or (ndarray, ndarray)
        Easting and northing in the grid's CRS.

    Raises
    ------
    ValueError
        If the grid has no georeference or no CRS, or a point is not
        finite.

    Examples
    --------
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava.io.georef import set_georef, to_grid_xy
    >>> grid = RasterModelGrid((3, 3), xy_spacing=30.0, xy_of_lower_left=(499970.0, 0.0))
    >>> _ = set_georef(grid, "EPSG:32633")  # UTM 33N: central meridian 15 E
    >>> x, y = to_grid_xy(grid, 15.0, 0.0)
    >>> round(x, 3), round(y, 3)
    (500000.0, 0.0)
    """
    from pyproj import Transformer
    from pyproj.exceptions import ProjError

    georef = get_georef(grid)
    if georef is None or georef.crs is None:
        raise ValueError("grid: has no coordinate reference system (grid.georef); read it "
                         "with landlab_lava.io.read_dem or set one with set_georef")
    source = _crs(crs, "crs")
    scalar = np.ndim(x) == 0 and np.ndim(y) == 0
    xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        raise ValueError(f"x, y: must be finite, got {x!r}, {y!r}")
    transformer = Transformer.from_crs(source, georef.pyproj_crs, always_xy=True)
    try:
        gx, gy = transformer.transform(xs, ys, errcheck=True)
    except ProjError as error:
        raise ValueError(f"x, y: cannot convert ({x!r}, {y!r}) from {source.name} to "
                         f"{georef.crs_name} ({error})") from None
    gx, gy = np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)
    if scalar:
        return float(gx), float(gy)
    return gx, gy
