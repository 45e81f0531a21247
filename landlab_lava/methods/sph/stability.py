"""The SPH methods' bound on compression, the sound speed it asks for, and
the check of a sound speed made before any work (a ``ValueError`` naming
the parameter and its allowed range). The vent checks are in
:mod:`landlab_lava.methods.sph.emission`
(:func:`~landlab_lava.methods.sph.emission.check_vent_disc`,
:func:`~landlab_lava.methods.sph.emission.check_emission`).
"""
import math

#: Compression ``rho / rho0 - 1`` that stops a run. Weakly compressible SPH
#: aims at ~1 %; impacts of thin, nearly inviscid sheets reach ~v/c ~ 10 %
#: transiently without harm; beyond 20 % the state equation is meaningless
#: (expansion is harmless: pressure is clipped at zero). A sound speed whose
#: hydrostatic compression ``g H / c^2`` passes it is refused up front.
MAX_COMPRESSION = 0.2
#: The compression the advice aims at: weakly compressible SPH's ~1 %.
TARGET_COMPRESSION = 0.01


def sound_speed_needed(thickness, gravity=9.81, compression=TARGET_COMPRESSION):
    """The sound speed (m/s) that keeps lava ``thickness`` m thick within
    ``compression`` of its rest density under its own weight:
    ``sqrt(g H / compression)``."""
    return math.sqrt(gravity * thickness / compression)


def check_sound_speed(sound_speed, thickness, gravity=9.81, method="wcsph"):
    """Refuse a sound speed too low for the lava's thickness (explicit method).

    Parameters
    ----------
    sound_speed : float
        The numerical sound speed asked for (m/s).
    thickness : float
        The thickest lava the run holds at rest (m): what ``add_lava``
        adds, or the component's default of five particle spacings.
    gravity : float
        m/s2.
    method : str
        Only ``"wcsph"`` compresses resting lava by its sound speed; for the
        others (``"auto"`` may not pick it) nothing is checked.

    Raises
    ------
    ValueError
        Naming ``sound_speed`` and the least value that works.

    Examples
    --------
    >>> from landlab_lava.methods.sph.stability import check_sound_speed
    >>> check_sound_speed(30.0, 2.0)
    >>> check_sound_speed(0.5, 2.0)
    Traceback (most recent call last):
    ...
    ValueError: sound_speed = 0.5 m/s is too low for lava 2 m thick: its weight compresses it by g H / c^2 = 78.5 (more than 0.2, where the explicit scheme stops; a smaller step cannot help); sound_speed must be >= 9.9 m/s (44.3 m/s keeps it within 1 %), or leave it out for the default 10 sqrt(2 g H) = 62.6 m/s
    """
    if method != "wcsph" or sound_speed is None or thickness <= 0.0:
        return
    compression = gravity * thickness / sound_speed**2
    if compression <= MAX_COMPRESSION:
        return
    least = sound_speed_needed(thickness, gravity, MAX_COMPRESSION)
    good = sound_speed_needed(thickness, gravity)
    default = 10.0 * math.sqrt(2.0 * gravity * thickness)
    raise ValueError(
        f"sound_speed = {sound_speed:g} m/s is too low for lava {thickness:g} m thick: its "
        f"weight compresses it by g H / c^2 = {compression:.3g} (more than "
        f"{MAX_COMPRESSION:g}, where the explicit scheme stops; a smaller step cannot "
        f"help); sound_speed must be >= {least:.3g} m/s ({good:.3g} m/s keeps it within "
        f"{100 * TARGET_COMPRESSION:g} %), or leave it out for the default "
        f"10 sqrt(2 g H) = {default:.3g} m/s")


def density_error_advice(compression, sound_speed):
    """The wording the explicit scheme's density error should end with
    (``WCSPHSolver._check_state``): the sound speed to ask for, and no step
    advice (the compression of a weakly compressible fluid scales as
    ``1 / c^2``, not with the step).

    Examples
    --------
    >>> from landlab_lava.methods.sph.stability import density_error_advice
    >>> density_error_advice(68.7, 0.5)
    'sound_speed = 0.5 m/s is too low for this lava (a smaller step cannot help): give sound_speed >= 41.4 m/s, or leave it out for the automatic value'
    """
    needed = sound_speed * math.sqrt(compression / TARGET_COMPRESSION)
    return (f"sound_speed = {sound_speed:.3g} m/s is too low for this lava (a smaller "
            f"step cannot help): give sound_speed >= {needed:.3g} m/s, or leave it out "
            "for the automatic value")
