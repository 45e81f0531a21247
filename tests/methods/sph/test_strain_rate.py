"""The strain rate of the interaction pass and its kernel correction
(:func:`~landlab_lava.methods.sph.passes.corrected_gradient`), against NumPy
and against a linear velocity field whose strain rate is known."""
import numpy as np
import pytest

from landlab_lava.grids.column_grid import ColumnGrid
from landlab_lava.grids.terrain import Terrain
from landlab_lava.methods.sph.bundles import Constants, PairTerms, Rates, State
from landlab_lava.methods.sph.ground import ground_bundle
from landlab_lava.methods.sph.passes import (MIN_CORRECTION_DETERMINANT,
                                             corrected_gradient)

SPACING = 0.1
H = 1.2 * SPACING
RHO0 = 2500.0
MASS = RHO0 * SPACING**3


def test_corrected_gradient_equals_numpy_solve():
    """``G M^-1`` for random gradients and symmetric positive matrices, and
    ``G`` itself where ``det M`` is below the bound."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        g = rng.normal(size=(3, 3))
        a = rng.normal(size=(3, 3))
        m = a @ a.T + 0.2 * np.eye(3)
        packed = (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])
        got = np.reshape(corrected_gradient(tuple(g.ravel()), packed), (3, 3))
        want = g @ np.linalg.inv(m) if np.linalg.det(m) >= MIN_CORRECTION_DETERMINANT else g
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    flat = (1.0, 1.0, 0.5 * MIN_CORRECTION_DETERMINANT, 0.0, 0.0, 0.0)
    g = tuple(rng.normal(size=9))
    assert corrected_gradient(g, flat) == g


def _slab_strain_rates(velocity, correction, layers=3):
    """Strain rates of a slab of lava on its lattice (15 x 15 particles,
    ``layers`` deep) on flat ground at z = 0, the first layer at s/2, moving
    with ``velocity(x, y, z) -> (vx, vy, vz)``; returns ``(z, strain_rate)``."""
    from landlab_lava.methods.sph.passes import interaction_rates

    c = (np.arange(15) + 0.5) * SPACING
    x, y, z = (a.ravel() for a in np.meshgrid(c, c, (np.arange(layers) + 0.5) * SPACING,
                                              indexing="ij"))
    vx, vy, vz = velocity(x, y, z)
    n = x.size
    grid = ColumnGrid(2 * H, anchor=(0.0, 0.0))
    o = grid.build(x, y, z)
    terrain = Terrain(np.zeros((2, 2)), np.zeros((2, 2), dtype=np.int8), (10.0, 10.0),
                      (-1.0, -1.0))
    out = Rates(*(np.zeros(n) for _ in range(9)))
    state = State(x[o], y[o], z[o], vx[o], vy[o], vz[o], np.full(n, RHO0), np.zeros(n))
    constants = Constants(MASS, H, SPACING, RHO0, 20.0, 9.81, 0.0, 0.0, 0.0, 0.0, 1200.0)
    interaction_rates(state, np.zeros(n), np.zeros(n), constants,
                      PairTerms(strain=True, strain_correction=correction), grid.bundle(),
                      ground_bundle(terrain, H), out)
    return z[o], out.strain_rate


@pytest.mark.parametrize("velocity, rate", [
    # a shear over the ground, no slip at z = 0: |D| = a
    (lambda x, y, z: (2.0 * z, 0.0 * z, 0.0 * z), 2.0),
    # a shear across both axes: |D| = sqrt(a^2 + b^2)
    (lambda x, y, z: (2.0 * z, -1.5 * z, 0.0 * z), 2.5),
])
def test_corrected_strain_rate_is_exact_for_a_linear_field(velocity, rate):
    """With the correction the strain rate of a linear velocity field is
    exact at every particle of a slab three layers deep (its free top, its
    edges, the layer by the ground) and of a single layer; without it the
    top layer reads the shear at about half and a single layer at about
    0.45 of it."""
    for layers in (3, 1):
        z, corrected = _slab_strain_rates(velocity, True, layers)
        np.testing.assert_allclose(corrected, rate, rtol=1e-9)
    z, plain = _slab_strain_rates(velocity, False)
    assert np.median(plain[z > z.max() - 0.5 * SPACING]) < 0.8 * rate
    z, plain = _slab_strain_rates(velocity, False, 1)
    assert np.median(plain) < 0.6 * rate
