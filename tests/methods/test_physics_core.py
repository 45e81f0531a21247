"""Physics of the core solver: rest, conservation, and Huppert spreading."""
import math

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Vent
from landlab_lava.rheology import Newtonian, Stora1999

GRAVITY = 9.81


def boxed_grid(n_core, spacing):
    """A flat grid whose perimeter nodes are closed: a box of walls."""
    grid = RasterModelGrid((n_core + 2, n_core + 2), xy_spacing=spacing)
    grid.add_zeros("topographic__elevation", at="node")
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    return grid


def front_radius(r, s):
    """Front radius of an axisymmetric current from its particles' radii.

    The similarity profile ``h ~ (1 - (r / r_N)^2)^(1/3)`` puts 95 % of the
    volume inside ``r_95 = sqrt(1 - 0.05^(3/4)) r_N``; reading the front from
    that quantile is insensitive to the odd particle that runs ahead.
    """
    return np.quantile(r, 0.95) / math.sqrt(1.0 - 0.05**0.75)


def test_resting_column_in_a_box_stays_at_rest():
    s = 0.05
    height = 0.4
    grid = boxed_grid(6, 0.1)  # open cells span [0.05, 0.65] m
    lava = LavaFlow(grid, particle_spacing=s, rheology=Newtonian(1000.0), thermal=False)
    lava.add_lava(box=((0.05, 0.65), (0.05, 0.65), height), temperature=1100.0)
    n = lava.stats["n_particles"]
    assert n == 12 * 12 * 8
    while lava.stats["steps"] < 3000:
        lava.run_one_step(0.1)
    p = lava.particles
    speed = np.sqrt(p.vx**2 + p.vy**2 + p.vz**2)
    free_fall = math.sqrt(2.0 * GRAVITY * height)
    assert float(speed.max()) < 0.01 * free_fall
    assert float(np.abs(p.density / 2500.0 - 1.0).max()) < 0.01
    assert lava.stats["n_particles"] == n
    assert float(p.z.min()) >= 0.0
    assert float(p.z.max()) < height + s


def test_resting_pool_fields_match_particle_volume():
    grid = boxed_grid(8, 0.2)  # open cells span [0.1, 1.7] m
    lava = LavaFlow(grid, particle_spacing=0.1, rheology=Newtonian(1000.0), thermal=False)
    lava.add_lava(box=((0.1, 1.7), (0.1, 1.7), 0.3), temperature=1100.0)
    lava.run_one_step(0.2)
    volume = lava.stats["n_particles"] * 0.1**3
    field_volume = (grid.at_node["lava__thickness"] * grid.dx * grid.dy).sum()
    assert field_volume == pytest.approx(volume, rel=0.05)
    core = grid.core_nodes
    assert np.allclose(grid.at_node["lava__thickness"][core], 0.3, rtol=0.1)
    assert np.all(grid.at_node["lava__thickness"][grid.closed_boundary_nodes] == 0.0)
    assert np.allclose(grid.at_node["lava__mean_temperature"][core], 1100.0)
    assert np.all(grid.at_node["lava__max_thickness"] >= grid.at_node["lava__thickness"])


def test_vent_volume_accounting_and_lost_lava():
    """Mass equals (erupted + added) volume times density, to one particle
    per vent; lava leaving through the open edge is counted as lost."""
    grid = RasterModelGrid((12, 30), xy_spacing=0.2)
    x = grid.x_of_node
    grid.add_field("topographic__elevation", 0.3 * (x.max() - x), at="node")
    s = 0.1
    vent = Vent(x=1.0, y=1.1, effusion_rate=0.01, temperature=1150.0, radius=0.15)
    lava = LavaFlow(grid, vents=[vent], particle_spacing=s, rheology=Newtonian(50.0), thermal=False)
    lava.add_lava(x=4.9, y=1.1, radius=0.3, height=0.2, temperature=1100.0)
    for _ in range(6):
        lava.run_one_step(0.5)
        st = lava.stats
        vp = s**3
        assert st["erupted_volume"] == pytest.approx(0.01 * lava.time)
        emitted = st["emitted_volume"]
        assert st["erupted_volume"] - vp < emitted <= st["erupted_volume"] + 1e-12
        mass = st["n_particles"] * 2500.0 * vp
        expected = (emitted + st["added_volume"] - st["lost_volume"]) * 2500.0
        assert mass == pytest.approx(expected, rel=1e-12)
    assert lava.stats["lost_volume"] > 0.0  # the slope carries lava off the low edge
    p = lava.particles
    assert float(p.x.max()) < grid.x_of_node.max() - 0.5 * grid.dx


def test_particles_never_end_below_the_ground():
    grid = RasterModelGrid((10, 10), xy_spacing=0.2)
    x, y = grid.x_of_node, grid.y_of_node
    z = grid.add_field("topographic__elevation", 0.2 * np.sin(3 * x) * np.cos(2 * y),
                       at="node")
    lava = LavaFlow(grid, particle_spacing=0.08, rheology=Newtonian(100.0), thermal=False)
    lava.add_lava(x=0.9, y=0.9, radius=0.3, height=0.25)
    ground = lava.method.terrain
    for _ in range(4):
        lava.run_one_step(0.1)
        p = lava.particles
        assert np.all(p.z.values >= ground.heights(p.x.values, p.y.values) - 1e-12)
    assert z is grid.at_node["topographic__elevation"]


def test_run_one_step_lands_exactly_on_time():
    grid = RasterModelGrid((6, 6), xy_spacing=0.2)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.1, rheology=Newtonian(1000.0), thermal=False)
    lava.add_lava(x=0.5, y=0.5, radius=0.2, height=0.2)
    for _ in range(3):
        lava.run_one_step(0.0137)
    assert lava.time == pytest.approx(3 * 0.0137, rel=1e-14)


@pytest.mark.parametrize("method, total", [("wcsph", 5.0), ("implicit", 30.0)])
def test_a_run_takes_the_same_steps_whatever_its_calls(method, total, tmp_path):
    """Lava erupting down a slope with heat and a crust, at the automatic
    step, in one call, in calls of 1 s and in calls of 2.5 s (saved to a
    checkpoint file and continued from it after the second): the same own
    steps and the same particles, bit for bit. A step that would reach past
    a call's end is taken short as a provisional step, shown and then taken
    back by the next call; before, the cut steps were the run's own (wcsph
    to 5 s: 2,347 steps in one call, 2,352 in calls of 1 s)."""
    from landlab_lava import Thermal
    from landlab_lava.params.thermal import Crust

    def slope():
        grid = RasterModelGrid((10, 10), xy_spacing=0.5)
        grid.add_field("topographic__elevation", 0.05 * grid.x_of_node, at="node")
        grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
        return grid

    def scene():
        grid = slope()
        vent = Vent(x=2.0, y=2.5, effusion_rate=0.4, temperature=1150.0, stop=0.6 * total)
        lava = LavaFlow(grid, vents=[vent], particle_spacing=0.5, rheology=Newtonian(1e3),
                        thermal=Thermal(crust=Crust()), method=method)
        return grid, lava

    runs = []
    for call in (total, 1.0, 2.5):
        grid, lava = scene()
        taken = []
        for k in range(round(total / call)):
            lava.run_one_step(call, progress=lambda m: taken.append(m.last_dt))
            assert lava.time == (k + 1) * call
            if call == 2.5 and k == 1:
                path = tmp_path / f"{method}.ckpt"
                lava.save_checkpoint(path)
                grid = slope()
                lava = LavaFlow.from_checkpoint(grid, path)
        runs.append((lava.stats["steps"], len(taken), lava.particles,
                     grid.at_node["lava__thickness"].copy()))
    steps, _, particles, thickness = runs[0]
    assert particles.sizes["particle"] > 8
    for call, (other_steps, calls_taken, other, other_thickness) in zip((1.0, 2.5), runs[1:]):
        # the steps shown as taken leave out each call's provisional step
        assert other_steps == steps, call
        assert calls_taken > other_steps, call
        for name in ("x", "y", "z", "vx", "vy", "vz", "density", "temperature"):
            np.testing.assert_array_equal(other[name].values, particles[name].values,
                                          f"{name}, calls of {call} s")
        np.testing.assert_array_equal(other_thickness, thickness)


def test_stora1999_relaxation_spreads_and_stays_bounded():
    grid = RasterModelGrid((20, 20), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Stora1999(), thermal=False)
    lava.add_lava(x=1.0, y=1.0, radius=0.25, height=0.2, temperature=1200.0)
    r0 = np.hypot(lava.particles.x - 1.0, lava.particles.y - 1.0).max()
    lava.run_one_step(0.5)
    p = lava.particles
    r = np.hypot(p.x - 1.0, p.y - 1.0)
    assert float(r.max()) > float(r0) + 0.05
    assert np.all(np.isfinite(p.vx))


def test_huppert_axisymmetric_viscous_spreading():
    """Huppert (1982): r_N = 0.894 (g V^3 t / (3 nu))^(1/8), h(0) = 0.531
    (3 nu V / (g t))^(1/4), for a constant volume of Newtonian fluid on a
    flat plane. Six particle layers at the start; the full-size case and its
    error at finer spacing are in benchmarks/huppert.py."""
    s, nu, rho = 0.05, 0.5, 2500.0
    grid = RasterModelGrid((41, 41), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=s, density=rho, rheology=Newtonian(nu * rho), thermal=False)
    lava.add_lava(x=2.0, y=2.0, radius=0.5, height=0.3)
    volume = lava.stats["added_volume"]
    lava.run_one_step(3.0)
    t = lava.time
    p = lava.particles
    r = np.hypot(p.x.values - 2.0, p.y.values - 2.0)
    r_theory = 0.894 * (GRAVITY * volume**3 * t / (3 * nu)) ** 0.125
    assert r_theory > 1.4 * 0.5  # spread well past the initial radius
    assert front_radius(r, s) == pytest.approx(r_theory, rel=0.10)
    h_theory = 0.531 * (3 * nu * volume / (GRAVITY * t)) ** 0.25
    h_centre = p.z.values[r < 0.1].max() + 0.5 * s
    assert h_centre == pytest.approx(h_theory, rel=0.10)
    assert lava.stats["lost_volume"] == 0.0


def test_speed_above_the_sound_speed_stops_the_run():
    """Lava falling freely faster than the numerical sound speed: the run
    stops with its own message, and the fields keep the last completed call."""
    from landlab_lava import LavaFlowInstabilityError

    grid = RasterModelGrid((10, 10), xy_spacing=0.2)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.1, rheology=Newtonian(10.0), thermal=False,
                    numerics={"sound_speed": 3.0})
    lava.add_lava(x=0.9, y=0.9, radius=0.15, height=0.1)
    lava.run_one_step(0.01)
    before = grid.at_node["lava__thickness"].copy()
    solver = lava.method
    solver.particles.z[:] += 5.0  # lift the lava 5 m above the ground
    with pytest.raises(LavaFlowInstabilityError, match="speed above the sound speed") as info:
        lava.run_one_step(2.0)
    assert "sound_speed >=" in str(info.value)
    assert info.value.time > 0.01
    np.testing.assert_array_equal(grid.at_node["lava__thickness"], before)


def test_a_sound_speed_too_low_for_the_lava_is_refused_before_any_work():
    """0.5 m/s under 0.6 m of lava compresses it by g H / c^2 = 24 at rest:
    it used to stop the run with a density error advising a smaller step
    (which cannot help); add_lava now refuses it, naming sound_speed and the
    least that holds. (A density error at run time is tested by injection in
    tests/methods/test_implicit.py, for both SPH methods.)"""
    grid = RasterModelGrid((10, 10), xy_spacing=0.2)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.1, rheology=Newtonian(1e3), thermal=False,
                    numerics={"sound_speed": 0.5})
    with pytest.raises(ValueError, match=r"sound_speed must be >= 5.42 m/s"):
        lava.add_lava(x=0.9, y=0.9, radius=0.3, height=0.6)
    assert lava.stats["n_particles"] == 0
