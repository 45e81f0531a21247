"""Vents: where and how fast lava erupts, for every method."""
import math
import numbers

import numpy as np

from .checks import check_number


class PiecewiseRate:
    """An effusion rate (m3/s) linear between ``points`` ``[(t, q), ...]``
    and zero outside them: a hydrograph, as scene files and checkpoints
    write it.

    Examples
    --------
    >>> rate = PiecewiseRate([(0.0, 0.0), (10.0, 20.0), (100.0, 0.0)])
    >>> rate(5.0), rate(10.0), rate(200.0)
    (10.0, 20.0, 0.0)
    """

    def __init__(self, points):
        try:
            points = [(float(t), float(q)) for t, q in points]
        except (TypeError, ValueError):
            raise ValueError(f"effusion_rate must be a number or a list of [time, rate] "
                             f"pairs, got {points!r}") from None
        times = [t for t, _ in points]
        if (len(points) < 2 or not all(math.isfinite(t) and math.isfinite(q) and q >= 0.0
                                       for t, q in points)
                or any(b <= a for a, b in zip(times, times[1:]))):
            raise ValueError("effusion_rate pairs [time, rate] must be at least two, with "
                             f"increasing finite times and finite rates >= 0 m3/s, got {points!r}")
        self.points = points
        self._t = np.array(times)
        self._q = np.array([q for _, q in points])

    def __call__(self, time):
        return float(np.interp(time, self._t, self._q, left=0.0, right=0.0))

    def __repr__(self):
        return f"PiecewiseRate({self.points!r})"


class Vent:
    """A point or disc vent.

    Parameters
    ----------
    x, y : float
        Position of the vent centre (m), inside the grid on an open core node.
    effusion_rate : float, list of (t, q) or callable
        Lava volume flux (m3/s): a number ``>= 0``, a hydrograph of
        ``[time, rate]`` pairs (:class:`PiecewiseRate`), or a function of
        time (s) returning one (a function cannot go into a checkpoint).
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
        if isinstance(effusion_rate, (list, tuple)):
            effusion_rate = PiecewiseRate(effusion_rate)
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

    def spec(self, label="vent"):
        """The vent as plain data (``Vent(**spec)`` rebuilds it); a function
        of time other than a :class:`PiecewiseRate` has no plain form and
        raises ValueError naming ``label``."""
        rate = self.effusion_rate
        if isinstance(rate, PiecewiseRate):
            rate = [list(p) for p in rate.points]
        elif callable(rate):
            raise ValueError(
                f"{label}.effusion_rate is a Python function, which a checkpoint cannot "
                "hold (it loads nothing executable): give a number or a list of "
                "[time, rate] pairs")
        return {"x": self.x, "y": self.y, "effusion_rate": rate,
                "temperature": self.temperature, "radius": self.radius,
                "start": self.start, "stop": self.stop}
