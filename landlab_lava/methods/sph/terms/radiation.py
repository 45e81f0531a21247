"""The heat flux from a lava surface to the air: radiation and convection."""
from numba import njit

from ....params.thermal import KELVIN, STEFAN_BOLTZMANN


@njit(cache=True, inline="always")
def surface_flux(ts, emissivity, convection_coefficient, air_temperature):
    """``q = eps sigma (Ts^4 - Ta^4) + h (Ts - Ta)`` (W/m2), degC in: the
    one radiative and convective flux, of a particle's face or of its skin."""
    tk = ts + KELVIN
    ta = air_temperature + KELVIN
    return (emissivity * STEFAN_BOLTZMANN * (tk * tk * tk * tk - ta * ta * ta * ta)
            + convection_coefficient * (ts - air_temperature))
