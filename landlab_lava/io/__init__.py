"""Input and output: DEMs, maps, netCDF files of grid fields, GIS products.

The names most users need:

- :func:`read_dem` -- a DEM (GeoTIFF or any GDAL raster, ESRI ASCII,
  netCDF) onto a :class:`landlab.RasterModelGrid`, its CRS and transform
  kept as ``grid.georef`` (:class:`GeoReference`);
- :func:`to_grid_xy` -- grid coordinates of points given in lon/lat or
  another CRS;
- :func:`landlab_lava.io.gis.write_gis_products` -- GeoTIFFs and an
  inundation outline of a run;
- :func:`landlab_lava.io.checkpoint.write_checkpoint` /
  :func:`~landlab_lava.io.checkpoint.read_checkpoint` -- a portable
  checkpoint file.
"""

from .dem import ReprojectionWarning, read_dem
from .georef import GeoReference, get_georef, set_georef, to_grid_xy

__all__ = ["read_dem", "ReprojectionWarning", "GeoReference", "get_georef", "set_georef",
           "to_grid_xy"]
