"""Vents: where and how fast lava erupts, for every method."""
import math
import numbers

from .checks import check_number


class Vent:
    """A point or disc vent.

    Parameters
    ----------
    x, y : float
        Position of the vent centre (m), inside the grid on an open core node.
    effusion_rate : float or callable
        Lava volume flux (m3/s), a number ``>= 0`` or a function of time (s)
        returning one.
    temperature : float
        Eruption temperature (degC), above absolute zero.
    radius : float, optional
        Radius of the vent (m); ``None`` means one particle spacing.
    start, stop : float, optional
        The vent emits for ``start <= t < stop`` (s).

    Examples
    --------
    >>> from landlab_lava import Vent
    >>> vent = Vent(x=10.0, y=20.0, effusion_rate=5.0, temperature=1150.0)
    >>> vent.rate(0.0)
    5.0
    >>> Vent(x=0.0, y=0.0, effusion_rate=-1.0, temperature=1150.0)
    Traceback (most recent call last):
    ...
    ValueError: effusion_rate must be a finite number >= 0 m3/s, got -1.0
    """

    def __init__(self, x, y, effusion_rate, temperature=1150.0, radius=None,
                 start=0.0, stop=math.inf):
        self.x = check_number("x", x, "m")
        self.y = check_number("y", y, "m")
        if callable(effusion_rate):
            self.effusion_rate = effusion_rate
        else:
            self.effusion_rate = check_number("effusion_rate", effusion_rate, "m3/s", low=0.0)
        self.temperature = check_number("temperature", temperature, "degC", low=-273.15, strict=True)
        self.radius = None if radius is None else check_number("radius", radius, "m", low=0.0, strict=True)
        self.start = check_number("start", start, "s")
        if isinstance(stop, numbers.Real) and stop == math.inf:
            self.stop = math.inf
        else:
            self.stop = check_number("stop", stop, "s")
        if self.stop <= self.start:
            raise ValueError(f"stop must be > start ({self.start} s), got {self.stop!r}")

    def rate(self, t):
        """Effusion rate (m3/s) at time ``t``; zero outside ``[start, stop)``."""
        if t < self.start or t >= self.stop:
            return 0.0
        if callable(self.effusion_rate):
            q = self.effusion_rate(t)
            if isinstance(q, bool) or not isinstance(q, numbers.Real) or not (
                    math.isfinite(q) and q >= 0.0):
                raise ValueError(
                    f"effusion_rate must return a finite number >= 0 m3/s, "
                    f"got {q!r} at t = {t} s")
            return float(q)
        return self.effusion_rate

    def volume(self, t0, t1):
        """Volume erupted over ``[t0, t1]`` (m3): exact for a constant rate,
        midpoint rule (within the open interval) for a function of time."""
        a = max(t0, self.start)
        b = min(t1, self.stop)
        if b <= a:
            return 0.0
        return self.rate(0.5 * (a + b)) * (b - a)

    def __repr__(self):
        return (f"Vent(x={self.x}, y={self.y}, effusion_rate={self.effusion_rate!r}, "
                f"temperature={self.temperature}, radius={self.radius}, "
                f"start={self.start}, stop={self.stop})")
