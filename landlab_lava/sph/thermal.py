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
