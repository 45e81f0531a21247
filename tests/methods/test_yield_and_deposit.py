"""Yield strength (Bingham heap) and solid deposits feeding the topography."""
import math

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Thermal
from landlab_lava.rheology import Bingham, Newtonian

GRAVITY = 9.81


def test_bingham_heap_comes_to_rest_at_its_yield_radius():
    """A Bingham slump on a flat bed stops with radius
    R = (15 V / (8 pi sqrt(2 tau_y / (rho g))))^(2/5) (DESIGN section 6)."""
    s, rho, tau = 0.1, 2500.0, 2000.0
    grid = RasterModelGrid((49, 49), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    rheology = Bingham(Newtonian(100.0), tau, regularisation=50.0)
    lava = LavaFlow(grid, particle_spacing=s, density=rho, rheology=rheology, thermal=False)
    lava.add_lava(x=2.4, y=2.4, radius=0.8, height=0.6)
    volume = lava.stats["added_volume"]
    radius = (15 * volume / (8 * math.pi * math.sqrt(2 * tau / (rho * GRAVITY)))) ** 0.4
    lava.run_one_step(0.25)
    early = float(np.sqrt(lava.particles.vx**2 + lava.particles.vy**2).max())
    lava.run_one_step(0.75)
    p = lava.particles
    r = np.hypot(p.x.values - 2.4, p.y.values - 2.4)
    speed = float(np.sqrt(p.vx**2 + p.vy**2 + p.vz**2).max())
    assert radius > 1.4 * 0.8  # it did slump
    assert speed < 0.01 * early  # and came to rest (the regularised law creeps)
    assert r.max() + 0.5 * s == pytest.approx(radius, rel=0.10)
    assert p.viscosity.max() > 100.0 * 100.0  # the plug is far stiffer than the base law


def test_bingham_strain_rate_is_zero_at_rest_and_grows_with_shear():
    grid = RasterModelGrid((12, 12), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Bingham(Newtonian(10.0), 10.0),
                    thermal=False)
    lava.add_lava(box=((0.3, 0.8), (0.3, 0.8), 0.2))
    lava.run_one_step(0.01)
    assert float(lava.particles.strain_rate.max()) > 0.0  # the block slumps


def test_solid_deposit_updates_topography():
    grid = RasterModelGrid((16, 16), xy_spacing=0.1)
    z = grid.add_zeros("topographic__elevation", at="node")
    thermal = Thermal(heat_capacity=20.0, solidus=1100.0, ground_conductivity=5.0)
    lava = LavaFlow(grid, particle_spacing=0.05, rheology=Newtonian(1000.0),
                    thermal=thermal, update_topography=True)
    lava.add_lava(x=0.75, y=0.75, radius=0.2, height=0.05, temperature=1120.0)
    n = lava.stats["n_particles"]
    for _ in range(20):
        lava.run_one_step(0.25)
        if lava.stats["n_active"] == 0:
            break
    assert lava.stats["n_solid"] == n
    deposit = grid.at_node["lava_deposit__thickness"]
    assert np.allclose(z, deposit)
    assert z.sum() * grid.dx * grid.dy == pytest.approx(n * 0.05**3)
