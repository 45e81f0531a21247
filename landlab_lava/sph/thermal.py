"""Heat exchange at the lava's boundaries: air above, ground below.

Conduction inside the flow is in the interaction pass (:mod:`.forces`).
Here, with ``s`` the particle spacing, ``m = rho0 s^3`` the particle mass
and ``c`` the heat capacity:

- **surface to air**, on particles flagged by :mod:`.surface`, through an
  exposed area ``s^2`` (the top face of the particle's cube):

  - ``"radiative"``: ``q = eps sigma (T^4 - Ta^4) + h_c (T - Ta)``
    (temperatures in kelvin for radiation), ``dT/dt = -q s^2 / (m c)``;
  - ``"stora1999"``: the seed's linear law ``dT/dt = -k_ext (T - Ta) r^2 /
    (m c)`` with ``r`` the radius of the particle's sphere,
    ``4/3 pi r^3 = m / rho0`` (the seed's law has no ``c``; we keep
    ``k_ext`` in W/m2/K so that it compares with ``h_c``);

- **base to ground**, on particles closer than one spacing to the ground:
  conduction through half a spacing of lava and half a spacing of ground
  held at ``Tg``, ``q = (T - Tg) / (s / (2 k) + s / (2 k_g))``, through the
  particle's footprint ``s^2``.
"""
from numba import njit, prange

from ..grids.terrain import ground_height_normal

STEFAN_BOLTZMANN = 5.670374419e-8
KELVIN = 273.15
RADIATIVE = 0
STORA1999 = 1


@njit(cache=True, inline="always")
def conduction_pair(volume_j, temperature_i, temperature_j, f, r2, eta2):
    """One pair's share of the Brookshaw (1985) Laplacian ``lap T_i / 2``:
    ``V_j (T_i - T_j) F r^2 / (r^2 + eta^2)``; the interaction pass scales
    the sum by ``2 k / (rho_i c)``."""
    return volume_j * (temperature_i - temperature_j) * f * r2 / (r2 + eta2)


@njit(parallel=True, cache=True)
def boundary_heat_rate(x, y, z, temperature, is_surface, spacing, rest_density,
                       heat_capacity, conductivity, surface_law, emissivity,
                       convection_coefficient, air_temperature, stora_coefficient,
                       ground_temperature, ground_conductivity, ground, kind, tx0,
                       ty0, tdx, tdy, temperature_rate):
    """Add the boundary heat terms to ``temperature_rate`` (K/s), in place."""
    n = x.shape[0]
    heat_per_kelvin = rest_density * spacing**3 * heat_capacity
    area = spacing * spacing
    sphere_area = (3.0 / (4.0 * 3.141592653589793)) ** (2.0 / 3.0) * area
    air_k4 = (air_temperature + KELVIN) ** 4
    resistance = 0.0
    if ground_conductivity > 0.0 and conductivity > 0.0:
        resistance = 0.5 * spacing / conductivity + 0.5 * spacing / ground_conductivity
    for i in prange(n):
        t = temperature[i]
        loss = 0.0
        if is_surface[i]:
            if surface_law == RADIATIVE:
                tk = t + KELVIN
                q = (emissivity * STEFAN_BOLTZMANN * (tk * tk * tk * tk - air_k4)
                     + convection_coefficient * (t - air_temperature))
                loss += q * area
            else:
                loss += stora_coefficient * (t - air_temperature) * sphere_area
        if resistance > 0.0:
            zg, gnx, gny, gnz = ground_height_normal(x[i], y[i], ground, kind, tx0,
                                                     ty0, tdx, tdy)
            if (z[i] - zg) * gnz < spacing:
                loss += (t - ground_temperature) / resistance * area
        temperature_rate[i] -= loss / heat_per_kelvin


def conduction_rate(x, y, z, temperature, density, mass, h, conductivity,
                    heat_capacity):
    """``dT/dt`` (K/s) of heat conduction alone among free particles.

    The interaction pass of :mod:`.forces` with the particles at rest and
    no ground in reach; for tests and for users who want the operator.
    Arrays are in any order; the result is in the same order.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.sph.thermal import conduction_rate
    >>> x = np.array([0.0, 1.0]); y = z = np.zeros(2)
    >>> rate = conduction_rate(x, y, z, np.array([1.0, 0.0]), np.ones(2), 1.0,
    ...                        1.0, 1.0, 1.0)
    >>> bool(rate[0] < 0.0 < rate[1]), float(rate.sum())
    (True, 0.0)
    """
    import numpy as np

    from ..grids.column_grid import ColumnGrid
    from .boundary import WALL_TABLE
    from .forces import interaction_rates

    x, y, z, temperature, density = (np.ascontiguousarray(a, dtype=float) for a in
                                     (x, y, z, temperature, density))
    n = x.shape[0]
    grid = ColumnGrid(2.0 * h, anchor=(float(x.min()), float(y.min())))
    order = grid.build(x, y, z)
    ground = np.full((2, 2), float(z.min()) - 1e3 * h)
    kind = np.zeros((2, 2), dtype=np.int8)
    zeros = np.zeros(n)
    out = [np.empty(n) for _ in range(9)]
    interaction_rates(
        x[order], y[order], z[order], zeros, zeros, zeros, density[order], zeros,
        zeros, temperature[order], mass, h, 1.0, 1.0, 0.0, 0.0, 0.0, False,
        conductivity, heat_capacity, 0.0, h, False, *grid.arrays(), ground, kind,
        float(x.min()) - 1.0, float(y.min()) - 1.0, 1e6, 1e6, WALL_TABLE, *out)
    rate = np.empty(n)
    rate[order] = out[7]
    return rate
