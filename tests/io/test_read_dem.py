"""read_dem: GeoTIFF (and any GDAL raster), ESRI ASCII and netCDF DEMs, with
their CRS; NODATA closed; lon/lat reprojected or refused; vents in lon/lat."""

import warnings

import numpy as np
import pytest
import rasterio
from affine import Affine
from landlab.grid.nodestatus import NodeStatus

from landlab_lava.io import ReprojectionWarning, read_dem, to_grid_xy
from landlab_lava.io.dem import read_esri_ascii, read_netcdf_dem
from landlab_lava.io.georef import GeoReference, get_georef, raster_transform, set_georef

FIELD = "topographic__elevation"


def write_tif(path, z, transform, crs="EPSG:32633", nodata=-9999.0, dtype="float32"):
    z = np.asarray(z)
    with rasterio.open(path, "w", driver="GTiff", height=z.shape[0], width=z.shape[1],
                       count=1, dtype=dtype, crs=crs, nodata=nodata,
                       transform=transform) as dst:
        dst.write(z.astype(dtype), 1)
    return path


def test_geotiff_rows_are_flipped_into_landlab_order(tmp_path):
    n_rows, n_cols = 5, 7
    image = 100.0 * np.arange(n_rows)[:, None] + np.arange(n_cols)[None, :]  # row 0: north
    transform = Affine(10.0, 0.0, 500000.0, 0.0, -20.0, 4000100.0)
    path = write_tif(tmp_path / "dem.tif", image, transform)
    grid = read_dem(path)
    assert grid.shape == (n_rows, n_cols)
    assert (grid.dx, grid.dy) == (10.0, 20.0)
    z = grid.at_node[FIELD].reshape(grid.shape)
    np.testing.assert_array_equal(z[0], image[-1])  # Landlab's row 0 is the south row
    np.testing.assert_array_equal(z[-1], image[0])
    # each node is the centre of the pixel GDAL samples there
    with rasterio.open(path) as src:
        sampled = np.array([v[0] for v in src.sample(zip(grid.x_of_node, grid.y_of_node))])
        assert src.bounds.left == grid.x_of_node.min() - 5.0
        assert src.bounds.top == grid.y_of_node.max() + 10.0
    np.testing.assert_array_equal(sampled, grid.at_node[FIELD])
    georef = get_georef(grid)
    assert georef.epsg == 32633
    assert georef.transform == tuple(transform)[:6] == raster_transform(grid)


def test_south_up_and_west_running_rasters(tmp_path):
    image = 10.0 * np.arange(4)[:, None] + np.arange(5)[None, :]
    north_up = read_dem(write_tif(tmp_path / "a.tif", image,
                                  Affine(2.0, 0, 1000.0, 0, -2.0, 2008.0)))
    south_up = read_dem(write_tif(tmp_path / "b.tif", image[::-1],
                                  Affine(2.0, 0, 1000.0, 0, 2.0, 2000.0)))
    west = read_dem(write_tif(tmp_path / "c.tif", image[:, ::-1],
                              Affine(-2.0, 0, 1010.0, 0, -2.0, 2008.0)))
    for grid in (south_up, west):
        np.testing.assert_array_equal(grid.at_node[FIELD], north_up.at_node[FIELD])
        np.testing.assert_array_equal(grid.x_of_node, north_up.x_of_node)
        np.testing.assert_array_equal(grid.y_of_node, north_up.y_of_node)


def test_nodata_is_closed_and_never_elevation(tmp_path):
    image = np.full((6, 6), 50.0)
    image[2, 3] = -9999.0
    image[0, :] = -9999.0
    image[4, 1] = np.nan
    grid = read_dem(write_tif(tmp_path / "dem.tif", image,
                              Affine(5.0, 0, 0.0, 0, -5.0, 30.0)))
    z = grid.at_node[FIELD].reshape(grid.shape)
    status = grid.status_at_node.reshape(grid.shape)
    missing = (image == -9999.0)[::-1] | np.isnan(image)[::-1]
    assert missing.sum() == 8
    assert np.all(status[missing] == NodeStatus.CLOSED)
    assert np.all(np.isnan(z[missing]))
    assert np.all(z[~missing] == 50.0)
    assert not np.any(status[~missing] == NodeStatus.CLOSED)
    # a value given by the caller is missing too
    image2 = np.full((5, 5), 7.0)
    image2[2, 2] = 0.0
    grid = read_dem(write_tif(tmp_path / "zero.tif", image2, Affine(1.0, 0, 0, 0, -1.0, 5.0),
                              nodata=None), nodata=0.0)
    assert grid.status_at_node[12] == NodeStatus.CLOSED and np.isnan(grid.at_node[FIELD][12])


def test_bad_arguments_and_files(tmp_path):
    path = write_tif(tmp_path / "dem.tif", np.ones((4, 4)), Affine(1.0, 0, 0, 0, -1.0, 4.0))
    with pytest.raises(ValueError, match="geographic"):
        read_dem(path, geographic="yes")
    with pytest.raises(ValueError, match="resolution"):
        read_dem(path, resolution=-1.0)
    with pytest.raises(ValueError, match="band: .*1 band"):
        read_dem(path, band=2)
    with pytest.raises(ValueError, match="crs: .*declares"):
        read_dem(path, crs="EPSG:32634")
    assert read_dem(path, crs="EPSG:32633").georef.epsg == 32633  # the file's own: fine
    with pytest.raises(FileNotFoundError):
        read_dem(tmp_path / "none.tif")
    (tmp_path / "junk.tif").write_text("not a raster")
    with pytest.raises(ValueError, match="junk.tif is not a raster GDAL reads"):
        read_dem(tmp_path / "junk.tif")
    rotated = write_tif(tmp_path / "rot.tif", np.ones((4, 4)), Affine(1.0, 0.2, 0, 0.1, -1.0, 4))
    with pytest.raises(ValueError, match="rotated"):
        read_dem(rotated)
    with pytest.raises(ValueError, match="no core node"):
        read_dem(write_tif(tmp_path / "empty.tif", np.full((4, 4), -9999.0),
                           Affine(1.0, 0, 0, 0, -1.0, 4.0)))
    # a file without CRS takes the one given, or none
    bare = write_tif(tmp_path / "bare.tif", np.ones((4, 4)), Affine(1.0, 0, 0, 0, -1.0, 4.0),
                     crs=None)
    assert read_dem(bare).georef.crs is None
    assert read_dem(bare, crs="EPSG:32633").georef.epsg == 32633


def _lonlat_dem(tmp_path, lon0=13.49, lat0=37.76, n=40, step=0.0005):
    """A cone in EPSG:4326 around (lon0 + n step / 2, lat0 - n step / 2)."""
    lon = lon0 + step * (np.arange(n) + 0.5)
    lat = lat0 - step * (np.arange(n) + 0.5)
    lon_c, lat_c = lon.mean(), lat.mean()
    r = np.hypot((lon[None, :] - lon_c) * 88000.0, (lat[:, None] - lat_c) * 111000.0)
    z = 500.0 + np.clip(40.0 - 0.05 * r, 0.0, None)
    path = write_tif(tmp_path / "lonlat.tif", z, Affine(step, 0, lon0, 0, -step, lat0),
                     crs="EPSG:4326", dtype="float64")
    return path, (lon_c, lat_c)


def test_a_lonlat_dem_is_reprojected_to_utm_never_read_as_metres(tmp_path):
    path, (lon_c, lat_c) = _lonlat_dem(tmp_path)
    with pytest.warns(ReprojectionWarning, match="EPSG:32633"):
        grid = read_dem(path)
    georef = grid.georef
    assert georef.epsg == 32633  # UTM 33N (12 to 18 E) holds 13.5 E, 37.75 N
    assert "reprojected" in georef.note and "EPSG:32633" in georef.note
    assert grid.dx == grid.dy
    assert 40.0 < grid.dx < 60.0  # 0.0005 deg of latitude is 55 m, of longitude 44 m
    # the extent in metres is what 40 x 0.0005 degrees is there (not 0.02 "metres")
    width = grid.x_of_node.max() - grid.x_of_node.min()
    assert 1600.0 < width < 1900.0
    # the summit lands where lon/lat says
    z = grid.at_node[FIELD]
    top = np.nanargmax(z)
    x_c, y_c = to_grid_xy(grid, lon_c, lat_c)
    assert np.hypot(grid.x_of_node[top] - x_c, grid.y_of_node[top] - y_c) < 2 * grid.dx
    # outside the source footprint (turned by the meridian convergence): NaN and closed
    assert np.isnan(z).any()
    assert np.all(grid.status_at_node[np.isnan(z)] == NodeStatus.CLOSED)
    with pytest.raises(ValueError, match="longitude and latitude.*UTM"):
        read_dem(path, geographic="refuse")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ReprojectionWarning)
        fine = read_dem(path, resolution=25.0)
    assert fine.dx == 25.0


def test_esri_ascii_and_netcdf_in_lonlat_are_refused_or_reprojected(tmp_path):
    from pyproj import CRS

    text = "\n".join(["NCOLS 5", "NROWS 4", "XLLCORNER 15.0", "YLLCORNER 37.7",
                      "CELLSIZE 0.001", "NODATA_VALUE -9999"]
                     + [" ".join(["100"] * 5)] * 4) + "\n"
    asc = tmp_path / "dem.asc"
    asc.write_text(text)
    (tmp_path / "dem.prj").write_text(CRS.from_epsg(4326).to_wkt(version="WKT1_ESRI"))
    with pytest.raises(ValueError, match="dem.asc is in longitude and latitude.*read_dem"):
        read_esri_ascii(asc)
    with pytest.warns(ReprojectionWarning):
        grid = read_dem(asc)
    assert grid.georef.epsg == 32633 and grid.dx > 50.0
    # a projected .prj is kept
    (tmp_path / "dem.prj").write_text(CRS.from_epsg(32633).to_wkt(version="WKT1_ESRI"))
    grid = read_esri_ascii(asc)
    assert grid.georef.pyproj_crs.equals(CRS.from_epsg(32633), ignore_axis_order=True)

    import xarray as xr

    lon = 15.0 + 0.001 * np.arange(5)
    lat = 37.7 + 0.001 * np.arange(4)
    ds = xr.Dataset({"topographic__elevation": (("y", "x"), np.full((4, 5), 100.0),
                                                {"grid_mapping": "spatial_ref"})},
                    coords={"x": ("x", lon, {"units": "degrees_east"}),
                            "y": ("y", lat, {"units": "degrees_north"})})
    ds["spatial_ref"] = ((), 0, {"crs_wkt": CRS.from_epsg(4326).to_wkt()})
    ds.to_netcdf(tmp_path / "dem.nc")
    with pytest.raises(ValueError, match="longitude and latitude"):
        read_netcdf_dem(tmp_path / "dem.nc")
    with pytest.warns(ReprojectionWarning):
        grid = read_dem(tmp_path / "dem.nc")
    assert grid.georef.epsg == 32633


def test_to_grid_xy_and_the_georef_checks(tmp_path):
    from landlab import RasterModelGrid

    path = write_tif(tmp_path / "dem.tif", np.ones((4, 4)),
                     Affine(30.0, 0, 499940.0, 0, -30.0, 4180000.0))
    grid = read_dem(path)
    x, y = to_grid_xy(grid, 15.0, 37.75)  # UTM 33N: central meridian 15 E
    assert abs(x - 500000.0) < 1e-6 and 4178000.0 < y < 4180000.0
    xs, ys = to_grid_xy(grid, [x, x + 30.0], [y, y], crs="EPSG:32633")
    np.testing.assert_allclose(xs, [x, x + 30.0])
    with pytest.raises(ValueError, match="finite"):
        to_grid_xy(grid, np.nan, 0.0)
    with pytest.raises(ValueError, match="cannot convert"):
        to_grid_xy(grid, 15.0, 95.0)  # no such latitude
    with pytest.raises(ValueError, match="crs"):
        to_grid_xy(grid, 0.0, 0.0, crs="EPSG:nonsense")
    with pytest.raises(ValueError, match="no coordinate reference system"):
        to_grid_xy(RasterModelGrid((3, 3)), 0.0, 0.0)
    other = RasterModelGrid((3, 3))
    other.georef = grid.georef  # copied to a grid of another geometry
    with pytest.raises(ValueError, match="does not match"):
        get_georef(other)
    with pytest.raises(ValueError, match="transform"):
        GeoReference("EPSG:32633", (1.0, 0.0))
    assert set_georef(other, None) is None and get_georef(other) is None


def test_a_dem_in_feet_is_reprojected_never_read_as_metres(tmp_path):
    # California zone 5 (US survey feet), 100 ft pixels
    path = write_tif(tmp_path / "feet.tif", np.full((8, 8), 300.0),
                     Affine(100.0, 0, 6500000.0, 0, -100.0, 1900000.0), crs="EPSG:2229")
    with pytest.warns(ReprojectionWarning, match="US survey foot"):
        grid = read_dem(path)
    assert grid.georef.pyproj_crs.axis_info[0].unit_name == "metre"
    assert 25.0 < grid.dx < 35.0  # 100 ft is 30.5 m
    with pytest.raises(ValueError, match="US survey foot"):
        read_dem(path, geographic="refuse")
