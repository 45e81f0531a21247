"""Density: the continuity equation and delta-SPH density diffusion."""
from numba import njit


@njit(cache=True, inline="always")
def continuity_rate(mass, dvx, dvy, dvz, f, dx, dy, dz):
    """``m (v_i - v_j) . grad_i W_ij``: one pair's share of ``d rho_i / dt``
    (Stora et al. 1999, section 2.2; Monaghan 1992)."""
    return mass * (dvx * dx + dvy * dy + dvz * dz) * f


@njit(cache=True, inline="always")
def density_diffusion_rate(diffusion, volume_j, density_i, density_j, hydrostatic_jump, f):
    """delta-SPH (Molteni & Colagrossi 2009) with the hydrostatic correction
    of Fourtakas et al. (2019): ``-diffusion V_j (rho_j - rho_i - drho_H) F``,
    ``diffusion = 2 delta h c`` and ``drho_H = rho0 g (z_i - z_j) / c^2`` the
    density difference a resting, hydrostatically compressed pool has."""
    return -diffusion * volume_j * (density_j - density_i - hydrostatic_jump) * f
