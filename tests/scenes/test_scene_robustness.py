"""Scene files that would write outside their folders, read a path as a
sample name, need more memory than there is, or put a vent's disc over walls
are refused in one line naming the key, before any work."""
import os
import time

import pytest

from landlab_lava import cli
from landlab_lava.scenes.files import load_scene
from tiny_scene import tiny_cone_scene  # tests/tiny_scene.py

_SCENE = tiny_cone_scene()


def _run(tmp_path, text, capsys, name="bad.toml", cwd=None):
    folder = tmp_path / "scenes"
    folder.mkdir(exist_ok=True)
    scene = folder / name
    scene.write_text(text)
    os.chdir(cwd or folder)
    start = time.perf_counter()
    status = cli.main(["run", str(scene), "--no-progress", "--no-maps"])
    wall = time.perf_counter() - start
    err = capsys.readouterr().err
    return status, err, wall


@pytest.fixture(autouse=True)
def _keep_cwd():
    here = os.getcwd()
    yield
    os.chdir(here)


@pytest.mark.parametrize("output", ["../../x/y.nc", "../y.nc", "out/../../y.nc"])
def test_output_climbing_out_of_the_folders_is_refused(tmp_path, capsys, output):
    work = tmp_path / "work"
    work.mkdir()
    text = _SCENE.replace('output = "out/tiny.nc"', f'output = "{output}"')
    status, err, _ = _run(tmp_path, text, capsys, cwd=work)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [run] output must stay inside")
    assert "absolute path" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists() and not (tmp_path / "y.nc").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scenes", "work"]


def test_output_into_the_scene_folder_from_elsewhere_and_absolute_are_fine(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    scene = tmp_path / "scenes" / "ok.toml"
    scene.parent.mkdir()
    os.chdir(work)
    scene.write_text(_SCENE.replace('output = "out/tiny.nc"', 'output = "../scenes/o.nc"'))
    assert load_scene(scene)["settings"].output == __import__("pathlib").Path("../scenes/o.nc")
    target = tmp_path / "anywhere" / "a.nc"
    scene.write_text(_SCENE.replace('output = "out/tiny.nc"', f'output = "{target}"'))
    assert load_scene(scene)["settings"].output == target


@pytest.mark.parametrize("name", ["/etc/passwd", "../x.npz", "sub/jacksboro_fault_dem.npz",
                                  "Minduka_Present_Blue_Marble.jpg", ""])
def test_sample_names_are_names_not_paths(tmp_path, capsys, name):
    text = _SCENE.replace(_SCENE[_SCENE.index("[dem]"):_SCENE.index("[[vents]]")],
                          f'[dem]\nkind = "sample"\nname = "{name}"\n\n')
    text = text.replace('x = "crater"', "x = 5000.0").replace('y = "crater"', "y = 5000.0")
    status, err, _ = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [dem] name must be the file name")
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_huge_cone_is_refused_with_a_memory_estimate(tmp_path, capsys):
    text = _SCENE.replace("shape = [15, 15]", "shape = [40000, 40000]")
    status, err, wall = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [dem] shape needs about 1.64e+03 GB")
    assert "at most about" in err and len(err.strip().splitlines()) == 1
    assert wall < 5.0  # refused before building anything


def test_a_vent_disc_over_the_grid_edge_is_refused(tmp_path, capsys):
    text = _SCENE.replace("radius = 2.0\n", "radius = 40.0\n", 1)
    status, err, _ = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [[vents]] #1 radius = 40 m reaches")
    assert "must be > 0 and < " in err
    assert not (tmp_path / "scenes" / "out").exists()


def test_an_effusion_rate_beyond_memory_is_refused_before_the_run(tmp_path, capsys):
    text = _SCENE.replace("effusion_rate = 8.0", "effusion_rate = 1.0e12").replace(
        "[run]\n", '[run]\nmethod = "implicit"\n')  # (wcsph refuses its speed first)
    status, err, wall = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [[vents]] #1 effusion_rate = "
                          "1e+12 m3/s erupts about 3e+11 particles")
    assert "effusion_rate must be <= " in err
    assert wall < 10.0
    assert not (tmp_path / "scenes" / "out").exists()


def test_a_vent_below_the_solidus_or_too_fast_is_refused(tmp_path, capsys):
    text = _SCENE.replace("temperature = 1150.0", "temperature = 700.0")
    status, err, _ = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [[vents]] #1 temperature = 700 degC")
    text = _SCENE.replace("effusion_rate = 8.0", "effusion_rate = 5000.0")
    status, err, _ = _run(tmp_path, text, capsys)
    assert status != 0
    assert err.startswith("landlab-lava: error: bad.toml: [[vents]] #1 effusion_rate = "
                          "5000 m3/s leaves the vent's 13 m2")
    text = _SCENE.replace("effusion_rate = 8.0", "effusion_rate = 5000.0").replace(
        "[run]\n", '[run]\nmethod = "implicit"\n')
    assert "vents" not in load_scene_error(tmp_path, text)


def load_scene_error(tmp_path, text):
    path = tmp_path / "ok.toml"
    path.write_text(text)
    try:
        load_scene(path)
    except ValueError as error:
        return str(error)
    return ""
