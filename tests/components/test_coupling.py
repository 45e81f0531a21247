"""Coupling the Landlab way: each call reads the grid's topography and node
status as they are then (another component, a user or BMI may have changed
them), for every method."""
import numpy as np
import pytest
from landlab import RasterModelGrid
from landlab.components import LinearDiffuser

from landlab_lava import LavaFlow, Vent
from landlab_lava.rheology import Newtonian


def _plane(shape=(12, 12), spacing=1.0):
    grid = RasterModelGrid(shape, xy_spacing=spacing)
    grid.add_zeros("topographic__elevation", at="node")
    return grid


@pytest.mark.parametrize("method", ["wcsph", "implicit"])
def test_raising_the_dem_after_construction_moves_the_lava_onto_it(method):
    grid = _plane()
    lava = LavaFlow(grid, vents=[Vent(x=5.5, y=5.5, effusion_rate=2.0, radius=1.0)],
                    particle_spacing=0.5, rheology=Newtonian(1e3), thermal=False,
                    method=method)
    grid.at_node["topographic__elevation"] += 10.0
    lava.add_lava(x=3.0, y=3.0, radius=1.0, height=0.5, temperature=1100.0)
    lava.run_one_step(0.2)
    z = lava.particles.z.values
    assert z.size > 0 and z.min() >= 10.0 - 1e-9
    assert np.nanmax(grid.at_node["lava__thickness"]) < 2.0  # not 10 m of "lava"


def test_closing_every_node_is_a_clear_error():
    grid = _plane()
    lava = LavaFlow(grid, particle_spacing=0.5, thermal=False)
    lava.add_lava(x=5.0, y=5.0, radius=1.0, height=0.5, temperature=1100.0)
    grid.status_at_node[:] = grid.BC_NODE_IS_CLOSED
    with pytest.raises(ValueError, match="closed"):
        lava.run_one_step(0.1)


def test_a_coupled_diffuser_changes_where_the_lava_goes():
    """A ridge across the slope diverts the lava; diffused away between
    steps by LinearDiffuser, it no longer does. (The explicit method: in this
    sheet one or two particles thick the implicit one spreads the lava more
    slowly since its pressure holds the summation density, so the
    difference is smaller there: 0.10 m against 0.58 m in mean x.)"""
    def run(coupled):
        grid = RasterModelGrid((16, 24), xy_spacing=1.0)
        x, y = grid.x_of_node, grid.y_of_node
        z = grid.add_field("topographic__elevation", 0.1 * (23.0 - x), at="node")
        z += 2.0 * np.exp(-((x - 10.0) ** 2) / 2.0) * (y < 9.0)  # a ridge, open to the north
        grid.set_closed_boundaries_at_grid_edges(False, True, True, True)
        diffuser = LinearDiffuser(grid, linear_diffusivity=2.0)
        lava = LavaFlow(grid, vents=[Vent(x=4.0, y=5.0, effusion_rate=1.0, radius=1.0)],
                        particle_spacing=0.5, rheology=Newtonian(1e2), thermal=False,
                        method="wcsph")
        for _ in range(10):
            if coupled:
                diffuser.run_one_step(1.0)
            lava.run_one_step(2.0)
        p = lava.particles
        return p.x.values, p.y.values
    x_still, y_still = run(False)
    x_diffused, y_diffused = run(True)
    print("past the ridge:", (x_still > 10.0).sum(), (x_diffused > 10.0).sum(),
          "of", x_still.size, x_diffused.size, "mean x", x_still.mean(), x_diffused.mean())
    # behind an intact ridge the lava piles up west of it or turns north
    # around it; with the ridge diffused it runs on down the slope
    assert (x_diffused > 10.0).sum() > (x_still > 10.0).sum() + 10
    assert x_diffused.mean() > x_still.mean() + 0.3


def test_closing_nodes_under_the_lava_is_refused_and_changes_nothing():
    grid = _plane()
    lava = LavaFlow(grid, particle_spacing=0.5, thermal=False, method="implicit")
    lava.add_lava(x=5.0, y=5.0, radius=1.0, height=0.5, temperature=1100.0)
    before = lava.particles.x.values.copy()
    node = grid.find_nearest_node((5.0, 5.0))
    grid.status_at_node[node] = grid.BC_NODE_IS_CLOSED
    with pytest.raises(ValueError, match="status_at_node: nodes were closed under"):
        lava.run_one_step(0.1)
    assert lava.time == 0.0
    np.testing.assert_array_equal(lava.particles.x.values, before)
    grid.status_at_node[node] = grid.BC_NODE_IS_CORE  # opened again: it runs
    lava.run_one_step(0.1)
    assert lava.time == 0.1
