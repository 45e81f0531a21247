"""Faults of the command line, in real processes on the tiny scene: SIGINT
(a checkpoint, a last slice and a resume to the same end), SIGKILL at
several moments (earlier files stay readable, no strays trip a rerun), a
disk that fills up (one line, no crash), and two runs into one folder."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from landlab_lava.io.netcdf import open_output
from tiny_scene import tiny_cone_scene  # tests/tiny_scene.py

ROOT = Path(__file__).resolve().parent.parent
SCENE = tiny_cone_scene(effusion_rate=20.0, duration=2.0, output_interval=0.5)

#: Runs the CLI after patching the moment named by FAULT to send SIGNAL to
#: itself: a real signal, handled (or not) by the real code.
DRIVER = textwrap.dedent('''
    import os, signal, sys
    faults = [f.split(":") for f in sys.argv[1].split(",")]
    sys.argv = ["landlab-lava"] + sys.argv[2:]
    from landlab_lava import cli
    from landlab_lava.io import netcdf

    def hitter(number, when):
        count = {"n": 0}
        def hit():
            count["n"] += 1
            if count["n"] == when:
                os.kill(os.getpid(), number)
        return hit, count

    for fault, number, when in faults:
        number, when = int(number), int(when)
        hit, count = hitter(number, when)
        if fault == "step":            # after solver step `when`
            def patched(self, solver=None, _call=cli._Progress.__call__, _hit=hit):
                _call(self, solver)
                _hit()
            cli._Progress.__call__ = patched
        elif fault == "final":          # inside the final-state write, tmp half written
            import xarray as xr
            def to_netcdf(self, path=None, *args, _real=xr.Dataset.to_netcdf, _hit=hit,
                          _count=count, _when=when, **kwargs):
                out = _real(self, path, *args, **kwargs)
                if "_final" not in str(path):
                    return out
                if _count["n"] + 1 == _when:
                    with open(path, "r+b") as stream:
                        stream.truncate(100)
                _hit()
                return out
            xr.Dataset.to_netcdf = to_netcdf
        elif fault == "slice":          # a slice's data written, not yet synced
            def write_slice(self, values, time, _real=netcdf.NetCDFWriter._write_slice,
                            _hit=hit, _count=count, _when=when):
                if _count["n"] + 1 == _when:
                    for name, array in values.items():
                        self._series[name][self.n_slices, :, :] = array
                _hit()
                _real(self, values, time)
            netcdf.NetCDFWriter._write_slice = write_slice
        elif fault == "checkpoint":     # inside the checkpoint's write
            import zipfile
            def writestr(self, name, data, *args, _real=zipfile.ZipFile.writestr, _hit=hit,
                         **kwargs):
                _real(self, name, data, *args, **kwargs)
                self.fp.flush()
                _hit()
            zipfile.ZipFile.writestr = writestr
        elif fault == "fsize":          # a full disk: files past `when` bytes fail
            import resource
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (when, when))
    sys.exit(cli.main())
''')


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cli(folder, *argv, faults=None, timeout=60):
    """Run the CLI in a process; with ``faults`` (``[(moment, signal, count)]``),
    through the driver."""
    if not faults:
        command = [sys.executable, "-m", "landlab_lava.cli", *argv]
    else:
        driver = folder.parent / f"driver_{folder.name}.py"
        driver.write_text(DRIVER)
        spec = ",".join(f"{m}:{int(n)}:{w}" for m, n, w in faults)
        command = [sys.executable, str(driver), spec, *argv]
    return subprocess.run(command, cwd=folder, env=_env(), capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture()
def scene(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(SCENE)
    return path


def _fields(path):
    with xr.open_dataset(path) as ds:
        return {name: ds[name].values.copy() for name in ds.data_vars}


def _strays(folder):
    return sorted(p.name for p in Path(folder).iterdir() if p.name.startswith("."))


RUN = ("run", "tiny.toml", "--no-progress", "--no-maps", "--no-gis")


# ------------------------------------------------------------------ SIGINT
def test_sigint_checkpoints_and_resume_reaches_the_same_end(scene, tmp_path):
    whole = tmp_path / "whole"
    whole.mkdir()
    (whole / "tiny.toml").write_text(SCENE)
    done = _cli(whole, *RUN)
    assert done.returncode == 0, done.stderr

    stopped = _cli(tmp_path, *RUN, faults=[("step", signal.SIGINT, 300)])
    assert stopped.returncode == 130, stopped.stderr
    lines = stopped.stderr.strip().splitlines()
    assert lines[-1].strip() == "landlab-lava run tiny.toml --resume"
    assert "stopped at t = " in lines[-2] and "tiny.checkpoint" in lines[-2]
    out = tmp_path / "out"
    assert (out / "tiny.checkpoint").is_file() and (out / "tiny.checkpoint.json").is_file()
    assert _strays(out) == []  # no lock, no temporary file
    with open_output(out / "tiny.nc") as ds:
        stop_time = float(ds["time"][-1])
        assert 0.0 < stop_time < 2.0  # the last slice is the state at the stop
        assert stop_time not in (0.5, 1.0, 1.5)
    assert _fields(out / "tiny_final.nc")  # readable

    resumed = _cli(tmp_path, "run", "tiny.toml", "--resume", "--no-progress", "--no-maps",
                   "--no-gis")
    assert resumed.returncode == 0, resumed.stderr
    assert not (out / "tiny.checkpoint").exists()  # the run is complete
    # the same final state, bit for bit, and the same counts
    a, b = _fields(whole / "out" / "tiny_final.nc"), _fields(out / "tiny_final.nc")
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert resumed.stdout.splitlines()[-1].split(" particles")[0].split(", ")[-1] == \
        done.stdout.splitlines()[-1].split(" particles")[0].split(", ")[-1]
    with open_output(out / "tiny.nc") as ds, open_output(whole / "out" / "tiny.nc") as ref:
        times = ds["time"].values
        assert list(times) == sorted(set(ref["time"].values) | {stop_time})
        for name in ref.data_vars:
            if "time" in ref[name].dims:
                np.testing.assert_array_equal(
                    ds[name].sel(time=ref["time"]).values, ref[name].values, err_msg=name)
    again = _cli(tmp_path, "run", "tiny.toml", "--resume", "--no-progress")
    assert again.returncode != 0 and "no checkpoint" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1


def test_resume_refuses_a_changed_scene(scene, tmp_path):
    stopped = _cli(tmp_path, *RUN, faults=[("step", signal.SIGINT, 50)])
    assert stopped.returncode == 130, stopped.stderr
    scene.write_text(SCENE.replace("effusion_rate = 20.0", "effusion_rate = 21.0"))
    resumed = _cli(tmp_path, "run", "tiny.toml", "--resume", "--no-progress")
    assert resumed.returncode != 0
    assert resumed.stderr.startswith("landlab-lava: error: --resume: tiny.toml has changed")
    assert len(resumed.stderr.strip().splitlines()) == 1


# ----------------------------------------------------------------- SIGKILL
@pytest.mark.parametrize("faults, slices", [
    ([("step", signal.SIGKILL, 200)], 2),                                 # mid-run
    ([("final", signal.SIGKILL, 1)], 1),       # the first final-state write
    ([("final", signal.SIGKILL, 3)], 3),
    ([("slice", signal.SIGKILL, 2)], 1),       # a slice half written
    ([("step", signal.SIGINT, 100), ("checkpoint", signal.SIGKILL, 1)], 1),
])
def test_sigkill_leaves_earlier_files_readable_and_nothing_a_rerun_trips_on(
        scene, tmp_path, faults, slices):
    killed = _cli(tmp_path, *RUN, faults=faults)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    out = tmp_path / "out"
    with open_output(out / "tiny.nc") as ds:  # every complete slice is readable
        assert ds.sizes["time"] == slices
        assert np.all(np.isfinite(ds["topographic__elevation"].values))
    if (out / "tiny_final.nc").exists():
        assert _fields(out / "tiny_final.nc")["at_node:lava__thickness"].size == 15 * 15
    assert not (out / "tiny.checkpoint").exists()  # never half a checkpoint
    assert LOCK in _strays(out)  # the dead run's lock ...
    rerun = _cli(tmp_path, *RUN)  # ... does not block, but the old outputs do
    assert rerun.returncode == 1 and "--overwrite" in rerun.stderr
    assert "stale lock" in rerun.stderr
    rerun = _cli(tmp_path, *RUN, "--overwrite")
    assert rerun.returncode == 0, rerun.stderr
    assert _strays(out) == []  # strays of the killed run removed
    assert sorted(p.name for p in out.iterdir()) == ["tiny.nc", "tiny_final.nc",
                                                     "tiny_particles.nc"]
    with open_output(out / "tiny.nc") as ds:
        assert ds.sizes["time"] == 5


LOCK = ".landlab-lava.lock"


# --------------------------------------------------------------- disk full
@pytest.mark.parametrize("limit", [3000, 20000, 50000])
def test_a_full_disk_gives_one_line_and_keeps_what_was_written(scene, tmp_path, limit):
    """With files limited to ``limit`` bytes (RLIMIT_FSIZE, SIGXFSZ ignored:
    each write past it fails as on a full disk) the run used to print two
    chained tracebacks and die of a segmentation fault."""
    full = _cli(tmp_path, *RUN, faults=[("fsize", 0, limit)])
    assert full.returncode == 1, (full.returncode, full.stderr)
    assert full.stderr.startswith("landlab-lava: error: cannot write '"), full.stderr
    assert "is the disk full?" in full.stderr
    assert len(full.stderr.strip().splitlines()) == 1 and "Traceback" not in full.stderr
    out = tmp_path / "out"
    assert _strays(out) == []  # lock released, no temporary file
    if (out / "tiny.nc").exists():
        with open_output(out / "tiny.nc") as ds:
            assert np.all(np.isfinite(ds["time"].values))


def test_after_a_failed_write_the_state_is_written_elsewhere(tmp_path, monkeypatch):
    import netCDF4
    from landlab import RasterModelGrid

    from landlab_lava import LavaFlow, Vent
    from landlab_lava.io.netcdf import NetCDFWriter, OutputError
    from landlab_lava.rheology import Newtonian

    grid = RasterModelGrid((8, 8), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, vents=[Vent(x=3.5, y=3.5, effusion_rate=1.0, radius=0.5)],
                    particle_spacing=0.5, rheology=Newtonian(1e3), thermal=False)
    (tmp_path / "full").mkdir()
    writer = NetCDFWriter(tmp_path / "full" / "run.nc", grid, particles=True)
    writer.write(lava)
    lava.run_one_step(0.2)
    real_sync = netCDF4.Dataset.sync

    def failing_sync(self):
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(netCDF4.Dataset, "sync", failing_sync)
    with pytest.raises(OutputError) as info:
        writer.write(lava)
    assert str(info.value).startswith("cannot write '")
    assert "run_particles.nc" in str(info.value) and "keeps its 1 complete slices" in \
        str(info.value)
    assert info.value.__cause__ is None and info.value.__suppress_context__
    with pytest.raises(ValueError, match="stopped at an earlier failure"):
        writer.write(lava)
    writer.close()  # no second error, no crash
    monkeypatch.setattr(netCDF4.Dataset, "sync", real_sync)
    (tmp_path / "elsewhere").mkdir()
    with NetCDFWriter(tmp_path / "elsewhere" / "run.nc", grid, particles=True) as other:
        other.write(lava)
    with open_output(tmp_path / "elsewhere" / "run.nc") as ds:
        assert float(ds["time"][-1]) == pytest.approx(0.2)
        assert float(ds["lava__thickness"][-1].sum()) > 0
    with open_output(tmp_path / "full" / "run.nc") as ds:
        assert ds.sizes["time"] == 1  # the slice written before is kept
    lava.save_checkpoint(tmp_path / "elsewhere" / "run.checkpoint")
    assert (tmp_path / "elsewhere" / "run.checkpoint").stat().st_size > 0


# ----------------------------------------------------------- two runs, one folder
def _write_lock(folder, pid, **extra):
    import json
    import socket

    from landlab_lava.io.safety import _start_time

    folder.mkdir(parents=True, exist_ok=True)
    record = {"pid": pid, "host": socket.gethostname(), "start_time": _start_time(pid),
              "started": "2026-12-15 10:00:00", "command": "landlab-lava run other.toml"}
    record.update(extra)
    (folder / LOCK).write_text(json.dumps(record))


def test_a_folder_in_use_is_refused_unless_overwrite(scene, tmp_path):
    out = tmp_path / "out"
    _write_lock(out, os.getpid())  # this test's process: alive
    refused = _cli(tmp_path, *RUN)
    assert refused.returncode == 1
    assert refused.stderr.startswith("landlab-lava: error: output folder 'out' is in use by "
                                     f"another run (pid {os.getpid()} on ")
    assert "--overwrite" in refused.stderr and len(refused.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == [LOCK]  # nothing written
    taken = _cli(tmp_path, *RUN, "--overwrite")
    assert taken.returncode == 0, taken.stderr
    assert "taking 'out' over from the run with pid" in taken.stderr
    assert _strays(out) == []


@pytest.mark.parametrize("how", ["dead", "reused"])
def test_a_stale_lock_is_detected_and_replaced(scene, tmp_path, how):
    out = tmp_path / "out"
    if how == "dead":
        gone = subprocess.Popen([sys.executable, "-c", "pass"])
        gone.wait()
        _write_lock(out, gone.pid)
    else:  # a live pid, but not the process that took the lock
        _write_lock(out, os.getpid(), start_time=1)
    run = _cli(tmp_path, *RUN)
    assert run.returncode == 0, run.stderr
    assert "removed the stale lock" in run.stderr
    assert _strays(out) == []


def test_two_runs_started_together_one_is_refused(scene, tmp_path):
    command = [sys.executable, "-m", "landlab_lava.cli", *RUN]
    runs = [subprocess.Popen(command, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(r.wait(timeout=60), r.stderr.read()) for r in runs]
    for r in runs:
        r.stdout.close()
        r.stderr.close()
    codes = sorted(code for code, _ in results)
    assert codes == [0, 1], results
    err = [e for code, e in results if code == 1][0]
    assert ("is in use by another run" in err) or ("exists from an earlier run" in err), err
    with open_output(tmp_path / "out" / "tiny.nc") as ds:
        assert ds.sizes["time"] == 5  # the winner's series, whole
