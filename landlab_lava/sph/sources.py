"""Sources of lava: vents that emit particles at a volumetric rate.

A vent owes the volume ``integral of Q dt`` since it opened; at the start of
every step it emits as many whole particles (cubes of side ``spacing``) as it
owes, so that at any time

``emitted particles * spacing**3 <= erupted volume < (emitted + 1) * spacing**3``.

New particles appear at the lowest free place over a fixed square lattice of
sites inside the vent's disc: at height ``(k + 1/2) spacing`` above the
ground for the smallest ``k`` whose spot is at least ``0.9 spacing`` from
every particle. Lava is therefore injected from below while the vent is
clear, and piles up as a dome when the flow cannot carry it away.
"""
import math
import numbers

import numpy as np

#: A new particle needs this clearance (in spacings) from every other.
CLEARANCE = 0.9


def _check_number(name, value, low=None, allow_equal=True, unit=""):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number{unit}, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite{unit}, got {value!r}")
    if low is not None and (value < low or (value == low and not allow_equal)):
        op = ">=" if allow_equal else ">"
        raise ValueError(f"{name} must be {op} {low}{unit}, got {value!r}")
    return value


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
    ValueError: effusion_rate must be >= 0.0 m3/s, got -1.0
    """

    def __init__(self, x, y, effusion_rate, temperature=1150.0, radius=None,
                 start=0.0, stop=math.inf):
        self.x = _check_number("x", x, unit=" m")
        self.y = _check_number("y", y, unit=" m")
        if callable(effusion_rate):
            self.effusion_rate = effusion_rate
        else:
            self.effusion_rate = _check_number("effusion_rate", effusion_rate, 0.0,
                                               unit=" m3/s")
        self.temperature = _check_number("temperature", temperature, -273.15,
                                         allow_equal=False, unit=" degC")
        self.radius = None if radius is None else _check_number(
            "radius", radius, 0.0, allow_equal=False, unit=" m")
        self.start = _check_number("start", start, unit=" s")
        if isinstance(stop, numbers.Real) and stop == math.inf:
            self.stop = math.inf
        else:
            self.stop = _check_number("stop", stop, unit=" s")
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


class VentEmitter:
    """Bookkeeping and placement of the particles one vent emits."""

    def __init__(self, vent, spacing, ground_height):
        self.vent = vent
        self.spacing = spacing
        radius = vent.radius if vent.radius is not None else spacing
        self.radius = radius
        k = int(radius / spacing)
        offsets = np.arange(-k, k + 1) * spacing
        ox, oy = np.meshgrid(offsets, offsets)
        inside = ox**2 + oy**2 <= radius**2 + 1e-9
        self.site_x = vent.x + ox[inside]
        self.site_y = vent.y + oy[inside]
        # centre first, then outward: small vents stay round
        order = np.argsort(ox[inside] ** 2 + oy[inside] ** 2, kind="stable")
        self.site_x = self.site_x[order]
        self.site_y = self.site_y[order]
        self.site_ground = np.asarray(ground_height(self.site_x, self.site_y), dtype=float)
        self.erupted_volume = 0.0
        self.emitted = 0

    @property
    def owed(self):
        """Whole particles erupted but not yet emitted."""
        return int(math.floor(self.erupted_volume / self.spacing**3 + 1e-9)) - self.emitted

    def erupt(self, t0, t1):
        """Account for the volume erupted over ``[t0, t1]``."""
        self.erupted_volume += self.vent.volume(t0, t1)

    def place(self, count, x, y, z):
        """Positions of ``count`` new particles, clear of particles ``x, y, z``."""
        s = self.spacing
        reach = self.radius + 2.0 * s
        near = (x - self.vent.x) ** 2 + (y - self.vent.y) ** 2 <= reach**2
        px, py, pz = list(x[near]), list(y[near]), list(z[near])
        new = []
        clear2 = (CLEARANCE * s) ** 2
        for _ in range(count):
            best = None
            for sx, sy, sg in zip(self.site_x, self.site_y, self.site_ground):
                d2 = (np.asarray(px) - sx) ** 2 + (np.asarray(py) - sy) ** 2
                column = d2 < clear2
                d2 = d2[column]
                zs = np.asarray(pz)[column]
                level = 0
                while True:
                    zc = sg + (level + 0.5) * s
                    if not np.any(d2 + (zs - zc) ** 2 < clear2):
                        break
                    level += 1
                if best is None or level < best[0]:
                    best = (level, sx, sy, zc)
                if level == 0:
                    break
            _, sx, sy, zc = best
            new.append((sx, sy, zc))
            px.append(sx)
            py.append(sy)
            pz.append(zc)
        self.emitted += count
        return np.array(new, dtype=float).reshape(-1, 3)
