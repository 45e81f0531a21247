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


def sheet_scale(terrain, vents, added, viscosity, density, gravity, duration):
    """``(H, L, slope)``: the thickness, length and steepest ground slope of
    the flow a scene makes, to judge the sheet method by.

    ``H`` is the thickest lava added by hand, and for a vent of rate ``Q``
    the thickness scale of a viscous current fed at a constant rate,
    ``(3 mu Q / (rho g))^(1/4)`` (Huppert 1982); ``L`` the larger of the
    grid spacing, the added lava's radius and the radius such a current
    reaches in the first call, ``0.715 (g Q^3 t^4 / (3 nu))^(1/8)``; the
    slope the steepest ground within ``L`` (and the vents' radii) of the
    lava.
    """
    dy, dx = terrain.spacing
    y0, x0 = terrain.origin
    ny, nx = terrain.shape
    xs = x0 + dx * np.arange(nx)
    ys = y0 + dy * np.arange(ny)
    nu = viscosity / density
    thickness, length = 0.0, max(dx, dy)
    centres = []
    for kind, args in added:
        if kind == "cylinder":
            x, y, radius, height, _ = args
        else:
            x0b, x1b, y0b, y1b, height, _ = args
            x, y, radius = 0.5 * (x0b + x1b), 0.5 * (y0b + y1b), 0.5 * max(x1b - x0b, y1b - y0b)
        thickness = max(thickness, height)
        length = max(length, radius)
        centres.append((x, y, radius))
    for vent in vents:
        q = vent.rate(vent.start)
        t = min(duration, vent.stop - vent.start)
        if q > 0.0:
            thickness = max(thickness, (3.0 * viscosity * q / (density * gravity)) ** 0.25)
            length = max(length, 0.715 * (gravity * q**3 * t**4 / (3.0 * nu)) ** 0.125)
        centres.append((vent.x, vent.y, vent.radius or 0.0))
    z = np.asarray(terrain.elevation, dtype=float)
    open_ = np.asarray(terrain.status) != 4
    gy, gx = np.gradient(np.where(open_ & np.isfinite(z), z, np.nanmean(z[open_])), dy, dx)
    steep = np.hypot(gx, gy)
    slope = 0.0
    for x, y, radius in centres:
        near = (np.abs(xs - x)[None, :] <= length + radius) & (
            np.abs(ys - y)[:, None] <= length + radius) & open_
        if near.any():
            slope = max(slope, float(steep[near].max()))
    return thickness, length, slope


def settle(method, vents, build, *, terrain=None, spacing_asked=True, duration=0.0,
           added=()):
    """``(method, reason)`` for a method built at the first step, holding its
    lava and vents: the same object if the rule keeps it, else ``build(name)``
    with the lava handed over (the particle methods' state by checkpoint,
    the sheet's by adding the same lava again); ``(method, None)`` while
    there is nothing to judge by (no vents and no lava)."""
    temperatures = [v.temperature for v in vents] + list(method.particles.temperature)
    if not temperatures:
        return method, None
    t = np.asarray(temperatures, dtype=float)
    material = method.material
    if not spacing_asked and terrain is not None and not material.relaxation:
        from .sheet import sheet_validity

        fluid = float(np.min(material.rheology.viscosity(t)))
        h, length, slope = sheet_scale(terrain, vents, added, fluid, method.rest_density,
                                       method.gravity, duration)
        ok, why = sheet_validity(h, length, fluid, slope=slope, density=method.rest_density,
                                 gravity=method.gravity)
        if ok:
            chosen = build("sheet")
            for kind, args in added:
                (chosen.add_cylinder if kind == "cylinder" else chosen.add_box)(*args)
            return chosen, (f"auto -> sheet: no particle size asked and the flow is a thin "
                            f"viscous sheet (H = {h:.3g} m, L = {length:.3g} m, viscosity "
                            f"{fluid:.3g} Pa s): {why}")
        sheet_note = f"; not sheet: {why}"
    else:
        sheet_note = ("; not sheet: a particle size was asked" if spacing_asked
                      else "")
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
    return method, f"auto -> {reason}{sheet_note}"
