"""The netCDF time series and final-state files are CF-1.8: the IOOS
compliance checker (``compliance-checker --test cf:1.8``) reports no error."""

import json

import numpy as np
import pytest
import xarray as xr
from landlab import RasterModelGrid
from landlab.grid.nodestatus import NodeStatus
from landlab.io.netcdf import from_netcdf
from pyproj import CRS

from landlab_lava import LavaFlow
from landlab_lava.io.georef import set_georef
from landlab_lava.io.netcdf import NetCDFWriter, time_units
from landlab_lava.rheology import Newtonian

pytest.importorskip("compliance_checker", reason="pip install '.[test]' (compliance-checker)")


def cf_check(path, tmp_path):
    """``{"errors": [...], "warnings": [...]}`` of the CF-1.8 check of ``path``.

    Errors are the checker's high-priority failures (its report's
    "Errors"), warnings its medium-priority ones.
    """
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite().load_all_available_checkers()
    out = tmp_path / f"{path.name}.json"
    ComplianceChecker.run_checker(str(path), ["cf:1.8"], 0, "normal",
                                  output_filename=str(out), output_format="json")
    report = json.loads(out.read_text())["cf:1.8"]

    def failed(level):
        return [(item["name"], item["msgs"]) for item in report[level]
                if item["value"][0] < item["value"][1]]

    return {"errors": failed("high_priorities"), "warnings": failed("medium_priorities")}


def _run(tmp_path, crs="EPSG:32633", start_date=None):
    grid = RasterModelGrid((9, 12), xy_spacing=1.0, xy_of_lower_left=(500100.0, 4000200.0))
    grid.add_field("topographic__elevation", 0.05 * grid.x_of_node, at="node")
    grid.status_at_node[grid.nodes_at_top_edge] = NodeStatus.CLOSED
    if crs is not None:
        set_georef(grid, crs)
    lava = LavaFlow(grid, particle_spacing=0.5, rheology=Newtonian(1e3), thermal=True)
    lava.add_lava(x=500104.0, y=4000204.0, radius=1.5, height=1.0, temperature=1150.0)
    path = tmp_path / "run.nc"
    with NetCDFWriter(path, grid, particles=True, start_date=start_date) as writer:
        writer.write(lava)
        lava.run_one_step(0.05)
        writer.write(lava)
    return grid, lava, writer


def test_the_checker_finds_errors_in_a_non_cf_file(tmp_path):
    """The check can fail: a time in plain seconds is a CF error."""
    path = tmp_path / "bad.nc"
    xr.Dataset({"h": (("time",), [1.0, 2.0], {"units": "m"})},
               coords={"time": ("time", [0.0, 1.0], {"units": "s"})},
               attrs={"Conventions": "CF-1.8"}).to_netcdf(path)
    assert cf_check(path, tmp_path)["errors"]


@pytest.mark.parametrize("crs", ["EPSG:32633", None])
def test_series_and_final_file_have_no_cf_error(tmp_path, crs):
    grid, lava, writer = _run(tmp_path, crs=crs)
    series = cf_check(writer.path, tmp_path)
    assert series == {"errors": [], "warnings": []}
    final = cf_check(writer.final_path, tmp_path)
    assert final["errors"] == []
    # the only warnings: Landlab's own layout (at_node: names, fields on (time, node))
    assert sorted({name for name, _ in final["warnings"]}) == [
        "§2.3 Naming Conventions", "§2.4 Dimensions"]
    particles = cf_check(writer.particles_path, tmp_path)
    assert particles["errors"] == []


def test_cf_attributes_and_the_grid_mapping(tmp_path):
    grid, lava, writer = _run(tmp_path, start_date="2021-09-19T14:10:00Z")
    for path in (writer.path, writer.final_path):
        with xr.open_dataset(path, decode_times=False) as ds:
            assert ds.attrs["Conventions"] == "CF-1.8"
            assert ds["time"].attrs["units"] == "seconds since 2021-09-19 14:10:00"
            assert "_FillValue" not in ds["time"].encoding  # CF: none on a coordinate
            crs = CRS.from_cf(ds["spatial_ref"].attrs)
            assert crs.to_epsg() == 32633
            assert CRS.from_wkt(ds["spatial_ref"].attrs["crs_wkt"]).to_epsg() == 32633
            prefix = "at_node:" if path == writer.final_path else ""
            temp = ds[prefix + "lava_surface__temperature"]
            assert temp.attrs["units"] == "degree_Celsius"
            assert temp.attrs["grid_mapping"] == "spatial_ref"
            assert np.isnan(temp.encoding["_FillValue"])
            assert np.isnan(temp.values).any()  # NaN where there is no lava: the fill value
            assert ds[prefix + "topographic__elevation"].attrs["standard_name"] == (
                "surface_altitude")
    with xr.open_dataset(writer.path) as ds:  # decoded: dates from the start
        assert ds["time"].values[-1] == np.datetime64("2021-09-19T14:10:00.050")
    # Landlab still reads the final file, node status and all
    back = from_netcdf(writer.final_path)
    assert back.shape == grid.shape
    np.testing.assert_array_equal(back.status_at_node, grid.status_at_node)
    for name in LavaFlow._info:
        np.testing.assert_array_equal(np.asarray(back.at_node[name]).ravel(),
                                      grid.at_node[name])
    # and the DEM reader gets the CRS back from it
    from landlab_lava.io import read_dem

    dem = read_dem(writer.final_path)
    assert dem.georef.epsg == 32633


def test_time_units_checks_the_date():
    assert time_units("2021-09-19") == "seconds since 2021-09-19 00:00:00"
    with pytest.raises(ValueError, match="start_date"):
        time_units("yesterday")
    with pytest.raises(ValueError, match="start_date"):
        time_units(5)
