"""Vent emission: placement in linear time with the old answers, the disc
checked against walls, exits and the grid's edge, and the memory bound."""
import math
import time

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Vent
from landlab_lava.grids.terrain import EXIT, FLOW, WALL
from landlab_lava.rheology import Newtonian
from landlab_lava.methods.sph import emission as sources
from landlab_lava.methods.sph.pipeline import node_kinds
from landlab_lava.methods.sph.emission import (CLEARANCE, VentEmitter, check_emission,
                                      check_vent_disc)


def _reference_place(emitter, count, x, y, z):
    """The placement of release 0.1 (a loop over particles, sites and
    levels), kept here as the reference the fast one must equal bitwise."""
    s = emitter.spacing
    reach = emitter.radius + 2.0 * s
    near = (x - emitter.vent.x) ** 2 + (y - emitter.vent.y) ** 2 <= reach**2
    px, py, pz = list(x[near]), list(y[near]), list(z[near])
    new = []
    clear2 = (CLEARANCE * s) ** 2
    for _ in range(count):
        best = None
        for sx, sy, sg in zip(emitter.site_x, emitter.site_y, emitter.site_ground):
            d2 = (np.asarray(px) - sx) ** 2 + (np.asarray(py) - sy) ** 2
            column = d2 < clear2
            d2 = d2[column]
            zs = np.asarray(pz)[column]
            level = 0
            while True:
                zc = sg + (level + 0.5) * s
                if not np.any(d2 + (zs - zc) ** 2 < clear2):
                    break
                level += 1
            if best is None or level < best[0]:
                best = (level, sx, sy, zc)
            if level == 0:
                break
        _, sx, sy, zc = best
        new.append((sx, sy, zc))
        px.append(sx)
        py.append(sy)
        pz.append(zc)
    emitter.emitted += count
    return np.array(new, dtype=float).reshape(-1, 3)


def _ground(x, y):
    return 0.3 * np.sin(0.7 * np.asarray(x)) + 0.1 * np.asarray(y)


def _emitter(x, y, radius, spacing):
    return VentEmitter(Vent(x=x, y=y, effusion_rate=1.0, radius=radius), spacing, _ground)


@pytest.mark.parametrize("seed", range(20))
def test_placement_equals_the_release_algorithm_bitwise(seed):
    rng = np.random.default_rng(seed)
    spacing = float(rng.choice([0.25, 0.5, 0.75, 1.0, 2.0]))
    radius = float(rng.choice([None, 0.3, 1.0, 2.2, 3.7]) or spacing) * max(spacing, 0.5)
    vx, vy = rng.uniform(-5, 5, 2)
    emitter = _emitter(vx, vy, radius, spacing)
    # particles near the vent: random ones, and a pile on the sites' levels
    n_random = int(rng.integers(0, 300))
    x = vx + rng.uniform(-radius - 3 * spacing, radius + 3 * spacing, n_random)
    y = vy + rng.uniform(-radius - 3 * spacing, radius + 3 * spacing, n_random)
    z = _ground(x, y) + rng.uniform(-spacing, 6 * spacing, n_random)
    pick = rng.integers(0, emitter.site_x.size, int(rng.integers(0, 60)))
    levels = rng.integers(0, 4, pick.size)
    x = np.concatenate([x, emitter.site_x[pick] + rng.normal(0, 0.05 * spacing, pick.size)])
    y = np.concatenate([y, emitter.site_y[pick]])
    z = np.concatenate([z, emitter.site_ground[pick] + (levels + 0.5) * spacing])
    count = int(rng.integers(1, 200))
    reference = _emitter(vx, vy, radius, spacing)
    expected = _reference_place(reference, count, x, y, z)
    got = emitter.place(count, x, y, z)
    assert got.shape == (count, 3)
    np.testing.assert_array_equal(got, expected)
    assert emitter.emitted == reference.emitted == count


def test_placement_on_an_empty_vent_and_a_one_site_vent():
    emitter = _emitter(1.0, 2.0, None, 0.5)  # one site only
    assert emitter.site_x.size == 5  # radius = spacing: centre and 4 neighbours
    one = _emitter(1.0, 2.0, 0.2, 0.5)
    assert one.site_x.size == 1
    got = one.place(7, np.empty(0), np.empty(0), np.empty(0))
    expected = _reference_place(_emitter(1.0, 2.0, 0.2, 0.5), 7, np.empty(0), np.empty(0),
                                np.empty(0))
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_allclose(got[:, 2] - got[0, 2], np.arange(7) * 0.5, rtol=0, atol=1e-12)
    assert one.place(0, np.empty(0), np.empty(0), np.empty(0)).shape == (0, 3)


def test_placement_is_linear_in_the_count():
    """3,000 particles a step through a one-site vent took 0.7, 2.5, 5.8 and
    11.0 s for steps 2 to 5 with the release's loop; now each step takes
    about the same short time."""
    one = _emitter(0.0, 0.0, 0.2, 0.5)
    x = y = z = np.empty(0)
    one.place(10, x, y, z)  # compile
    times = []
    for _ in range(5):
        start = time.perf_counter()
        new = one.place(3000, x, y, z)
        times.append(time.perf_counter() - start)
        x, y, z = (np.concatenate([a, new[:, i]]) for i, a in enumerate((x, y, z)))
    assert z.size == 15000 and np.unique(z).size == 15000
    assert max(times) < 0.5, times
    big = _emitter(0.0, 0.0, 10.0, 0.5)  # 1,257 sites
    start = time.perf_counter()
    new = big.place(200000, np.empty(0), np.empty(0), np.empty(0))
    assert time.perf_counter() - start < 5.0
    assert new.shape == (200000, 3)


def test_a_step_beyond_the_memory_bound_is_refused_before_placing(monkeypatch):
    monkeypatch.setenv("LANDLAB_LAVA_MEMORY_BUDGET", str(1000 * sources.BYTES_PER_PARTICLE))
    one = _emitter(0.0, 0.0, 0.2, 0.5)
    with pytest.raises(ValueError, match=r"effusion_rate .*at most 62.5 m3 more"):
        one.place(1001, np.zeros(500), np.zeros(500), np.zeros(500))
    assert one.emitted == 0
    assert one.place(500, np.zeros(500), np.zeros(500), np.zeros(500)).shape == (500, 3)


def test_check_emission_names_the_rate_and_the_largest_that_fits():
    vents = [Vent(0.0, 0.0, effusion_rate=2.0), Vent(1.0, 0.0, effusion_rate=1e9, stop=10.0)]
    budget = 1e6 * sources.BYTES_PER_PARTICLE  # a million particles
    assert check_emission(vents[:1], 1.0, 0.0, 100.0, budget=budget) == 200
    with pytest.raises(ValueError) as info:
        check_emission(vents, 1.0, 0.0, 100.0, n_existing=1000, budget=budget)
    message = str(info.value)
    assert message.startswith("vents[1].effusion_rate = 1e+09 m3/s")
    # 1e6 particles, less 1,000 there and 200 from vents[0], over 10 s
    assert "<= 9.99e+04 m3/s" in message
    largest = (1e6 - 1200) / 10.0
    check_emission([vents[0], Vent(1.0, 0.0, effusion_rate=largest, stop=10.0)], 1.0,
                   0.0, 100.0, n_existing=1000, budget=budget)


def test_check_emission_of_a_hydrograph_sees_its_peak():
    def pulse(t):
        return 1e8 if 4.0 <= t < 5.0 else 0.0

    with pytest.raises(ValueError, match=r"vents\[0\].effusion_rate = a function of time"):
        check_emission([Vent(0.0, 0.0, effusion_rate=pulse)], 1.0, 0.0, 9.0,
                       budget=1e6 * sources.BYTES_PER_PARTICLE)


def test_huge_rate_on_a_small_grid_fails_fast_instead_of_hanging(monkeypatch):
    """A (12, 3) grid with 1e9 m3/s was still placing after 45 s."""
    monkeypatch.setenv("LANDLAB_LAVA_MEMORY_BUDGET", str(2**30))
    grid = RasterModelGrid((12, 3), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    vent = Vent(x=1.0, y=5.0, effusion_rate=1e9, radius=0.3)
    start = time.perf_counter()
    with pytest.raises(ValueError, match="effusion_rate"):  # explicit: too fast a vent
        LavaFlow(grid, vents=[vent], particle_spacing=0.5, rheology=Newtonian(1e3),
                 thermal=False)
    with pytest.raises(ValueError, match="effusion_rate"):
        check_emission([vent], 0.5, 0.0, 1.0)
    lava = LavaFlow(grid, vents=[vent], particle_spacing=0.5, rheology=Newtonian(1e3),
                    thermal=False, method="implicit")
    with pytest.raises(ValueError, match="effusion_rate"):  # too many particles
        lava.run_one_step(1.0)
    assert lava.time == 0.0
    assert time.perf_counter() - start < 20.0


# ------------------------------------------------------------- the disc
def _box(n=6):
    kind = np.full((n, n), WALL, dtype=np.int8)
    kind[1:-1, 1:-1] = FLOW
    return kind


def test_disc_in_a_closed_box_is_refused_with_the_largest_radius():
    with pytest.raises(ValueError) as info:
        check_vent_disc(1.0, 1.0, 2.0, 0.5, _box(), 0.0, 0.0, 1.0, 1.0, label="vents[0]")
    message = str(info.value)
    assert message.startswith("vents[0].radius = 2 m reaches over closed nodes")
    assert "23 of its 49 emission sites" in message
    assert "< 1 m" in message
    check_vent_disc(1.0, 1.0, 0.99, 0.5, _box(), 0.0, 0.0, 1.0, 1.0)  # the largest fits
    # and that radius gives no site on a wall
    sites = np.column_stack(sources.vent_sites(1.0, 1.0, 0.99, 0.5))
    assert np.all(np.floor(sites + 0.5) >= 1)


def test_disc_beyond_the_grid_and_over_exits_is_refused():
    kind = np.full((3, 3), EXIT, dtype=np.int8)
    kind[1, 1] = FLOW
    with pytest.raises(ValueError, match=r"vents\[3\].radius = 2 m reaches over open "
                                         r"boundary nodes and beyond the grid's edge"):
        check_vent_disc(1.0, 1.0, 2.0, 0.25, kind, 0.0, 0.0, 1.0, 1.0, label="vents[3]")
    with pytest.raises(ValueError, match=r"radius = None \(one particle spacing, 1 m\)"):
        check_vent_disc(1.0, 1.0, None, 1.0, kind, 0.0, 0.0, 1.0, 1.0)
    check_vent_disc(1.0, 1.0, None, 0.25, kind, 0.0, 0.0, 1.0, 1.0)


def test_closed_box_through_the_component_needs_the_lead_call():
    """In a closed 6 x 6 box a vent of radius 2 m at (1, 1) put 23 of its 49
    sites in walls; the component refuses it once it calls check_vent_disc."""
    grid = RasterModelGrid((6, 6), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    kinds = node_kinds(grid.status_at_node).reshape(grid.shape)
    with pytest.raises(ValueError, match=r"vents\[0\].radius"):
        check_vent_disc(1.0, 1.0, 2.0, 0.5, kinds, float(grid.x_of_node[0]),
                        float(grid.y_of_node[0]), grid.dx, grid.dy)
    with pytest.raises(ValueError, match=r"vents\[0\]\.radius"):
        LavaFlow(grid, vents=[Vent(x=1, y=1, effusion_rate=2, radius=2)],
                 particle_spacing=0.5)


# ------------------------------------------- speed and temperature at the vent
def test_vent_speed_is_bounded_for_the_explicit_method_only():
    from landlab_lava.methods.sph.emission import MAX_VENT_MACH, check_vent_speed, vent_area

    assert vent_area(2.0, 1.0) == 13.0  # 13 sites of 1 m2
    fast = Vent(0.0, 0.0, effusion_rate=800.0, radius=2.0)
    with pytest.raises(ValueError, match=r"vents\[2\].effusion_rate = 800 m3/s leaves"):
        check_vent_speed(fast, 1.0, 99.0, "wcsph", "vents[2]")
    check_vent_speed(fast, 1.0, 99.0, "implicit")
    largest = MAX_VENT_MACH * 99.0 * 13.0
    check_vent_speed(Vent(0.0, 0.0, effusion_rate=largest * 0.999, radius=2.0), 1.0, 99.0)
    with pytest.raises(ValueError):
        check_vent_speed(Vent(0.0, 0.0, effusion_rate=largest * 1.01, radius=2.0), 1.0, 99.0)

    def surge(t):
        return 800.0 if t > 5.0 else 1.0

    pulse = Vent(0.0, 0.0, effusion_rate=surge, radius=2.0)
    check_vent_speed(pulse, 1.0, 99.0)  # no window: a function is not sampled
    check_vent_speed(pulse, 1.0, 99.0, t0=0.0, t1=4.0)
    with pytest.raises(ValueError, match="a function of time"):
        check_vent_speed(pulse, 1.0, 99.0, t0=0.0, t1=10.0)


def test_lava_erupting_below_the_solidus_is_refused():
    from landlab_lava import Thermal
    from landlab_lava.methods.sph.emission import check_vent_temperature

    cold = Vent(0.0, 0.0, effusion_rate=1.0, temperature=700.0)
    with pytest.raises(ValueError, match=r"vents\[0\].temperature = 700 degC .* > 980 degC"):
        check_vent_temperature(cold, Thermal())
    with pytest.raises(ValueError, match="solidus"):
        check_vent_temperature(Vent(0.0, 0.0, 1.0, temperature=980.0), Thermal())
    check_vent_temperature(cold, Thermal(solidus=600.0))
    check_vent_temperature(cold, None)
    check_vent_temperature(cold, False)


def test_lava_born_solid_is_refused_up_front():
    """700 degC lava under the default solidus stopped a wcsph run with a
    "tunnelling" instability at its first solidification; LavaFlow now
    refuses it before any work, naming the vent's temperature."""
    from landlab_lava import Thermal

    grid = RasterModelGrid((3, 3), xy_spacing=1.0)
    grid.add_zeros("topographic__elevation", at="node")
    duration = 3.0 * math.sqrt(1.0 / 9.81)
    with pytest.raises(ValueError, match=r"vents\[0\]\.temperature"):
        LavaFlow(grid, vents=[Vent(x=1.0, y=1.0, effusion_rate=3.5 / duration,
                                   temperature=700.0, radius=0.3)],
                 particle_spacing=1.0, rheology=Newtonian(1e3), thermal=Thermal(),
                 method="wcsph")
