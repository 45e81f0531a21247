"""Where the lubrication (thin-sheet) approximation holds.

The sheet method solves the depth-averaged lubrication equations: a
viscous sheet much thinner than it is long, whose inertia is negligible
against its viscous stresses, on slopes gentle enough that the ground's
gradient stands for the sine of its angle. With ``H`` the thickness, ``L``
the length over which it varies, ``U`` the depth-averaged speed and ``nu =
mu / rho``, lubrication theory is the leading order in ``eps = H / L`` and
in the reduced Reynolds number ``Re* = eps Re = (U H / nu) (H / L)``; its
error is ``O(eps^2, Re*)`` (e.g. Oron, Davis & Bankoff 1997, section II).
The method therefore calls a scene invalid where

- ``Re* > MAX_REDUCED_REYNOLDS`` (1): inertia matters (fast, hot lava);
- ``H / L > MAX_ASPECT`` (0.3): the flow is nearly as thick as it is long;
- the ground slope exceeds ``MAX_SLOPE`` (0.58, 30 degrees): a steep fall,
  where ``tan`` and ``sin`` of the angle part by more than 15 %.

References
----------
Oron, A., Davis, S. H. & Bankoff, S. G. (1997). Long-scale evolution of
thin liquid films. Reviews of Modern Physics, 69, 931-980.
"""
import math

from ...params.checks import check_number

#: Largest reduced Reynolds number ``Re H / L`` of a valid sheet.
MAX_REDUCED_REYNOLDS = 1.0
#: Largest aspect ratio ``H / L`` of a valid sheet.
MAX_ASPECT = 0.3
#: Largest ground slope (m/m) of a valid sheet (30 degrees).
MAX_SLOPE = math.tan(math.radians(30.0))


def sheet_speed(thickness, viscosity, slope, density=2500.0, gravity=9.81):
    """Depth-averaged speed (m/s) of a Newtonian sheet on a slope,
    ``U = rho g H^2 S / (3 mu)`` (Nusselt's film)."""
    return density * gravity * thickness**2 * slope / (3.0 * viscosity)


def reduced_reynolds(thickness, length, speed, viscosity, density=2500.0):
    """``Re* = (rho U H / mu) (H / L)``."""
    return density * speed * thickness / viscosity * (thickness / length)


def sheet_validity(thickness, length, viscosity, slope=0.0, speed=None, density=2500.0,
                   gravity=9.81):
    """Is the sheet method valid for a flow of this size? ``(ok, reason)``.

    Parameters
    ----------
    thickness : float
        Typical lava thickness ``H`` (m, > 0).
    length : float
        Length ``L`` over which the flow varies (m, > 0): its length, or the
        grid spacing if that is shorter than the relief's wavelength.
    viscosity : float
        Dynamic viscosity ``mu`` (Pa s, > 0), at the eruption temperature.
    slope : float, optional
        Steepest ground slope under the flow (m/m, >= 0).
    speed : float, optional
        Depth-averaged speed ``U`` (m/s, >= 0); by default the Newtonian
        film speed on ``max(slope, H / L)`` (:func:`sheet_speed`).
    density, gravity : float, optional
        kg/m3 and m/s2 (> 0).

    Returns
    -------
    ok : bool
    reason : str
        The figures and, where not ok, which condition broke.

    Examples
    --------
    >>> from landlab_lava.methods.sheet import sheet_validity
    >>> ok, why = sheet_validity(thickness=5.0, length=2000.0, viscosity=1e4, slope=0.05)
    >>> ok
    True
    >>> sheet_validity(thickness=2.0, length=100.0, viscosity=100.0, slope=0.2)[0]
    False
    >>> sheet_validity(thickness=-1.0, length=1.0, viscosity=1.0)
    Traceback (most recent call last):
    ...
    ValueError: thickness must be a finite number > 0, got -1.0

    References
    ----------
    Oron, A., Davis, S. H. & Bankoff, S. G. (1997). Long-scale evolution of
    thin liquid films. Reviews of Modern Physics, 69, 931-980.
    """
    h = check_number("thickness", thickness, low=0.0, strict=True)
    length = check_number("length", length, low=0.0, strict=True)
    mu = check_number("viscosity", viscosity, low=0.0, strict=True)
    slope = check_number("slope", slope, low=0.0)
    rho = check_number("density", density, low=0.0, strict=True)
    g = check_number("gravity", gravity, low=0.0, strict=True)
    aspect = h / length
    if speed is None:
        u = sheet_speed(h, mu, max(slope, aspect), rho, g)
    else:
        u = check_number("speed", speed, low=0.0)
    re = reduced_reynolds(h, length, u, mu, rho)
    figures = f"Re* = {re:.3g}, H/L = {aspect:.3g}, slope = {slope:.3g}, U = {u:.3g} m/s"
    broken = []
    if re > MAX_REDUCED_REYNOLDS:
        broken.append(f"reduced Reynolds number above {MAX_REDUCED_REYNOLDS:g} "
                      "(inertia matters)")
    if aspect > MAX_ASPECT:
        broken.append(f"aspect ratio above {MAX_ASPECT:g} (as thick as it is long)")
    if slope > MAX_SLOPE:
        broken.append(f"slope above {MAX_SLOPE:.2f} (a steep fall)")
    if broken:
        return False, "sheet not valid: " + "; ".join(broken) + f" ({figures})"
    return True, f"sheet valid ({figures})"
