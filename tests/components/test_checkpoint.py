"""Checkpoint and restart give the same run, bit for bit."""
import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Thermal, Vent
from landlab_lava.rheology import VFT


def make_run():
    grid = RasterModelGrid((16, 24), xy_spacing=0.1)
    grid.add_field("topographic__elevation", 0.2 * (2.4 - grid.x_of_node), at="node")
    vent = Vent(x=0.5, y=0.75, effusion_rate=0.004, temperature=1150.0, radius=0.1)
    thermal = Thermal(heat_capacity=40.0, solidus=1120.0)
    lava = LavaFlow(grid, vents=[vent], particle_spacing=0.05, rheology=VFT.basalt(),
                    thermal=thermal, update_topography=True)
    lava.add_lava(x=1.2, y=0.75, radius=0.2, height=0.1, temperature=1125.0)
    return grid, lava


def test_restart_equals_an_uninterrupted_run(tmp_path):
    grid_a, lava_a = make_run()
    for _ in range(4):
        lava_a.run_one_step(0.05)

    grid_b, lava_b = make_run()
    lava_b.run_one_step(0.05)
    lava_b.run_one_step(0.05)
    path = tmp_path / "run.ckpt"
    lava_b.save_checkpoint(path)
    del lava_b
    grid_c = RasterModelGrid((16, 24), xy_spacing=0.1)
    grid_c.add_field("topographic__elevation", 0.2 * (2.4 - grid_c.x_of_node), at="node")
    lava_c = LavaFlow.from_checkpoint(grid_c, path)
    lava_c.run_one_step(0.05)
    lava_c.run_one_step(0.05)

    assert lava_c.time == lava_a.time
    assert lava_a.stats["n_solid"] > 0  # the test covers solid lava too
    for name in LavaFlow._info:
        np.testing.assert_array_equal(grid_c.at_node[name], grid_a.at_node[name])
    pa, pc = lava_a.particles, lava_c.particles
    for name in ("x", "y", "z", "vx", "vy", "vz", "temperature", "density"):
        np.testing.assert_array_equal(pc[name].values, pa[name].values)
    np.testing.assert_array_equal(pc.particle.values, pa.particle.values)
    for key in ("steps", "erupted_volume", "n_particles", "lost_volume"):
        assert lava_c.stats[key] == lava_a.stats[key]


def test_checkpoint_file_is_checked(tmp_path):
    path = tmp_path / "not.ckpt"
    import pickle
    path.write_bytes(pickle.dumps({"version": 0}))
    grid = RasterModelGrid((16, 24), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    with pytest.raises(ValueError, match="checkpoint"):
        LavaFlow.from_checkpoint(grid, path)


def test_a_corrupt_checkpoint_names_the_file(tmp_path):
    grid, lava = make_run()
    lava.run_one_step(0.05)
    path = tmp_path / "run.ckpt"
    lava.save_checkpoint(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad = tmp_path / "flipped.ckpt"
    bad.write_bytes(bytes(data))
    fresh = RasterModelGrid((16, 24), xy_spacing=0.1)
    fresh.add_field("topographic__elevation", 0.2 * (2.4 - fresh.x_of_node), at="node")
    with pytest.raises(ValueError, match="flipped.ckpt"):
        LavaFlow.from_checkpoint(fresh, bad)


def test_a_checkpoint_on_another_grid_is_refused_up_front(tmp_path):
    grid, lava = make_run()
    path = tmp_path / "run.ckpt"
    lava.save_checkpoint(path)
    other = RasterModelGrid((16, 24), xy_spacing=0.2)  # same shape, other spacing
    other.add_zeros("topographic__elevation", at="node")
    with pytest.raises(ValueError, match=r"run\.ckpt.*spacing"):
        LavaFlow.from_checkpoint(other, path)


def test_a_function_effusion_rate_cannot_be_saved_but_pairs_can(tmp_path):
    grid = RasterModelGrid((8, 8), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, vents=[Vent(x=3.5, y=3.5, effusion_rate=lambda t: 1.0)],
                    particle_spacing=0.5, thermal=False)
    with pytest.raises(ValueError, match=r"vents\[0\]\.effusion_rate"):
        lava.save_checkpoint(tmp_path / "f.ckpt")
    assert not (tmp_path / "f.ckpt").exists()
    lava = LavaFlow(grid, vents=[Vent(x=3.5, y=3.5, effusion_rate=[[0.0, 1.0], [5.0, 0.0]])],
                    particle_spacing=0.5, thermal=False)
    lava.run_one_step(1.0)
    lava.save_checkpoint(tmp_path / "p.ckpt")
    back = LavaFlow.from_checkpoint(grid, tmp_path / "p.ckpt")
    assert back.stats["erupted_volume"] == lava.stats["erupted_volume"]
    assert back._settings["vents"][0].rate(2.5) == 0.5
