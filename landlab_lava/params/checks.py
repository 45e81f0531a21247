"""The one validator of numbers: every parameter of the package is checked
here, with one message format that names the parameter and its range.

Examples
--------
>>> from landlab_lava.params.checks import check_number
>>> check_number("radius", 2, "m", low=0.0, strict=True)
2.0
>>> check_number("radius", -1.0, "m", low=0.0, strict=True)
Traceback (most recent call last):
...
ValueError: radius must be a finite number > 0 m, got -1.0
>>> check_number("emissivity", 1.5, low=0.0, high=1.0)
Traceback (most recent call last):
...
ValueError: emissivity must be a finite number in [0, 1], got 1.5
"""
import math
import numbers


def describe_range(unit="", low=None, high=None, strict=False):
    """The allowed range in words: ``" > 0 m"``, ``" in [0, 1] s"``, ``""``."""
    unit = f" {unit}" if unit else ""
    if low is not None and high is not None:
        if strict:
            return f" > {low:g} and <= {high:g}{unit}"
        return f" in [{low:g}, {high:g}]{unit}"
    if low is not None:
        return f" {'>' if strict else '>='} {low:g}{unit}"
    if high is not None:
        return f" <= {high:g}{unit}"
    return f" ({unit.strip()})" if unit else ""


def check_number(name, value, unit="", *, low=None, high=None, strict=False):
    """``value`` as a float, or a ValueError naming ``name`` and the range.

    Parameters
    ----------
    name : str
        The parameter, as the user wrote it.
    value : object
        A real number (not a bool), finite.
    unit : str
        Its unit, for the message.
    low, high : float, optional
        Bounds; ``low`` is excluded when ``strict``, ``high`` always included.
    """
    allowed = describe_range(unit, low, high, strict)
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number{allowed}, got {value!r}")
    number = float(value)
    if ((low is not None and (number < low or (strict and number == low)))
            or (high is not None and number > high)):
        raise ValueError(f"{name} must be a finite number{allowed}, got {value!r}")
    return number
