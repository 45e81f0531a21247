"""Scene files with GeoTIFF DEMs and vents in lon/lat, GeoTIFFs out of
``landlab-lava run``; first contact with the command line."""

import json
import os

import numpy as np
import pytest
import rasterio
from affine import Affine

from landlab_lava import cli
from landlab_lava.io import to_grid_xy
from landlab_lava.scenes.files import SceneError, build_scene, load_scene

TRANSFORM = Affine(2.0, 0.0, 512300.0, 0.0, -2.0, 4181240.0)  # UTM 33N, 2 m


def _dem(folder, nodata_hole=True):
    n_rows, n_cols = 16, 20
    col = np.arange(n_cols)[None, :]
    row = np.arange(n_rows)[:, None]
    image = 12.0 - 0.2 * col + 0.0 * row
    if nodata_hole:
        image[1:3, 15:17] = -9999.0
    path = folder / "dem.tif"
    with rasterio.open(path, "w", driver="GTiff", height=n_rows, width=n_cols, count=1,
                       dtype="float32", crs="EPSG:32633", nodata=-9999.0,
                       transform=TRANSFORM) as dst:
        dst.write(image.astype(np.float32), 1)
    return path


def _lonlat_of(x, y):
    from pyproj import Transformer

    return Transformer.from_crs("EPSG:32633", "EPSG:4326", always_xy=True).transform(x, y)


SCENE = """
title = "GeoTIFF to GeoTIFF"
[dem]
kind = "geotiff"
path = "dem.tif"
[[vents]]
x = {lon!r}
y = {lat!r}
crs = "EPSG:4326"
effusion_rate = 4.0
temperature = 1150.0
radius = 1.0
[rheology]
law = "newtonian"
viscosity = 1.0e3
[thermal]
enabled = false
[run]
duration = 0.2
output_interval = 0.1
particle_spacing = 0.5
method = "wcsph"
output = "out/flow.nc"
start_date = 2021-09-19T14:10:00Z
gis_formats = ["geotiff", "esri_ascii"]
"""


def test_geotiff_to_geotiff_run_from_a_scene_file(tmp_path, monkeypatch, capsys):
    rioxarray = pytest.importorskip("rioxarray")
    monkeypatch.chdir(tmp_path)
    dem = _dem(tmp_path)
    x, y = 512300.0 + 9.0, 4181240.0 - 15.0  # a node centre in the DEM's CRS
    lon, lat = _lonlat_of(x, y)
    scene = tmp_path / "flow.toml"
    scene.write_text(SCENE.format(lon=lon, lat=lat))
    loaded = load_scene(scene)
    vent = loaded["vents"][0]
    assert (vent.x, vent.y) == pytest.approx((x, y), abs=1e-6)  # lon/lat to UTM
    assert loaded["grid"].georef.epsg == 32633
    assert loaded["settings"].gis_formats == ("geotiff", "esri_ascii")

    assert cli.main(["run", str(scene), "--no-progress", "--no-maps"]) == 0
    out = tmp_path / "out"
    names = sorted(os.listdir(out))
    products = ["thickness", "max_thickness", "arrival_time", "deposit", "inundation"]
    assert names == sorted(["flow.nc", "flow_final.nc"]
                           + [f"flow_{p}.{ext}" for p in products for ext in ("tif", "asc",
                                                                              "prj")]
                           + ["flow_inundation.geojson"])
    source = rioxarray.open_rasterio(dem)
    hole = source.values[0] == -9999.0
    for product in products:
        da = rioxarray.open_rasterio(out / f"flow_{product}.tif")
        assert da.rio.crs == source.rio.crs
        assert da.rio.transform() == source.rio.transform()
        assert da.rio.bounds() == source.rio.bounds()
        assert np.all(da.values[0][hole] == da.rio.nodata)
    thickness = rioxarray.open_rasterio(out / "flow_thickness.tif", masked=True).values[0]
    assert np.nansum(thickness) > 0  # lava came out, at the vent
    row, col = np.unravel_index(np.nanargmax(thickness), thickness.shape)
    cx, cy = TRANSFORM.c + (col + 0.5) * 2.0, TRANSFORM.f - (row + 0.5) * 2.0
    assert np.hypot(cx - x, cy - y) <= 4.0
    outline = json.loads((out / "flow_inundation.geojson").read_text())
    assert outline["features"] and outline["crs"]["properties"]["name"].endswith("32633")
    import xarray as xr

    with xr.open_dataset(out / "flow.nc", decode_times=False) as ds:
        assert ds["time"].attrs["units"] == "seconds since 2021-09-19 14:10:00"
        assert "spatial_ref" in ds and ds["lava__thickness"].attrs["grid_mapping"] == (
            "spatial_ref")
    report = capsys.readouterr().out
    assert f"wrote {os.path.join('out', 'flow_thickness.tif')}" in report


def _scene(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_scene_dem_and_vent_crs_errors(tmp_path):
    _dem(tmp_path)
    base = '[dem]\nkind = "geotiff"\npath = "dem.tif"\n[run]\nduration = 0.1\n'
    vent = "[[vents]]\nx = {x}\ny = {y}\neffusion_rate = 1.0\n{extra}"
    cases = [
        (base.replace('kind = "geotiff"\n', "") + vent.format(x=512310.0, y=4181220.0,
                                                               extra=""), None),
        (base + vent.format(x=13.0, y=37.7, extra='crs = "EPSG:4326"\n'),
         "[[vents]] #1 x, y"),  # lon/lat far outside the DEM
        (base + vent.format(x=0.0, y=0.0, extra='crs = "EPSG:nope"\n'), "[[vents]] #1 crs"),
        (base.replace('"dem.tif"', '"dem.tif"\nband = 2') + vent.format(
            x=512310.0, y=4181220.0, extra=""), "[dem] path: band"),
        (base.replace('"dem.tif"', '"dem.tif"\ngeographic = "maybe"'), "[dem] geographic"),
        (base.replace('"dem.tif"', '"dem.tif"\ncolour = 1'), "[dem] colour is an unknown key"),
        (base.replace("duration = 0.1", 'duration = 0.1\nstart_date = "soon"'),
         "[run] start_date"),
        (base.replace("duration = 0.1", 'duration = 0.1\ngis_formats = ["png"]'),
         "[run] gis_formats"),
        (base.replace("duration = 0.1", "duration = 0.1\ninundation_threshold = -1"),
         "[run] inundation_threshold"),
        ('[dem]\nkind = "cone"\n[run]\nduration = 0.1\n'
         + vent.format(x=1.0, y=1.0, extra='crs = "EPSG:4326"\n'),
         "needs a DEM with a coordinate reference system"),
    ]
    for text, words in cases:
        path = _scene(tmp_path, text)
        if words is None:
            assert load_scene(path)["grid"].georef.epsg == 32633  # kind left out: a raster
            continue
        with pytest.raises(SceneError) as info:
            load_scene(path)
        assert str(info.value).startswith("s.toml: ") and words in str(info.value), (
            words, str(info.value))


def test_a_scene_with_no_vents_and_no_lava_says_so(tmp_path, capsys):
    path = _scene(tmp_path, '[dem]\nkind = "cone"\n[run]\nduration = 1.0\noutput = "o/a.nc"\n')
    load_scene(path)  # a valid scene file ...
    with pytest.raises(SceneError, match="no \\[\\[vents\\]\\] and no \\[\\[lava\\]\\]"):
        build_scene(path)  # ... but nothing to run
    assert cli.main(["run", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("landlab-lava: error: s.toml: the scene has no [[vents]]")
    assert not (tmp_path / "o").exists()


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        cli.build_parser().parse_args(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith("landlab-lava ") and out.split()[1][0].isdigit()
    assert cli.main(["--version"]) == 0


def test_the_compile_message_is_said_once_and_only_on_a_cold_cache(monkeypatch, capsys):
    monkeypatch.setattr(cli, "_ANNOUNCED", False)
    monkeypatch.setattr(cli, "kernel_cache", lambda: (0, 40))
    assert cli.announce_compilation() is True
    err = capsys.readouterr().err
    assert "compiling" in err and f"about {cli.COLD_COMPILE_SECONDS} s" in err
    assert "landlab-lava warmup" in err
    assert cli.announce_compilation() is False  # once
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(cli, "_ANNOUNCED", False)
    monkeypatch.setattr(cli, "kernel_cache", lambda: (12, 40))
    assert cli.announce_compilation() is False
    assert capsys.readouterr().err == ""


def test_kernel_cache_counts_the_solver_kernels():
    cached, total = cli.kernel_cache()
    assert total >= 10 and 0 <= cached <= total


def test_warmup_runs_each_method(monkeypatch, capsys):
    runs = []

    class FakeLava:
        def __init__(self, grid, vents, particle_spacing, rheology, thermal, method):
            runs.append((method, bool(thermal)))

        def add_lava(self, **kwargs):
            pass

        def run_one_step(self, dt):
            pass

    class Anything:
        def __init__(self, *args, **kwargs):
            pass

        @classmethod
        def basalt(cls):
            return cls()

    monkeypatch.setattr(cli, "_import_solver",
                        lambda: (FakeLava, Anything, Anything, Anything, Anything))
    assert cli.main(["warmup"]) == 0
    assert runs == [("wcsph", True), ("wcsph", False), ("implicit", True),
                    ("implicit", False)]
    out = capsys.readouterr().out
    assert "kernels cached" in out and "warm-up took" in out


def test_a_lonlat_geotiff_scene_is_reprojected_and_says_so(tmp_path):
    from landlab_lava.io import ReprojectionWarning

    n, step, lon0, lat0 = 20, 0.0002, 13.49, 37.76
    path = tmp_path / "lonlat.tif"
    with rasterio.open(path, "w", driver="GTiff", height=n, width=n, count=1,
                       dtype="float32", crs="EPSG:4326", nodata=-9999.0,
                       transform=Affine(step, 0, lon0, 0, -step, lat0)) as dst:
        dst.write(np.full((n, n), 100.0, dtype=np.float32), 1)
    lon, lat = lon0 + 0.5 * n * step, lat0 - 0.5 * n * step
    text = (f'[dem]\npath = "lonlat.tif"\nresolution = 10.0\n[run]\nduration = 0.1\n'
            f'[[vents]]\nx = {lon}\ny = {lat}\ncrs = "EPSG:4326"\neffusion_rate = 1.0\n')
    scene = _scene(tmp_path, text)
    with pytest.warns(ReprojectionWarning, match=r"s.toml: \[dem\] .*EPSG:32633"):
        loaded = load_scene(scene)
    grid = loaded["grid"]
    assert grid.georef.epsg == 32633 and grid.dx == 10.0
    vent = loaded["vents"][0]
    assert (vent.x, vent.y) == pytest.approx(to_grid_xy(grid, lon, lat))
    scene.write_text(text.replace("resolution = 10.0", 'geographic = "refuse"'))
    with pytest.raises(SceneError, match="longitude and latitude"):
        load_scene(scene)
