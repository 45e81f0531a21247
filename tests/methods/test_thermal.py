"""Heat transfer: conduction, surface and ground exchange, surface particles,
solidification."""
import math

import numpy as np
import pytest
from landlab import RasterModelGrid
from scipy.special import erf

from landlab_lava import LavaFlow, Thermal
from landlab_lava.rheology import Newtonian
from landlab_lava.methods.sph.kernels import SMOOTHING_RATIO
from landlab_lava.methods.sph.terms.conduction import conduction_rate
from landlab_lava.params.thermal import STEFAN_BOLTZMANN

KELVIN = 273.15


def flat_grid(shape=(24, 24), spacing=0.1):
    grid = RasterModelGrid(shape, xy_spacing=spacing)
    grid.add_zeros("topographic__elevation", at="node")
    return grid


def test_conduction_matches_erf_half_space():
    """A half-space at T0 against a surface held at Ts: T = Ts + (T0 - Ts)
    erf(z / 2 sqrt(kappa t)) within 2 % of T0 - Ts. The particles below the
    lava are reset to Ts every step; the surface where T = Ts is the plane
    of the nearest of them (z = -s/2): that is where the discrete boundary
    condition holds."""
    s, rho, c, k = 0.01, 2500.0, 1200.0, 1.5
    kappa = k / (rho * c)
    h = SMOOTHING_RATIO * s
    side = (np.arange(14) + 0.5) * s
    zs = (np.arange(-8, 24) + 0.5) * s
    x, y, z = (a.ravel() for a in np.meshgrid(side, side, zs, indexing="ij"))
    t0, ts = 1150.0, 150.0
    held = z < 0.0
    temperature = np.where(held, ts, t0)
    density = np.full(x.size, rho)
    dt = 0.05 * h * h / kappa
    t_end = (4 * s) ** 2 / (4 * kappa)  # diffusion length 2 sqrt(kappa t) = 4 s
    steps = int(math.ceil(t_end / dt))
    dt = t_end / steps
    for _ in range(steps):
        temperature = temperature + dt * conduction_rate(
            x, y, z, temperature, density, rho * s**3, h, k, c)
        temperature[held] = ts
    middle = (np.abs(x - 7 * s) < 1.1 * s) & (np.abs(y - 7 * s) < 1.1 * s) & ~held
    depth = z[middle] + 0.5 * s
    expected = ts + (t0 - ts) * erf(depth / (2 * math.sqrt(kappa * t_end)))
    error = np.abs(temperature[middle] - expected).max() / (t0 - ts)
    assert error < 0.02
    assert temperature[middle].min() < t0 - 0.3 * (t0 - ts)  # heat did move


def test_conduction_conserves_heat_exactly():
    rng = np.random.default_rng(3)
    x, y, z = rng.uniform(0.0, 1.0, (3, 400))
    temperature = rng.uniform(900.0, 1200.0, 400)
    rate = conduction_rate(x, y, z, temperature, np.full(400, 2500.0), 2500.0 * 0.1**3,
                           0.12, 1.5, 1200.0)
    assert abs(rate.sum()) < 1e-9 * np.abs(rate).sum()
    assert np.abs(rate).max() > 0.0


def test_radiative_cooling_of_a_thin_slab():
    """One particle layer on an insulating ground loses eps sigma (T^4 - Ta^4)
    through its top: T = T0 (1 + 3 eps sigma T0^3 t / (rho c d))^(-1/3)
    (kelvin, Ta = 0 K), within 2 % of the temperature drop."""
    s, rho, c, eps = 0.2, 2500.0, 10.0, 0.95
    thermal = Thermal(emissivity=eps, convection_coefficient=0.0, heat_capacity=c,
                      air_temperature=-KELVIN, ground_conductivity=0.0, solidus=-200.0)
    lava = LavaFlow(flat_grid(), particle_spacing=s, density=rho,
                    rheology=Newtonian(1e5), thermal=thermal)
    lava.add_lava(box=((0.6, 1.8), (0.6, 1.8), s), temperature=1200.0)
    duration = 5.0
    lava.run_one_step(duration)
    p = lava.particles
    assert bool(p.is_surface.all())
    t0 = 1200.0 + KELVIN
    expected = t0 * (1.0 + 3 * eps * STEFAN_BOLTZMANN * t0**3 * duration / (rho * c * s)) ** (-1 / 3)
    measured = float(p.temperature.mean()) + KELVIN
    assert t0 - expected > 50.0  # a real cooling, not a rounding
    assert measured == pytest.approx(expected, abs=0.02 * (t0 - expected))


def two_block_flow(thermal):
    lava = LavaFlow(flat_grid((30, 30)), particle_spacing=0.05, rheology=Newtonian(500.0),
                    thermal=thermal)
    lava.add_lava(box=((0.6, 1.2), (0.8, 1.4), 0.25), temperature=1200.0)
    lava.add_lava(box=((1.2, 1.8), (0.8, 1.4), 0.25), temperature=1000.0)
    return lava


def test_heat_content_is_constant_without_exchanges():
    thermal = Thermal(emissivity=0.0, convection_coefficient=0.0,
                      ground_conductivity=0.0, conductivity=50.0, heat_capacity=1.0,
                      solidus=0.0)
    lava = two_block_flow(thermal)
    heat0 = float(lava.particles.temperature.sum())
    lava.run_one_step(0.5)
    p = lava.particles
    assert lava.stats["lost_volume"] == 0.0
    t = p.temperature.values
    assert ((t > 1001.0) & (t < 1199.0)).sum() > 20  # conduction mixed the blocks
    assert abs(float(p.temperature.sum()) - heat0) <= 1e-9 * heat0


def test_temperatures_stay_between_sources_and_boundaries():
    thermal = Thermal(conductivity=50.0, heat_capacity=20.0, air_temperature=20.0,
                      ground_temperature=300.0, ground_conductivity=5.0, solidus=0.0)
    lava = two_block_flow(thermal)
    for _ in range(5):
        lava.run_one_step(0.1)
        t = lava.particles.temperature
        assert float(t.max()) <= 1200.0
        assert float(t.min()) >= 20.0
    assert float(t.min()) < 1000.0 - 10.0  # it cooled


def lattice_depths(lava, top):
    """Depths below the free surface of lava resting on a lattice.

    The free surface is the boundary of the union of the particles' cubes,
    ground excluded. Returns, per particle, ``face``: the depth of its centre
    below the nearest *face* of that boundary it shares (``s/2`` for a
    particle with an exposed face), and ``euclid``: the distance from its
    centre to the nearest point of the boundary.
    """
    p = lava.particles
    s = lava.particle_spacing
    x, y, z = p.x.values, p.y.values, p.z.values
    ix = np.round(x / s - 0.5).astype(int)
    iy = np.round(y / s - 0.5).astype(int)
    occupied = set(zip(ix.tolist(), iy.tolist()))
    to_top = top - z
    face = to_top.copy()
    euclid = to_top.copy()
    for a in range(-3, 4):
        for b in range(-3, 4):
            empty = np.array([(i + a, j + b) not in occupied for i, j in zip(ix, iy)])
            gap = math.hypot(max(abs(a) - 0.5, 0.0), max(abs(b) - 0.5, 0.0)) * s
            euclid = np.where(empty, np.minimum(euclid, gap), euclid)
            if abs(a) + abs(b) == 1:
                face = np.where(empty, np.minimum(face, 0.5 * s), face)
    return p.is_surface.values, face, euclid


@pytest.mark.parametrize("shape", ["box", "cylinder"])
def test_surface_particles_of_resting_lava(shape):
    """Every particle with a face on the free surface, or within one
    spacing of the top, is flagged; none deeper than two spacings is.
    (A particle at an inner corner of the lattice's staircase, touching the
    surface only along an edge, 0.71 s away, may go either way.)"""
    s = 0.05
    lava = LavaFlow(flat_grid(), particle_spacing=s, rheology=Newtonian(1e4), thermal=False)
    if shape == "box":
        lava.add_lava(box=((0.5, 1.3), (0.5, 1.3), 0.4))
    else:
        lava.add_lava(x=1.15, y=1.15, radius=0.4, height=0.4)
    flagged, face, euclid = lattice_depths(lava, 0.4)
    assert flagged[face <= s].all()
    assert not flagged[euclid > 2 * s].any()
    assert (euclid > 2 * s).sum() > 100  # there is an interior to get wrong


def test_cooling_flow_solidifies_and_leaves_the_solve():
    thermal = Thermal(heat_capacity=60.0, solidus=1100.0, ground_conductivity=5.0)
    grid = flat_grid((20, 40))
    grid.at_node["topographic__elevation"][:] = 0.2 * (grid.x_of_node.max() - grid.x_of_node)
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Newtonian(200.0), thermal=thermal)
    lava.add_lava(x=1.0, y=1.0, radius=0.25, height=0.1, temperature=1150.0)
    n = lava.stats["n_particles"]
    active = [lava.stats["n_active"]]
    for _ in range(10):
        lava.run_one_step(0.5)
        active.append(lava.stats["n_active"])
        if active[-1] == 0:
            break
    assert active[-1] == 0
    assert all(a >= b for a, b in zip(active, active[1:]))
    assert any(0 < a < n for a in active)  # it froze progressively
    p = lava.particles
    assert bool(p.is_solid.all()) and p.sizes["particle"] == n
    assert float(np.abs(p.vx).max()) == 0.0
    assert grid.at_node["lava_deposit__thickness"].sum() * grid.dx * grid.dy == pytest.approx(
        n * 0.05**3)
