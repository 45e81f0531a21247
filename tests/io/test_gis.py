"""GIS products (landlab_lava.io.gis) of a run on a georeferenced DEM: the
same CRS and transform as the DEM, NODATA masked, NaN declared as nodata."""

import json

import numpy as np
import pytest
import rasterio
from affine import Affine
from landlab.grid.nodestatus import NodeStatus

from landlab_lava import LavaFlow, Vent
from landlab_lava.io import ReprojectionWarning, read_dem, to_grid_xy
from landlab_lava.io.gis import (
    MASK_NODATA,
    NODATA,
    inundation_mask,
    write_gis_products,
    write_raster,
)
from landlab_lava.rheology import Newtonian

X0, Y_TOP, DX = 512340.0, 4181200.0, 2.0  # UTM 33N


def _utm_dem(tmp_path, n_rows=14, n_cols=18):
    """A 2 m DEM in UTM sloping to the east, with a NODATA hole, north up."""
    col = np.arange(n_cols)[None, :]
    row = np.arange(n_rows)[:, None]
    image = 10.0 - 0.1 * DX * col + 0.01 * row + 0.0 * row * col
    image[2:4, 12:14] = -9999.0  # a hole in the north-east
    path = tmp_path / "dem.tif"
    with rasterio.open(path, "w", driver="GTiff", height=n_rows, width=n_cols, count=1,
                       dtype="float64", crs="EPSG:32633", nodata=-9999.0,
                       transform=Affine(DX, 0.0, X0, 0.0, -DX, Y_TOP)) as dst:
        dst.write(image, 1)
    return path


def _short_run(grid, x, y, duration=0.3):
    lava = LavaFlow(grid, vents=[Vent(x=x, y=y, effusion_rate=2.0, temperature=1150.0,
                                      radius=1.0)],
                    particle_spacing=0.5, rheology=Newtonian(1e3), thermal=True,
                    method="wcsph")
    lava.add_lava(x=x + 6.0, y=y, radius=1.5, height=1.0, temperature=1150.0)
    lava.run_one_step(duration)
    return lava


def test_geotiff_in_run_write_geotiff_out_with_the_same_crs_and_transform(tmp_path):
    rioxarray = pytest.importorskip("rioxarray")
    path = _utm_dem(tmp_path)
    grid = read_dem(path)
    x, y = X0 + 10.0, Y_TOP - 14.0
    lava = _short_run(grid, x, y)
    assert lava.stats["n_particles"] > 0
    out = tmp_path / "gis"
    out.mkdir()
    written = write_gis_products(grid, out, stem="run", formats=("geotiff", "esri_ascii"))
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [f"run_{name}.{ext}" for name in ("thickness", "max_thickness", "arrival_time",
                                          "deposit", "inundation") for ext in ("tif", "asc")]
        + [f"run_{name}.prj" for name in ("thickness", "max_thickness", "arrival_time",
                                          "deposit", "inundation")]
        + ["run_inundation.geojson"])
    assert set(written) >= {"thickness", "max_thickness", "arrival_time", "deposit",
                            "inundation", "outline", "thickness_asc"}
    source = rioxarray.open_rasterio(path)
    hole = (source.values[0] == -9999.0)
    assert hole.sum() == 4
    for name, field in (("thickness", "lava__thickness"),
                        ("max_thickness", "lava__max_thickness"),
                        ("arrival_time", "lava__arrival_time"),
                        ("deposit", "lava_deposit__thickness")):
        da = rioxarray.open_rasterio(written[name])
        assert da.rio.crs == source.rio.crs
        assert da.rio.bounds() == source.rio.bounds()
        assert da.rio.transform() == source.rio.transform()
        assert da.rio.nodata == NODATA
        image = da.values[0]
        expected = np.asarray(grid.at_node[field]).reshape(grid.shape)[::-1]
        # the DEM's NODATA pixels are nodata here too
        assert np.all(image[hole] == NODATA), name
        valid = ~hole & np.isfinite(expected)
        np.testing.assert_array_equal(image[valid], expected[valid].astype(np.float32))
        assert np.all(image[~np.isfinite(expected)] == NODATA), name
    # NaN (never reached) is declared nodata, not written as NaN
    arrival = rioxarray.open_rasterio(written["arrival_time"], masked=True).values[0]
    reached = np.isfinite(np.asarray(grid.at_node["lava__arrival_time"]).reshape(
        grid.shape)[::-1])
    assert reached.any() and (~reached & ~hole).any()
    np.testing.assert_array_equal(np.isfinite(arrival), reached & ~hole)
    mask = rioxarray.open_rasterio(written["inundation"]).values[0]
    assert rioxarray.open_rasterio(written["inundation"]).rio.nodata == MASK_NODATA
    assert np.all(mask[hole] == MASK_NODATA)
    np.testing.assert_array_equal(
        mask[~hole] == 1, inundation_mask(grid).reshape(grid.shape)[::-1][~hole])
    # ESRI ASCII: same values and a .prj with the CRS
    with rasterio.open(written["thickness_asc"]) as asc:
        assert asc.crs.to_epsg() == 32633
        assert tuple(asc.bounds) == tuple(source.rio.bounds())
    # the outline: polygons in the CRS, inside the DEM, covering the inundated cells
    outline = json.loads(written["outline"].read_text())
    assert outline["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32633"
    left, bottom, right, top = source.rio.bounds()
    area = 0.0
    for feature in outline["features"]:
        ring = np.asarray(feature["geometry"]["coordinates"][0])
        assert ring[:, 0].min() >= left and ring[:, 0].max() <= right
        assert ring[:, 1].min() >= bottom and ring[:, 1].max() <= top
        area += feature["properties"]["area_m2"]
    assert area == pytest.approx(inundation_mask(grid).sum() * DX * DX)


def test_a_lonlat_dem_run_keeps_the_erupted_volume_on_the_grid(tmp_path):
    n, step = 30, 0.0002  # about 18 m by 22 m pixels near 13.5 E, 37.75 N
    lon0, lat0 = 13.49, 37.76
    lon = lon0 + step * (np.arange(n) + 0.5)
    lat = lat0 - step * (np.arange(n) + 0.5)
    z = 100.0 + 0.0 * lon[None, :] + 0.0 * lat[:, None]  # flat: the lava stays put
    path = tmp_path / "lonlat.tif"
    with rasterio.open(path, "w", driver="GTiff", height=n, width=n, count=1,
                       dtype="float64", crs="EPSG:4326", nodata=-9999.0,
                       transform=Affine(step, 0, lon0, 0, -step, lat0)) as dst:
        dst.write(z, 1)
    with pytest.warns(ReprojectionWarning):
        grid = read_dem(path, resolution=10.0)
    assert grid.georef.epsg == 32633 and grid.dx == grid.dy == 10.0
    x, y = to_grid_xy(grid, lon.mean(), lat.mean())  # the vent given in lon/lat
    lava = LavaFlow(grid, vents=[Vent(x=x, y=y, effusion_rate=50.0, temperature=1150.0,
                                      radius=4.0)],
                    particle_spacing=2.0, rheology=Newtonian(1e4), thermal=False,
                    method="wcsph")
    lava.run_one_step(1.0)
    stats = lava.stats
    assert stats["lost_volume"] == 0.0
    on_grid = float(np.nansum(grid.at_node["lava__thickness"])) * grid.dx * grid.dy
    particle_volume = 2.0**3
    # the vent emits whole particles: at most one particle behind the erupted volume
    assert stats["erupted_volume"] - particle_volume <= on_grid <= stats["erupted_volume"]
    assert on_grid == pytest.approx(stats["n_particles"] * particle_volume, rel=1e-9)
    assert on_grid >= 4 * particle_volume
    # the lava sits where lon/lat put it
    node = int(np.nanargmax(grid.at_node["lava__thickness"]))
    assert np.hypot(grid.x_of_node[node] - x, grid.y_of_node[node] - y) <= 2 * grid.dx


def test_write_raster_checks_its_arguments(tmp_path):
    from landlab import RasterModelGrid

    grid = RasterModelGrid((3, 4), xy_spacing=(1.0, 2.0))
    with pytest.raises(ValueError, match="format"):
        write_raster(grid, np.zeros(12), tmp_path / "a.tif", format="png")
    with pytest.raises(ValueError, match="12 node values"):
        write_raster(grid, np.zeros(5), tmp_path / "a.tif")
    with pytest.raises(ValueError, match="not a node field"):
        write_raster(grid, "lava__thickness", tmp_path / "a.tif")
    with pytest.raises(ValueError, match="square cells"):
        write_raster(grid, np.zeros(12), tmp_path / "a.asc", format="esri_ascii")
    with pytest.raises(ValueError, match="folder"):
        write_raster(grid, np.zeros(12), tmp_path / "no" / "a.tif")
    with pytest.raises(ValueError, match="infinite"):
        write_raster(grid, np.full(12, np.inf), tmp_path / "a.tif")
    with pytest.raises(ValueError, match="stem"):
        write_gis_products(grid, tmp_path, stem="../x")
    with pytest.raises(ValueError, match="lava__max_thickness"):
        write_gis_products(grid, tmp_path)
    grid.add_zeros("lava__max_thickness", at="node")
    with pytest.raises(ValueError, match="threshold"):
        write_gis_products(grid, tmp_path, threshold=-1.0)
    assert list(tmp_path.iterdir()) == []
    # a grid without CRS: files without one, a GeoJSON without "crs"
    written = write_gis_products(grid, tmp_path)
    with rasterio.open(written["max_thickness"]) as src:
        assert src.crs is None
    assert "crs" not in json.loads(written["outline"].read_text())
    assert written["max_thickness"].parent == tmp_path
    assert not grid.status_at_node.tolist().count(NodeStatus.CLOSED)
