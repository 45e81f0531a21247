"""GIS products of a lava-flow run: GeoTIFF (or ESRI ASCII) rasters and an
inundation outline (GeoJSON), each in the grid's CRS.

They read only the grid: the node fields ``lava__thickness``,
``lava__max_thickness``, ``lava__arrival_time``, ``lava_deposit__thickness``
and the georeference ``grid.georef`` (:mod:`landlab_lava.io.georef`), so
they work for every method and for a grid read back from a file.

Products (``<stem>`` chosen by the caller):

=============================  =================================================
``<stem>_thickness.tif``       final lava thickness (m), ``lava__thickness``
``<stem>_max_thickness.tif``   largest thickness seen (m), ``lava__max_thickness``
``<stem>_arrival_time.tif``    first arrival (s since the start), ``lava__arrival_time``
``<stem>_deposit.tif``         solidified lava (m), ``lava_deposit__thickness``
``<stem>_inundation.tif``      1 where ``lava__max_thickness > threshold``, else 0
``<stem>_inundation.geojson``  the inundated area as polygons, in the grid's CRS
=============================  =================================================

Float rasters are float32 with ``nodata = -9999``: closed (NODATA) nodes,
and nodes whose value is NaN (e.g. never reached, for the arrival time), are
nodata, declared as such in the file. The inundation mask is uint8 (0, 1)
with nodata 255 at closed nodes. Rows are written north-up (row 0 of the
file is the north edge), with the transform of
:func:`~landlab_lava.io.georef.raster_transform`. A grid without a CRS gives
files without one (and the GeoJSON without a ``crs`` member). Every file is
written under a temporary name in its folder and renamed into place.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from landlab.grid.nodestatus import NodeStatus

from .georef import get_georef, raster_transform
from .maps import _safe_write

__all__ = ["write_raster", "write_gis_products", "inundation_mask", "inundation_outline",
           "PRODUCTS", "NODATA", "MASK_NODATA", "FORMATS"]

#: Product name -> node field, in the order they are written.
PRODUCTS = {
    "thickness": "lava__thickness",
    "max_thickness": "lava__max_thickness",
    "arrival_time": "lava__arrival_time",
    "deposit": "lava_deposit__thickness",
}
#: Nodata of the float rasters.
NODATA = -9999.0
#: Nodata of the inundation mask (uint8).
MASK_NODATA = 255
#: Raster formats: name -> (GDAL driver, file suffix).
FORMATS = {"geotiff": ("GTiff", ".tif"), "esri_ascii": ("AAIGrid", ".asc")}


def _check_grid(grid):
    shape = getattr(grid, "shape", None)
    if shape is None or len(shape) != 2 or not hasattr(grid, "status_at_node"):
        raise ValueError("grid: expected a landlab RasterModelGrid")


def _image(grid, values):
    """Node values as a north-up image (row 0 = the north row)."""
    return np.asarray(values).reshape(grid.shape)[::-1]


def _closed(grid):
    return np.asarray(grid.status_at_node) == NodeStatus.CLOSED


def write_raster(grid, values, path, format="geotiff", units=None, description=None):
    """Write node values of ``grid`` as a georeferenced raster.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        Its georeference (``grid.georef``, if any) gives the CRS.
    values : str or array_like
        A node field's name, or one value per node (Landlab order).
        Floats are written as float32 with nodata :data:`NODATA` where NaN
        or at closed nodes; booleans (or a uint8 mask of 0 and 1) as uint8
        with nodata :data:`MASK_NODATA` at closed nodes.
    path : str or os.PathLike
        The file; its folder must exist.
    format : {"geotiff", "esri_ascii"}, optional
        GeoTIFF (deflate-compressed) or ESRI ASCII (square cells only; a
        ``.prj`` beside it holds the CRS).
    units, description : str, optional
        Stored as the band's unit and description (GeoTIFF).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If the values do not fit the grid, are not finite where they must
        be, the folder does not exist, or ESRI ASCII is asked for with
        ``dx != dy``.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np, rasterio
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava.io.georef import set_georef
    >>> from landlab_lava.io.gis import write_raster
    >>> grid = RasterModelGrid((3, 4), xy_spacing=10.0, xy_of_lower_left=(500005.0, 4000005.0))
    >>> _ = set_georef(grid, "EPSG:32633")
    >>> path = write_raster(grid, np.arange(12.0), os.path.join(tempfile.mkdtemp(), "a.tif"))
    >>> with rasterio.open(path) as src:
    ...     print(src.crs.to_epsg(), src.read(1)[0].tolist(), src.bounds.left, src.bounds.top)
    32633 [8.0, 9.0, 10.0, 11.0] 500000.0 4000030.0
    """
    import rasterio

    _check_grid(grid)
    if format not in FORMATS:
        raise ValueError(f"format: must be one of {', '.join(map(repr, FORMATS))}, "
                         f"got {format!r}")
    driver, _ = FORMATS[format]
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"path: the folder {str(path.parent)!r} does not exist")
    if isinstance(values, str):
        if values not in grid.at_node:
            raise ValueError(f"values: {values!r} is not a node field of the grid "
                             f"(it has {sorted(grid.at_node.keys())})")
        values = grid.at_node[values]
    values = np.asarray(values)
    if values.shape != (grid.number_of_nodes,):
        raise ValueError(f"values: expected {grid.number_of_nodes} node values, got shape "
                         f"{values.shape}")
    closed = _closed(grid)
    if values.dtype == bool or values.dtype == np.uint8:
        data = values.astype(np.uint8)
        if (data[~closed] > 1).any():
            raise ValueError("values: a uint8 mask must hold 0 and 1 only")
        data = np.where(closed, MASK_NODATA, data).astype(np.uint8)
        dtype, nodata = "uint8", MASK_NODATA
    else:
        data = values.astype(np.float64)
        if np.isinf(data[~closed]).any():
            raise ValueError("values: infinite values cannot be stored in a GIS raster")
        data = np.where(closed | np.isnan(data), NODATA, data).astype(np.float32)
        dtype, nodata = "float32", NODATA
    if format == "esri_ascii" and not math.isclose(grid.dx, grid.dy, rel_tol=1e-12):
        raise ValueError(f"format: ESRI ASCII needs square cells; the grid has dx = "
                         f"{grid.dx:g} m and dy = {grid.dy:g} m (write a GeoTIFF)")
    georef = get_georef(grid)
    crs = None
    if georef is not None and georef.crs is not None:
        crs = rasterio.crs.CRS.from_wkt(georef.crs)
    from affine import Affine

    transform = Affine(*(georef.transform if georef is not None else raster_transform(grid)))
    image = _image(grid, data)
    profile = {"driver": driver, "height": grid.shape[0], "width": grid.shape[1], "count": 1,
               "dtype": dtype, "crs": crs, "transform": transform, "nodata": nodata}
    if driver == "GTiff":
        profile.update(compress="deflate")

    def write(tmp):
        with rasterio.open(tmp, "w", **profile) as dst:
            dst.write(image, 1)
            if driver == "GTiff":
                if units:
                    dst.update_tags(1, units=str(units))
                    dst.set_band_unit(1, str(units))
                if description:
                    dst.set_band_description(1, str(description))
        if driver == "AAIGrid":  # GDAL writes tmp.prj (and tmp.aux.xml): move them too
            for extra in (".prj",):
                side = Path(tmp).with_suffix(extra)
                if side.exists():
                    side.replace(path.with_suffix(extra))
            aux = Path(str(tmp) + ".aux.xml")
            if aux.exists():
                aux.unlink()

    suffix = FORMATS[format][1]
    _safe_write(path, write, suffix=suffix)
    return path


def inundation_mask(grid, threshold=0.0):
    """Nodes the lava has covered: ``lava__max_thickness > threshold``.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        With the node field ``lava__max_thickness`` (m).
    threshold : float, optional
        Thickness (m, >= 0) above which a node counts as inundated.

    Returns
    -------
    ndarray of bool
        One per node; False at closed nodes.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> grid = RasterModelGrid((3, 3))
    >>> _ = grid.add_field("lava__max_thickness", np.array([0, 0, 0, 0, 2.0, 0.1, 0, 0, 0]),
    ...                    at="node")
    >>> inundation_mask(grid, threshold=0.5).reshape(3, 3)[1].tolist()
    [False, True, False]
    """
    _check_grid(grid)
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not (
            math.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"threshold: must be a number >= 0 (m), got {threshold!r}")
    if "lava__max_thickness" not in grid.at_node:
        raise ValueError("grid: has no node field 'lava__max_thickness' (run LavaFlow on it)")
    h = np.asarray(grid.at_node["lava__max_thickness"], dtype=float)
    return (h > threshold) & ~_closed(grid)


def inundation_outline(grid, threshold=0.0):
    """The inundated area as a GeoJSON FeatureCollection of polygons.

    Each polygon is a union of the inundated nodes' cells (``dx`` by ``dy``
    squares centred on the nodes), in the grid's coordinates, i.e. its CRS.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
    threshold : float, optional
        See :func:`inundation_mask`.

    Returns
    -------
    dict
        A FeatureCollection; each feature has the properties ``area_m2``;
        the collection has ``crs`` (a named CRS, ``urn:ogc:def:crs:EPSG::...``,
        as GDAL and QGIS read it) if the grid's CRS is known.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab import RasterModelGrid
    >>> grid = RasterModelGrid((4, 4), xy_spacing=10.0)
    >>> h = np.zeros(16); h[[5, 6]] = 1.0  # two nodes of row 1
    >>> _ = grid.add_field("lava__max_thickness", h, at="node")
    >>> outline = inundation_outline(grid)
    >>> [f["properties"]["area_m2"] for f in outline["features"]]
    [200.0]
    >>> sorted(set(outline["features"][0]["geometry"]["coordinates"][0]))
    [(5.0, 5.0), (5.0, 15.0), (25.0, 5.0), (25.0, 15.0)]
    """
    from affine import Affine
    from rasterio.features import shapes

    mask = inundation_mask(grid, threshold)
    georef = get_georef(grid)
    transform = Affine(*(georef.transform if georef is not None else raster_transform(grid)))
    image = _image(grid, mask.astype(np.uint8))
    features = []
    for geometry, value in shapes(image, mask=image.astype(bool), connectivity=4,
                                  transform=transform):
        if value != 1:
            continue
        rings = [[(float(x), float(y)) for x, y in ring] for ring in geometry["coordinates"]]
        geometry = {"type": "Polygon", "coordinates": rings}
        features.append({"type": "Feature", "geometry": geometry,
                         "properties": {"area_m2": _polygon_area(rings)}})
    collection = {"type": "FeatureCollection", "features": features}
    if georef is not None and georef.crs is not None:
        crs = georef.pyproj_crs
        code = crs.to_authority()
        name = f"urn:ogc:def:crs:{code[0]}::{code[1]}" if code else georef.crs
        collection["crs"] = {"type": "name", "properties": {"name": name}}
    return collection


def _polygon_area(rings):
    """Area of a polygon with holes (shoelace), m2."""
    total = 0.0
    for k, ring in enumerate(rings):
        xy = np.asarray(ring, dtype=float)
        x, y = xy[:, 0], xy[:, 1]
        area = 0.5 * abs(float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1])))
        total += area if k == 0 else -area
    return total


def write_gis_products(grid, folder, stem="lava", formats=("geotiff",), threshold=0.0,
                       outline=True):
    """Write the GIS products of a run (see the module's documentation).

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        With the node fields of :data:`PRODUCTS` (those missing are skipped,
        but ``lava__max_thickness`` is needed for the inundation products)
        and, for the CRS, ``grid.georef``.
    folder : str or os.PathLike
        An existing folder; nothing is written elsewhere.
    stem : str, optional
        The start of each file name.
    formats : sequence of {"geotiff", "esri_ascii"}, optional
        Raster formats to write (each product in each).
    threshold : float, optional
        Inundation threshold (m), see :func:`inundation_mask`.
    outline : bool, optional
        Also write ``<stem>_inundation.geojson``.

    Returns
    -------
    dict of pathlib.Path
        ``{"thickness": ..., "max_thickness": ..., "arrival_time": ...,
        "deposit": ..., "inundation": ..., "outline": ...}``; with ESRI ASCII
        too, its files under the same names plus ``"_asc"``.

    Raises
    ------
    ValueError
        If the folder does not exist, the stem is not a plain file name, a
        format is unknown, or the threshold is negative.
    """
    _check_grid(grid)
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"folder: {str(folder)!r} is not an existing folder")
    if not isinstance(stem, str) or not stem or Path(stem).name != stem or stem in (".", ".."):
        raise ValueError(f"stem: must be a plain file name (no folder), got {stem!r}")
    if isinstance(formats, str):
        formats = (formats,)
    formats = list(dict.fromkeys(formats))
    if not formats:
        raise ValueError("formats: expected at least one of " + ", ".join(map(repr, FORMATS)))
    for name in formats:
        if name not in FORMATS:
            raise ValueError(f"formats: must be among {', '.join(map(repr, FORMATS))}, "
                             f"got {name!r}")
    if not isinstance(outline, bool):
        raise ValueError(f"outline: expected True or False, got {outline!r}")
    mask = inundation_mask(grid, threshold)
    units = {"thickness": "m", "max_thickness": "m", "arrival_time": "s", "deposit": "m"}
    written = {}
    for fmt in formats:
        tag = "" if fmt == formats[0] else "_" + FORMATS[fmt][1][1:]
        suffix = FORMATS[fmt][1]
        for product, field in PRODUCTS.items():
            if field not in grid.at_node:
                continue
            written[product + tag] = write_raster(
                grid, field, folder / f"{stem}_{product}{suffix}", format=fmt,
                units=units[product], description=field)
        written["inundation" + tag] = write_raster(
            grid, mask, folder / f"{stem}_inundation{suffix}", format=fmt,
            description=f"lava__max_thickness > {threshold:g} m")
    if outline:
        collection = inundation_outline(grid, threshold)
        path = folder / f"{stem}_inundation.geojson"
        text = json.dumps(collection)
        written["outline"] = _safe_write(path, lambda tmp: Path(tmp).write_text(text),
                                         suffix=".geojson")
    return written
