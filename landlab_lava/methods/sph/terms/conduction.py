"""Heat conduction inside the flow (Brookshaw 1985; Cleary & Monaghan 1999):
``dT_i/dt = 2 k / (rho_i c_p) sum_j V_j (T_i - T_j) F r^2 / (r^2 + 0.01 h^2)``,
one pair term of the interaction pass (:mod:`..passes`).

References
----------
Brookshaw, L. (1985). A method of calculating radiative heat diffusion in
particle simulations. Proc. Astron. Soc. Aust. 6, 207-210.

Cleary, P. W., & Monaghan, J. J. (1999). Conduction modelling using
smoothed particle hydrodynamics. J. Comput. Phys. 148, 227-264.
"""
import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def conduction_pair(volume_j, temperature_i, temperature_j, f, r2, eta2):
    """One pair's share of the Brookshaw (1985) Laplacian ``lap T_i / 2``:
    ``V_j (T_i - T_j) F r^2 / (r^2 + eta^2)``; the interaction pass scales
    the sum by ``2 k / (rho_i c)``."""
    return volume_j * (temperature_i - temperature_j) * f * r2 / (r2 + eta2)



def conduction_rate(x, y, z, temperature, density, mass, h, conductivity,
                    heat_capacity):
    """``dT/dt`` (K/s) of heat conduction alone among free particles.

    The interaction pass of :mod:`..passes` with conduction its only pair
    term, the particles at rest and no ground in reach; for tests and for
    users who want the operator. Arrays are in any order; the result is in
    the same order.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.methods.sph.terms.conduction import conduction_rate
    >>> x = np.array([0.0, 1.0]); y = z = np.zeros(2)
    >>> rate = conduction_rate(x, y, z, np.array([1.0, 0.0]), np.ones(2), 1.0,
    ...                        1.0, 1.0, 1.0)
    >>> bool(rate[0] < 0.0 < rate[1]), float(rate.sum())
    (True, 0.0)
    """
    from ....grids.column_grid import ColumnGrid
    from ....grids.terrain import Terrain
    from ..bundles import Constants, PairTerms, Rates, State
    from ..ground import ground_bundle
    from ..passes import interaction_rates

    x, y, z, temperature, density = (np.ascontiguousarray(a, dtype=float) for a in
                                     (x, y, z, temperature, density))
    n = x.shape[0]
    grid = ColumnGrid(2.0 * h, anchor=(float(x.min()), float(y.min())))
    order = grid.build(x, y, z)
    # a ground far below, out of every kernel's reach
    terrain = Terrain(np.full((2, 2), float(z.min()) - 1e3 * h), np.zeros((2, 2), np.int8),
                      (1e6, 1e6), (float(y.min()) - 1.0, float(x.min()) - 1.0))
    zeros = np.zeros(n)
    state = State(x[order], y[order], z[order], zeros, zeros, zeros, density[order],
                  temperature[order])
    constants = Constants(mass, h, h, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, conductivity,
                          heat_capacity)
    rates = Rates(*(np.empty(n) for _ in Rates._fields))
    interaction_rates(state, zeros, zeros, constants, PairTerms(conduction=True),
                      grid.bundle(), ground_bundle(terrain, h), rates)
    rate = np.empty(n)
    rate[order] = rates.temperature_rate
    return rate
