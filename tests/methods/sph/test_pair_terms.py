"""The interaction pass against a plain NumPy reference, term by term."""
import numpy as np
import pytest

from landlab_lava.grids.column_grid import ColumnGrid
from landlab_lava.grids.terrain import Terrain
from landlab_lava.methods.sph.bundles import Constants, PairTerms, Rates, State
from landlab_lava.methods.sph.ground import ground_bundle
from landlab_lava.methods.sph.kernels import kernel_gradient_factor, kernel_value
from landlab_lava.methods.sph.passes import interaction_rates
from landlab_lava.methods.sph.terms.pressure import state_equation

H = 0.12
MASS = 2500.0 * 0.1**3
C = 20.0
RHO0 = 2500.0
G = 9.81


def cloud(n=150, seed=0):
    rng = np.random.default_rng(seed)
    x, y, z = rng.uniform(0.0, 0.6, (3, n))
    v = rng.normal(0.0, 0.3, (3, n))
    rho = RHO0 * (1.0 + rng.uniform(-0.01, 0.02, n))
    mu = rng.uniform(10.0, 100.0, n)
    t = rng.uniform(1000.0, 1200.0, n)
    return x, y, z, v, rho, mu, t


def run_pass(x, y, z, v, rho, mu, t, delta=0.0, alpha=0.0, k=0.0, relaxation=False):
    n = x.size
    grid = ColumnGrid(2 * H, anchor=(0.0, 0.0))
    order = grid.build(x, y, z)
    inv = np.empty(n, dtype=int)
    inv[order] = np.arange(n)
    pressure = state_equation(rho, RHO0, C * C)
    # a ground far below, out of reach
    terrain = Terrain(np.full((2, 2), -100.0), np.zeros((2, 2), dtype=np.int8),
                      (10.0, 10.0), (-1.0, -1.0))
    out = Rates(*(np.empty(n) for _ in range(9)))
    o = order
    state = State(x[o], y[o], z[o], v[0][o], v[1][o], v[2][o], rho[o], t[o])
    constants = Constants(MASS, H, 0.1, RHO0, C, G, 0.0, delta, alpha, k, 1200.0)
    terms = PairTerms(pressure=True, artificial_viscosity=alpha > 0.0,
                      density_diffusion=delta > 0.0, laminar_viscosity=not relaxation,
                      relaxation=relaxation, conduction=k > 0.0)
    interaction_rates(state, pressure[o], mu[o], constants, terms, grid.bundle(),
                      ground_bundle(terrain, H), out)
    return [a[inv] for a in out]


def reference(x, y, z, v, rho, mu, t, delta=0.0, alpha=0.0, k=0.0):
    """Brute-force sums over all pairs, straight from the formulas."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    dz = z[:, None] - z[None, :]
    r2 = dx**2 + dy**2 + dz**2
    r = np.sqrt(r2)
    near = (r2 < 4 * H * H) & ~np.eye(x.size, dtype=bool)
    f = np.where(near, kernel_gradient_factor(r, H), 0.0)
    w = np.where(near, kernel_value(r, H), 0.0)
    p = C * C * np.maximum(rho - RHO0, 0.0)
    dv = [vi[:, None] - vi[None, :] for vi in v]
    vdotx = dv[0] * dx + dv[1] * dy + dv[2] * dz
    eta2 = 0.01 * H * H
    pres = -MASS * (p[:, None] / rho[:, None] ** 2 + p[None, :] / rho[None, :] ** 2) * f
    morris = MASS * (mu[:, None] + mu[None, :]) / (rho[:, None] * rho[None, :]) * f * r2 / (r2 + eta2)
    pi = np.where(vdotx < 0, -alpha * H * C * vdotx / (0.5 * (rho[:, None] + rho[None, :]) * (r2 + eta2)), 0.0)
    acc = [(pres * d).sum(1) + (morris * dvi).sum(1) - (MASS * pi * f * d).sum(1)
           for d, dvi in zip((dx, dy, dz), dv)]
    acc[2] = acc[2] - G
    vol = MASS / rho[None, :]
    drho = (MASS * vdotx * f).sum(1)
    drho += (-2 * delta * H * C * vol * (rho[None, :] - rho[:, None] - RHO0 * G * dz / C**2) * f).sum(1)
    dtemp = 2 * k / (rho * 1200.0) * (vol * (t[:, None] - t[None, :]) * f * r2 / (r2 + eta2)).sum(1)
    sw = (vol * w).sum(1) + MASS / rho * kernel_value(0.0, H)
    mean = [((vol * w * vi[None, :]).sum(1) + MASS / rho * kernel_value(0.0, H) * vi) / sw for vi in v]
    return acc, drho, dtemp, mean


@pytest.mark.parametrize("terms", [
    dict(),                              # pressure + laminar viscosity + continuity
    dict(delta=0.1),                     # + density diffusion
    dict(alpha=0.05),                    # + artificial viscosity
    dict(k=50.0),                        # + conduction
    dict(delta=0.1, alpha=0.05, k=50.0),
])
def test_interaction_pass_equals_numpy_reference(terms):
    state = cloud()
    ax, ay, az, drho, _, _, _, dtemp, _ = run_pass(*state, **terms)
    acc, drho_ref, dtemp_ref, _ = reference(*state, **terms)
    for got, want in zip((ax, ay, az), acc):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-9 * np.abs(want).max())
    np.testing.assert_allclose(drho, drho_ref, rtol=1e-10, atol=1e-9 * np.abs(drho_ref).max())
    if terms.get("k"):
        np.testing.assert_allclose(dtemp, dtemp_ref, rtol=1e-10,
                                   atol=1e-9 * np.abs(dtemp_ref).max())


def test_relaxation_mean_velocity_equals_numpy_reference():
    state = cloud(seed=1)
    _, _, _, _, mvx, mvy, mvz, _, _ = run_pass(*state, relaxation=True)
    _, _, _, mean = reference(*state)
    for got, want in zip((mvx, mvy, mvz), mean):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_pressure_and_continuity_conserve_momentum():
    x, y, z, v, rho, mu, t = cloud(seed=2)
    ax, ay, az, *_ = run_pass(x, y, z, v, rho, np.zeros_like(mu), t, alpha=0.05)
    # equal masses: internal forces sum to zero; gravity is the only net force
    assert abs(ax.sum()) < 1e-9 * np.abs(ax).sum()
    assert abs(ay.sum()) < 1e-9 * np.abs(ay).sum()
    assert az.sum() == pytest.approx(-G * x.size, rel=1e-9)
