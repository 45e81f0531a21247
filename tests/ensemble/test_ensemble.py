"""Ensembles on Dask (issue 15): the same maps whatever the workers, retries
and the failed-run table, resume after SIGKILL, bad entries named."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from landlab_lava.ensemble import Ensemble, EnsembleError, MAPS, run_ensemble  # noqa: E402
from landlab_lava.ensemble import run as ensemble_run  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

SCENE = """
[dem]
kind = "cone"
shape = [{n}, {n}]
spacing = 20.0
height = {height}
radius = {radius}
crater_radius = 30.0
crater_depth = 2.0

[[vents]]
x = "crater"
y = "crater"
effusion_rate = 20.0
radius = 25.0

[rheology]
law = "newtonian"
viscosity = 1e5

[thermal]
enabled = false

[run]
duration = {duration}
method = "sheet"
"""

ENSEMBLE = """
base = "scene.toml"
runs = {runs}
seed = 3
threshold = 0.1
[vary]
vent = {{zone = [[180.0, 240.0], [300.0, 240.0]], width = 40.0}}
effusion_rate = [10.0, 20.0, 40.0]
"rheology.viscosity" = {{loguniform = [1e4, 1e6]}}
"""


def write_case(folder, runs=6, vary=None, n=25, duration=3600.0):
    folder.mkdir(parents=True, exist_ok=True)
    height, radius = (40.0, 220.0) if n == 25 else (60.0, 380.0)
    (folder / "scene.toml").write_text(SCENE.format(n=n, height=height, radius=radius,
                                                    duration=duration))
    text = ENSEMBLE.format(runs=runs) if vary is None else (
        f'base = "scene.toml"\nruns = {runs}\nseed = 3\nthreshold = 0.1\n[vary]\n{vary}\n')
    (folder / "ens.toml").write_text(text)
    return folder / "ens.toml"


def assert_same_maps(a, b):
    for name in MAPS:
        assert np.array_equal(a.maps[name], b.maps[name], equal_nan=True), name


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = write_case(tmp_path_factory.mktemp("serial"))
    return path, run_ensemble(path, output=path.parent / "out", serial=True, progress=False)


def test_serial_maps_are_the_statistics_of_the_runs(serial):
    """Each map is what its definition says, from the runs themselves."""
    path, result = serial
    folder = path.parent / "out" / "runs"
    runs = [ensemble_run.load_run(folder, k) for k in range(6)]
    thick = np.array([r["max_thickness"] for r in runs])
    arrive = np.array([r["arrival_time"] for r in runs])
    assert result.n_ok == 6 and not result.failed
    p = result.maps["probability"]
    assert np.array_equal(p, (thick > 0.1).sum(axis=0) / 6)
    assert 0 < p.max() <= 1 and ((p > 0) & (p < 1)).any()  # the vents differ
    assert np.allclose(result.maps["mean_thickness"], thick.mean(axis=0), rtol=1e-14)
    assert np.array_equal(result.maps["p90_thickness"], np.quantile(thick, 0.9, axis=0))
    earliest = np.min(np.where(np.isnan(arrive), np.inf, arrive), axis=0)
    assert np.array_equal(result.maps["earliest_arrival"],
                          np.where(np.isfinite(earliest), earliest, np.nan), equal_nan=True)
    assert np.isnan(result.maps["earliest_arrival"]).any()  # some nodes never reached
    reached = (~np.isnan(arrive)).sum(axis=0)
    median = result.maps["median_arrival"]
    assert np.isnan(median[reached < 3]).all() and np.isfinite(median[reached >= 4]).all()
    # the products: netCDF with the run table, GeoTIFFs, PNGs
    import rasterio
    import xarray as xr

    stem = path.parent / "out" / "ens"
    with xr.open_dataset(f"{stem}_hazard.nc") as ds:
        assert ds.sizes["run"] == 6 and list(ds["run_status"].values) == ["ok"] * 6
        assert np.allclose(ds["param_rheology_viscosity"].values,
                           [q["rheology.viscosity"] for q in result.parameters])
        assert json.loads(str(ds["param_vent"].values[0])) == result.parameters[0]["vent"]
        assert np.array_equal(ds["probability"].values.ravel(), p)
    with rasterio.open(f"{stem}_probability.tif") as src:
        assert np.allclose(src.read(1)[::-1].ravel(), p)
    assert Path(f"{stem}_probability.png").stat().st_size > 1000


def test_local_cluster_with_2_and_1_workers_gives_the_serial_maps_bitwise(serial, tmp_path):
    path, reference = serial
    two = run_ensemble(path, output=tmp_path / "two", workers=2, progress=False)
    assert two.timing["workers"] == 2 and two.n_run == 6
    # the workers ran this checkout's code
    assert two.timing["worker_modules"] == [str(ROOT / "landlab_lava" / "__init__.py")]
    assert all(w is not None and w > 0 for w in two.timing["warm_up"].values())
    assert_same_maps(two, reference)
    one = run_ensemble(path, output=tmp_path / "one", workers=1, progress=False)
    assert one.timing["workers"] == 1
    assert_same_maps(one, reference)


def test_a_run_that_raises_is_retried_then_listed_with_its_parameters(tmp_path):
    """A fissure zone reaching the DEM's open edge: the runs whose vent falls
    nearest an edge node (x < 10 m) raise, twice; the others complete."""
    path = write_case(tmp_path, runs=8, vary="vent = {zone = [[0.0, 240.0], [60.0, 240.0]]}\n"
                                            "effusion_rate = [10.0, 20.0]")
    expected = [k for k, p in enumerate(Ensemble(path).parameters()) if p["vent"][0] < 10.0]
    assert 0 < len(expected) < 8
    result = run_ensemble(path, workers=2, output=tmp_path / "out", progress=False)
    assert [f["run"] for f in result.failed] == expected
    assert result.attempts == {k: 2 if k in expected else 1 for k in range(8)}
    first = result.failed[0]
    assert first["params"] == result.parameters[expected[0]] and first["attempts"] == 2
    assert "boundary node" in first["error"] and result.n_ok == 8 - len(expected)
    # the statistics are over the runs that finished
    folder = tmp_path / "out" / "runs"
    ok = [k for k in range(8) if k not in expected]
    thick = np.array([ensemble_run.load_run(folder, k)["max_thickness"] for k in ok])
    assert np.array_equal(result.maps["probability"], (thick > 0.1).sum(axis=0) / len(ok))
    assert not any(ensemble_run._run_path(folder, k).exists() for k in expected)
    import xarray as xr

    with xr.open_dataset(tmp_path / "out" / "ens_hazard.nc") as ds:
        assert [k for k, s in enumerate(ds["run_status"].values) if s == "failed"] == expected
        assert [int(a) for a in ds["run_attempts"].values] == [
            2 if k in expected else 1 for k in range(8)]
        assert ds["run_error"].values[expected[0]] == first["error"]
        assert ds.attrs["runs_failed"] == len(expected)
    table = json.loads((tmp_path / "out" / "ens_failed_runs.json").read_text())
    assert [row["params"] for row in table] == [result.parameters[k] for k in expected]


def test_the_command_line_and_a_running_scheduler(serial, tmp_path, capsys):
    """``landlab-lava ensemble`` on a cluster started apart, by its address."""
    from distributed import LocalCluster

    from landlab_lava.cli import main

    path, reference = serial
    env = {"PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None,
                      env=env) as cluster:
        status = main(["ensemble", str(path), "--scheduler", cluster.scheduler_address,
                       "--output", str(tmp_path / "out"), "--no-progress"])
    assert status == 0
    text = capsys.readouterr().out
    assert "6 of 6 runs finished (0 found stored, 6 run now), 0 failed" in text
    import xarray as xr

    with xr.open_dataset(tmp_path / "out" / "ens_hazard.nc") as ds:
        assert np.array_equal(ds["p90_thickness"].values.ravel(),
                              reference.maps["p90_thickness"], equal_nan=True)
    assert main(["ensemble", str(path), "--scheduler", "tcp://x:1", "--workers", "2"]) == 1
    assert "--workers" in capsys.readouterr().err
    # resumed: nothing to run
    assert main(["ensemble", str(path), "--serial", "--output", str(tmp_path / "out"),
                 "--no-progress"]) == 0
    assert "(6 found stored, 0 run now)" in capsys.readouterr().out


def test_a_run_that_fails_once_succeeds_on_its_retry(tmp_path, monkeypatch):
    path = write_case(tmp_path, runs=3)
    calls = []
    real = ensemble_run.run_member

    def flaky(base, data, params, k):
        calls.append(k)
        if k == 1 and calls.count(1) == 1:
            raise RuntimeError("a worker lost its disk")
        return real(base, data, params, k)

    monkeypatch.setattr(ensemble_run, "run_member", flaky)
    result = run_ensemble(path, serial=True, output=tmp_path / "out", progress=False)
    assert calls == [0, 1, 1, 2] and not result.failed and result.n_ok == 3
    assert result.attempts == {0: 1, 1: 2, 2: 1}


def test_resume_after_sigkill_runs_only_the_missing_runs(tmp_path):
    """The driver (a LocalCluster of 2 workers) is killed with SIGKILL after
    some runs are stored; the rerun runs only the others, same maps."""
    path = write_case(tmp_path, runs=10, n=41, duration=14400.0)
    runs = tmp_path / "out" / "runs"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    driver = subprocess.Popen(
        [sys.executable, "-m", "landlab_lava.cli", "ensemble", str(path), "--workers", "2",
         "--no-progress", "--output", str(tmp_path / "out")], env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and len(list(runs.glob("run_*.npz"))) < 2:
        time.sleep(0.01)
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    done = sorted(runs.glob("run_*.npz"))
    assert 2 <= len(done) < 10, "the driver must be killed mid-ensemble"
    stamps = {p.name: p.stat().st_mtime_ns for p in done}
    resumed = run_ensemble(path, workers=2, output=tmp_path / "out", progress=False)
    assert resumed.n_resumed == len(done) and resumed.n_run == 10 - len(done)
    assert sorted(resumed.attempts) == sorted(
        set(range(10)) - {int(p.stem[4:]) for p in done})  # only the missing ones ran
    assert {p.name: p.stat().st_mtime_ns for p in done} == stamps  # not redone
    whole = run_ensemble(path, serial=True, output=tmp_path / "whole", progress=False)
    assert whole.n_run == 10
    assert_same_maps(resumed, whole)


def test_stored_runs_of_another_ensemble_are_refused(tmp_path):
    path = write_case(tmp_path, runs=2)
    run_ensemble(path, serial=True, output=tmp_path / "out", progress=False, write=False)
    path.write_text(path.read_text().replace("seed = 3", "seed = 4"))
    with pytest.raises(ValueError, match="other parameters"):
        run_ensemble(path, serial=True, output=tmp_path / "out", progress=False)


@pytest.mark.parametrize("entry, key", [
    ("vent_x = {uniform = [300.0, 100.0]}", "vent_x"),
    ("vent_x = {uniform = [100.0, 300.0], normal = [1, 2]}", "vent_x"),
    ('"rheology.viscosity" = {loguniform = [0.0, 1e5]}', "rheology.viscosity"),
    ('"rheology.viscosity" = []', "rheology.viscosity"),
    ('"foo.bar" = [1.0]', "foo.bar"),
    ('"vents.2.x" = [100.0]', "vents.2.x"),
    ("vent = {zone = [[0.0, 0.0]], width = 5.0}", "vent"),
    ("vent = {zone = [[100.0, 100.0], [200.0, 200.0]], width = -5.0}", "vent width"),
    ('vent = {probability = "missing.tif"}', "vent"),
    ('vent_x = {zone = [[100.0, 100.0], [200.0, 200.0]]}', "vent_x"),
    ("vent_x = [240.0, 9000.0]", "vent_x"),
    ("effusion_rate = {curve = [[0.0, 1.0], [0.0, 2.0]], scale = 10.0}", "effusion_rate"),
    ('"rheology.viscosty" = [1e4]', "viscosty"),
    ("effusion_rate = {normal = [10.0, 0.0]}", "effusion_rate"),
    ('effusion_rate = [10.0, "a lot"]', "effusion_rate"),
    ('"rheology.viscosity" = {uniform = [-1e4, 1e5]}', "rheology.viscosity"),
    ('"run.method" = ["sheet", "shet"]', "run.method"),
    ("effusion_rate = {curve = [[0.0, 1.0], [60.0, 0.0]], scale = {uniform = [-2.0, 1.0]}}",
     "effusion_rate"),
])
def test_bad_entries_raise_errors_naming_the_key(tmp_path, entry, key):
    path = write_case(tmp_path, runs=2, vary=entry)
    with pytest.raises(EnsembleError, match=key.replace(".", r"\.")):
        run_ensemble(path, serial=True, output=tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()  # before any work


@pytest.mark.parametrize("top, key", [("runs = 0", "runs"), ("seed = -1", "seed"),
                                      ("threshold = -0.1", "threshold"),
                                      ("bogus = 1", "bogus")])
def test_bad_top_level_entries_name_the_key(tmp_path, top, key):
    path = write_case(tmp_path, runs=2)
    text = path.read_text()
    first = top.split(" =")[0]
    lines = [line for line in text.splitlines() if not line.startswith(first + " =")]
    path.write_text(top + "\n" + "\n".join(lines) + "\n")
    with pytest.raises(EnsembleError, match=key):
        Ensemble(path)


def test_the_expansion_depends_only_on_the_seed_and_the_run(tmp_path):
    small = Ensemble(write_case(tmp_path / "a", runs=3))
    large = Ensemble(write_case(tmp_path / "b", runs=9))
    assert large.parameters()[:3] == small.parameters()
    values = [p["rheology.viscosity"] for p in large.parameters()]
    assert len(set(values)) == 9 and all(1e4 <= v <= 1e6 for v in values)
    assert [p["effusion_rate"] for p in large.parameters()][:4] == [10.0, 20.0, 40.0, 10.0]


def test_a_vent_probability_raster_draws_nodes_in_proportion(tmp_path):
    import rasterio

    from landlab_lava.scenes.files import load_scene

    path = write_case(tmp_path, runs=400, vary='vent = {probability = "vents.tif"}')
    grid = load_scene(tmp_path / "scene.toml")["grid"]
    image = np.zeros(grid.shape, dtype=np.float32)  # Landlab order: row 0 south
    image[5, 7], image[12, 12] = 1.0, 3.0

    def write(values):
        with rasterio.open(tmp_path / "vents.tif", "w", driver="GTiff", width=25, height=25,
                           count=1, dtype="float32") as dst:
            dst.write(values[::-1], 1)  # north-up

    write(image)
    ensemble = Ensemble(path, grid=grid)
    vents = [tuple(p["vent"]) for p in ensemble.parameters()]
    a = (float(grid.x_of_node[5 * 25 + 7]), float(grid.y_of_node[5 * 25 + 7]))
    b = (float(grid.x_of_node[12 * 25 + 12]), float(grid.y_of_node[12 * 25 + 12]))
    assert set(vents) == {a, b}
    assert 0.2 < vents.count(a) / 400 < 0.3  # 1 in 4
    image[0, 3] = 1.0  # the open edge
    write(image)
    with pytest.raises(EnsembleError, match="vent probability: puts vents on boundary"):
        Ensemble(path, grid=grid)


def test_the_hazard_file_passes_the_cf_checker(serial, tmp_path):
    pytest.importorskip("compliance_checker")
    sys.path.insert(0, str(ROOT / "tests" / "io"))
    try:
        from test_cf import cf_check
    finally:
        sys.path.pop(0)
    path, _ = serial
    report = cf_check(path.parent / "out" / "ens_hazard.nc", tmp_path)
    assert report == {"errors": [], "warnings": []}
