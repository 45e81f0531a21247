"""Viscous pair terms: the Morris laminar operator and Monaghan's artificial
viscosity.

The seed's relaxation toward the neighbours' mean velocity (Stora et al.
1999, section 2.3) is not a pair force: its rate ``alpha(T)`` is the law's
(:class:`~landlab_lava.params.rheology.Stora1999`, on a copy per method in
:class:`~landlab_lava.methods.sph.material.RelaxationMaterial`), the kernel
mean velocity is a term of the interaction pass
(:func:`~landlab_lava.methods.sph.passes.interaction_rates`, ``relaxation``),
and the relaxation is integrated exactly by
:func:`~landlab_lava.methods.sph.integrate.integrate`.
"""
from numba import njit


@njit(cache=True, inline="always")
def laminar_acceleration(mass, viscosity_i, viscosity_j, density_i, density_j, f, r2,
                         eta2, dvx, dvy, dvz):
    """Morris et al. (1997): ``m (mu_i + mu_j) / (rho_i rho_j) F r^2 /
    (r^2 + eta^2) (v_i - v_j)`` (Pa s viscosities, ``eta^2 = 0.01 h^2``)."""
    c = mass * (viscosity_i + viscosity_j) / (density_i * density_j) * f * r2 / (r2 + eta2)
    return c * dvx, c * dvy, c * dvz


@njit(cache=True, inline="always")
def artificial_acceleration(mass, alpha, h, sound_speed, density_i, density_j, f, r2,
                            eta2, v_ij, x_ij):
    """Monaghan (1992), on approaching pairs: ``-m Pi_ij grad_i W_ij`` with
    ``Pi_ij = -alpha h c (v_ij . x_ij) / (rho_ij (r^2 + eta^2))``; zero for
    receding pairs. Adds a kinematic viscosity of about ``alpha h c / 10``.
    ``v_ij`` and ``x_ij`` are the pair's ``(x, y, z)`` velocity and position
    differences."""
    dvx, dvy, dvz = v_ij
    dx, dy, dz = x_ij
    vdotx = dvx * dx + dvy * dy + dvz * dz
    if vdotx >= 0.0:
        return 0.0, 0.0, 0.0
    pi_ij = -alpha * h * sound_speed * vdotx / (0.5 * (density_i + density_j) * (r2 + eta2))
    c = -mass * pi_ij * f
    return c * dx, c * dy, c * dz
