"""``method="auto"``: the method for a scene, and why.

:func:`choose_method` is the rule; :func:`settle` applies it to a method
that has its lava and vents (at the first step of a run) and hands the state
over to the chosen method.
"""
import math

import numpy as np

from .implicit import IMPLICIT_COURANT
from .sph.kernels import SMOOTHING_RATIO

#: ``method="auto"`` takes the implicit method when its step is expected to
#: be more than this many times the explicit one: an implicit step costs
#: about this many explicit ones (see benchmarks/accuracy_vs_speed.py).
IMPLICIT_COST_RATIO = 100.0


def choose_method(spacing, sound_speed, gravity, thickness, viscosity_min,
                  viscosity_max, density):
    """The method for a scene, and why (the rule of ``method="auto"``).

    The explicit step is ``min(0.25 h / c, 0.125 h^2 / nu_max)`` (sound and
    viscous limits at the stiffest lava); the implicit step is
    ``0.4 h / v`` with ``v`` the speed of a viscous sheet of the scene's
    thickness ``H`` on a unit slope, ``g H^2 / (3 nu_min)``, but no more
    than the free-fall speed ``sqrt(2 g H)``. The implicit method is chosen
    when its step is more than ``IMPLICIT_COST_RATIO`` times the explicit one.

    Examples
    --------
    >>> from landlab_lava.methods.auto import choose_method
    >>> choose_method(0.05, 24.0, 9.81, 0.3, 1e6, 1e6, 2500.0)[0]
    'implicit'
    >>> choose_method(2.0, 140.0, 9.81, 10.0, 72.0, 72.0, 2500.0)[0]
    'wcsph'
    """
    h = SMOOTHING_RATIO * spacing
    nu_max = viscosity_max / density
    nu_min = viscosity_min / density
    explicit = min(0.25 * h / sound_speed, 0.125 * h * h / nu_max)
    speed = min(gravity * thickness**2 / (3.0 * nu_min), math.sqrt(2.0 * gravity * thickness))
    implicit = IMPLICIT_COURANT * h / speed
    ratio = implicit / explicit
    method = "implicit" if ratio > IMPLICIT_COST_RATIO else "wcsph"
    reason = (f"{method}: expected implicit step {implicit:.3g} s (lava speed "
              f"{speed:.3g} m/s) is {ratio:.3g} times the explicit step {explicit:.3g} s "
              f"(viscosity {viscosity_min:.3g} to {viscosity_max:.3g} Pa s, thickness "
              f"{thickness:.3g} m); the implicit method pays from "
              f"{IMPLICIT_COST_RATIO:g} times")
    return method, reason


def settle(method, vents, build):
    """``(method, reason)`` for an SPH method that has its lava and vents:
    the same object if the rule keeps it, else ``build(name)`` with the
    state handed over; ``(method, None)`` while there is nothing to judge by
    (no vents and no lava)."""
    temperatures = [v.temperature for v in vents] + list(method.particles.temperature)
    if not temperatures:
        return method, None
    t = np.asarray(temperatures, dtype=float)
    material = method.material
    mu = material.rheology.viscosity(t)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), t.shape)
    stiffest = float(mu.max())
    if material.yield_strength or method.crust is not None:
        # a yield strength (the law's or the crust's) drives the apparent
        # viscosity of resting lava up to the cap
        stiffest = float(method.rheology.max_viscosity)
    name, reason = choose_method(method.spacing, method.sound_speed, method.gravity,
                                 method.thickness, float(mu.min()), stiffest,
                                 method.rest_density)
    if name != method.name:
        chosen = build(name)
        chosen.restore(method.checkpoint())
        method = chosen
    return method, f"auto -> {reason}"
