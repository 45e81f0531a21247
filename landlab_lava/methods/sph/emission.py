"""Emission: the particles a vent (:class:`~landlab_lava.params.vents.Vent`)
emits at its volumetric rate.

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

import numpy as np

#: A new particle needs this clearance (in spacings) from every other.
CLEARANCE = 0.9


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
        self.set_ground(ground_height)
        self.erupted_volume = 0.0
        self.emitted = 0

    def set_ground(self, ground_height):
        """Take the ground heights of the vent's sites from ``ground_height(x, y)``."""
        self.site_ground = np.asarray(ground_height(self.site_x, self.site_y), dtype=float)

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
