"""Pressure: the state equation and the symmetric pressure force.

Stora et al. (1999), section 2.2, after Desbrun & Gascuel (1996)."""
import numpy as np
from numba import njit


def state_equation(density, rest_density, stiffness, out=None):
    """``P = k max(rho - rho0, 0)`` (Pa), ``k = c^2`` (m2/s2).

    The seed's ``P = k (rho - rho0)``, without tension: a negative pressure
    pulls particles into clumps (the tensile instability) and into the
    ground, while expanded lava at a free surface or in spray just carries
    no pressure.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.methods.sph.terms.pressure import state_equation
    >>> state_equation(np.array([2490.0, 2510.0]), 2500.0, 100.0).tolist()
    [0.0, 1000.0]
    """
    out = np.empty_like(density) if out is None else out
    np.subtract(density, rest_density, out=out)
    np.maximum(out, 0.0, out=out)
    out *= stiffness
    return out


@njit(cache=True, inline="always")
def pressure_acceleration(mass, pressure_term_i, pressure_j, density_j, f, dx, dy, dz):
    """``-m (P_i / rho_i^2 + P_j / rho_j^2) grad_i W_ij`` for one pair.

    ``pressure_term_i = P_i / rho_i^2``; ``grad_i W_ij = f (dx, dy, dz)`` with
    ``(dx, dy, dz) = x_i - x_j``. Symmetric in ``i, j`` up to the sign, so
    momentum is conserved.
    """
    c = -mass * (pressure_term_i + pressure_j / (density_j * density_j)) * f
    return c * dx, c * dy, c * dz
