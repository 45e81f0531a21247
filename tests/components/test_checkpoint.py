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
