"""Tests of the netCDF time series (landlab_lava.io.netcdf) and DEM readers."""

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import xarray as xr
from landlab import RasterModelGrid
from landlab.grid.nodestatus import NodeStatus

from landlab_lava import LavaFlow
from landlab_lava.io.netcdf import (
    NetCDFWriter,
    STANDARD_NAMES,
    open_output,
    open_particles,
    sibling_paths,
)
from landlab_lava.rheology import Newtonian


def _small_flow():
    """A few hundred particles of lava slumping on a gentle slope."""
    grid = RasterModelGrid((9, 12), xy_spacing=1.0, xy_of_lower_left=(100.0, 200.0))
    grid.add_field("topographic__elevation", 0.05 * grid.x_of_node, at="node")
    grid.status_at_node[grid.nodes_at_top_edge] = NodeStatus.CLOSED
    lava = LavaFlow(grid, particle_spacing=0.5, rheology=Newtonian(1e3), thermal=True)
    lava.add_lava(x=104.0, y=204.0, radius=1.5, height=1.0, temperature=1150.0)
    return grid, lava


def _run_and_write(tmp_path, n_slices=3, dt=0.05, particles=True, **kwargs):
    grid, lava = _small_flow()
    path = tmp_path / "run.nc"
    fields, snapshots, times = [], [], []
    with NetCDFWriter(path, grid, particles=particles, **kwargs) as writer:
        for k in range(n_slices):
            if k:
                lava.run_one_step(dt)
            writer.write(lava)
            fields.append({name: grid.at_node[name].copy() for name in writer.fields})
            snapshots.append(lava.particles)
            times.append(lava.time)
    return grid, lava, path, writer, fields, snapshots, times


def test_series_reopens_with_the_in_memory_fields(tmp_path):
    grid, lava, path, writer, fields, _, times = _run_and_write(tmp_path)
    node_fields = [name for name, meta in LavaFlow._info.items() if meta["mapping"] == "node"]
    assert writer.fields == node_fields
    assert writer.n_slices == 3
    with xr.open_dataset(path) as ds:  # plain xarray decodes CF times to dates
        np.testing.assert_array_equal(
            (ds["time"].values - np.datetime64("1970-01-01")) / np.timedelta64(1, "s"), times)
    with xr.open_dataset(path, decode_times=False) as ds:  # plain xarray, no helper
        assert ds.sizes["time"] == 3
        np.testing.assert_array_equal(ds["time"].values, times)
        assert ds["time"].attrs["units"] == "seconds since 1970-01-01 00:00:00"
        assert ds["time"].attrs["standard_name"] == "time"
        np.testing.assert_array_equal(ds["x"].values, 100.0 + np.arange(12))
        np.testing.assert_array_equal(ds["y"].values, 200.0 + np.arange(9))
        assert ds["x"].attrs["units"] == "m" and ds["y"].attrs["units"] == "m"
        assert int(ds["complete_slices"]) == 3
        assert ds.attrs["Conventions"].startswith("CF")
        for name in node_fields:
            var = ds[name]
            assert var.dims == ("time", "y", "x")
            units = LavaFlow._info[name]["units"]
            assert var.attrs["units"] == {"degC": "degree_Celsius"}.get(units, units)
            assert var.attrs["long_name"] == LavaFlow._info[name]["doc"]
            for k in range(3):
                np.testing.assert_array_equal(
                    var.values[k], fields[k][name].reshape(grid.shape), err_msg=f"{name} {k}")
        assert ds["topographic__elevation"].attrs["standard_name"] == STANDARD_NAMES[
            "topographic__elevation"]
    # The lava moved: the slices differ.
    assert not np.array_equal(fields[0]["lava__thickness"], fields[-1]["lava__thickness"])
    with open_output(path) as ds:
        assert ds.sizes["time"] == 3


def test_particle_snapshots_round_trip(tmp_path):
    *_, path, writer, _, snapshots, times = _run_and_write(tmp_path)
    assert writer.particles_path == sibling_paths(path)["particles"]
    for k, expected in enumerate(snapshots):
        got = open_particles(path, slice=k)
        assert got.attrs["time"] == times[k]
        np.testing.assert_array_equal(got["particle"].values, expected["particle"].values)
        for name in ("x", "y", "z", "vx", "vy", "vz", "temperature", "density",
                     "is_surface", "is_solid"):
            assert got[name].dtype == expected[name].dtype, name
            np.testing.assert_array_equal(got[name].values, expected[name].values, name)
        assert got["x"].attrs["units"] == "m"
    with open_particles(path) as obs:  # the raw list of observations
        assert obs.sizes["obs"] == sum(s.sizes["particle"] for s in snapshots)
        assert set(np.unique(obs["slice"].values)) == {0, 1, 2}
    last = open_particles(path.with_name("run_particles.nc"), slice=-1)
    assert last.attrs["slice"] == 2
    with pytest.raises(IndexError, match="slice 3"):
        open_particles(path, slice=3)


def test_landlab_reads_the_grid_and_the_final_state(tmp_path):
    from landlab.io.netcdf import from_netcdf

    grid, lava, path, writer, fields, _, times = _run_and_write(tmp_path, particles=False)
    assert writer.particles_path is None
    assert not sibling_paths(path)["particles"].exists()
    # The series: Landlab rebuilds the raster and its node status.
    series_grid = from_netcdf(path)
    assert series_grid.shape == grid.shape
    assert (series_grid.dx, series_grid.dy) == (grid.dx, grid.dy)
    assert tuple(series_grid.xy_of_lower_left) == tuple(grid.xy_of_lower_left)
    np.testing.assert_array_equal(series_grid.status_at_node, grid.status_at_node)
    # The final state, in Landlab's own layout.
    final = from_netcdf(writer.final_path)
    assert final.shape == grid.shape
    np.testing.assert_array_equal(final.status_at_node, grid.status_at_node)
    for name in writer.fields:
        np.testing.assert_array_equal(final.at_node[name], fields[-1][name], err_msg=name)
    names = sorted(os.listdir(tmp_path))
    assert names == ["run.nc", "run_final.nc"]  # no temporary file left


def test_writer_options_and_errors(tmp_path):
    grid, lava = _small_flow()
    path = tmp_path / "some.nc"
    writer = NetCDFWriter(path, grid, fields=["lava__thickness"], final=False,
                          attrs={"title": "a test", "scene_file": "x.toml"})
    writer.write(lava)
    with pytest.raises(ValueError, match="after the last slice"):
        writer.write(lava)  # same time again
    writer.close()
    with pytest.raises(ValueError, match="closed"):
        writer.write(lava)
    with xr.open_dataset(path) as ds:
        assert [v for v in ds.data_vars if ds[v].dims[:1] == ("time",)] == ["lava__thickness"]
        assert ds.attrs["title"] == "a test" and ds.attrs["scene_file"] == "x.toml"
    assert sorted(os.listdir(tmp_path)) == ["some.nc"]

    with pytest.raises(ValueError, match="folder"):
        NetCDFWriter(tmp_path / "missing" / "a.nc", grid)
    with pytest.raises(ValueError, match="no_such_field"):
        NetCDFWriter(tmp_path / "b.nc", grid, fields=["no_such_field"]).write(lava)
    with pytest.raises(ValueError, match="particles"):
        NetCDFWriter(tmp_path / "c.nc", grid, particles="yes")
    with pytest.raises(FileNotFoundError):
        open_output(tmp_path / "nothing.nc")


# ------------------------------------------------------------- interruption
_CHILD = textwrap.dedent(
    r"""
    import hashlib, sys
    import numpy as np
    import xarray as xr
    from landlab import RasterModelGrid
    from landlab_lava.io.netcdf import NetCDFWriter

    INFO = {
        name: {"mapping": "node", "units": "m", "doc": f"field {name}"}
        for name in ("a__thickness", "b__thickness", "c__temperature", "d__time")
    }

    def checksum(values):
        values = np.where(np.isnan(values), -1.0e300, values)
        return hashlib.sha256(np.ascontiguousarray(values, dtype="<f8").tobytes()).hexdigest()

    class Flow:
        _info = INFO

        def __init__(self, grid):
            self.grid, self.time, self._particles = grid, 0.0, None

        @property
        def particles(self):
            return self._particles

    path, rows, cols = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    grid = RasterModelGrid((rows, cols), xy_spacing=1.0)
    for name in INFO:
        grid.add_zeros(name, at="node")
    flow = Flow(grid)
    rng = np.random.default_rng(1)
    writer = NetCDFWriter(path, grid, particles=True, final=False)
    for k in range(100000):
        flow.time = 0.5 * k
        for name in INFO:
            values = rng.standard_normal(grid.number_of_nodes)
            values[rng.random(grid.number_of_nodes) < 0.1] = np.nan
            grid.at_node[name][:] = values
        n = 50 + 7 * k
        flow._particles = xr.Dataset(
            {"x": ("particle", rng.standard_normal(n)),
             "is_solid": ("particle", rng.random(n) < 0.5)},
            coords={"particle": np.arange(n)})
        fields = "".join(checksum(grid.at_node[name]) for name in INFO)
        print(f"begin {k} {fields} {n} {checksum(flow._particles['x'].values)}", flush=True)
        writer.write(flow)
        print(f"done {k}", flush=True)
    """
)


def _checksum(values):
    values = np.where(np.isnan(values), -1.0e300, values)
    return hashlib.sha256(np.ascontiguousarray(values, dtype="<f8").tobytes()).hexdigest()


@pytest.mark.parametrize("delay", [0.0, 0.003, 0.011, 0.029])
def test_sigkill_mid_run_leaves_every_complete_slice(tmp_path, delay):
    script = tmp_path / "child.py"
    script.write_text(_CHILD)
    path = tmp_path / "killed.nc"
    child = subprocess.Popen(
        [sys.executable, str(script), str(path), "150", "180"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    begun, done = {}, set()
    try:
        deadline = time.monotonic() + 60.0
        while len(done) < 2:
            line = child.stdout.readline()
            if not line:
                pytest.fail(f"the writer stopped early: {child.stderr.read()}")
            word, k, *rest = line.split()
            if word == "begin":
                begun[int(k)] = rest
            else:
                done.add(int(k))
            assert time.monotonic() < deadline, "the writer is too slow"
        time.sleep(delay)
    finally:
        child.send_signal(signal.SIGKILL)
        out, _ = child.communicate()
    assert child.returncode == -signal.SIGKILL
    for line in out.splitlines():  # what it printed before it died
        word, k, *rest = line.split()
        if word == "begin":
            begun[int(k)] = rest
        else:
            done.add(int(k))

    names = ("a__thickness", "b__thickness", "c__temperature", "d__time")
    with xr.open_dataset(path) as raw:  # opens, as it is
        assert raw.sizes["time"] >= len(done)
    with open_output(path) as ds:
        n = ds.sizes["time"]
        assert len(done) <= n <= len(begun)
        assert n >= 2
        np.testing.assert_array_equal(ds["time"].values, 0.5 * np.arange(n))
        for k in range(n):
            fields = "".join(_checksum(ds[name].values[k].ravel()) for name in names)
            assert fields == begun[k][0], f"slice {k} differs from what was written"
    for k in range(n):
        snapshot = open_particles(path, slice=k)
        assert snapshot.sizes["particle"] == int(begun[k][1])
        assert _checksum(snapshot["x"].values) == begun[k][2]
        assert snapshot["is_solid"].dtype == bool


def test_a_slice_without_particles_keeps_its_time(tmp_path):
    grid = RasterModelGrid((6, 6), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.5, thermal=False)
    path = tmp_path / "empty.nc"
    with NetCDFWriter(path, grid, particles=True) as writer:
        writer.write(lava)
        lava.run_one_step(0.02)
        writer.write(lava)
    snapshot = open_particles(path, slice=1)
    assert snapshot.sizes["particle"] == 0
    assert snapshot.attrs["time"] == pytest.approx(0.02)
    assert set(snapshot.data_vars) >= {"x", "y", "z", "temperature", "is_surface"}
