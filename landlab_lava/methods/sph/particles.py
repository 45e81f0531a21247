"""Structure-of-arrays particle state with amortised growth.

Every particle has the same mass ``density * spacing**3``: it stands for one
cube of lava of side ``spacing`` at rest density, so volumes are counted in
particles and the volume accounting is exact.
"""
import numpy as np

#: Per-particle float64 state, in the order the solver stores it.
FLOAT_FIELDS = ("x", "y", "z", "vx", "vy", "vz", "density", "temperature",
                "strain_rate", "pressure", "surface_heat")
#: Per-particle flags.
BOOL_FIELDS = ("is_surface", "is_solid")


class Particles:
    """Particle arrays; the live particles are the first :attr:`n` entries.

    Examples
    --------
    >>> from landlab_lava.methods.sph.particles import Particles
    >>> p = Particles()
    >>> p.append(x=[0.0, 1.0], y=[0.0, 0.0], z=[0.5, 0.5], density=2500.0,
    ...          temperature=1100.0)
    >>> p.n, p.x.tolist(), p.ident.tolist()
    (2, [0.0, 1.0], [0, 1])
    >>> p.remove([True, False])
    >>> p.n, p.x.tolist(), p.ident.tolist()
    (1, [1.0], [1])
    """

    def __init__(self, capacity=1024):
        self._capacity = max(int(capacity), 1)
        self._n = 0
        self._next_ident = 0
        self._data = {}
        for name in FLOAT_FIELDS:
            self._data[name] = np.zeros(self._capacity)
        for name in BOOL_FIELDS:
            self._data[name] = np.zeros(self._capacity, dtype=bool)
        self._data["ident"] = np.zeros(self._capacity, dtype=np.int64)

    @property
    def n(self):
        """Number of live particles."""
        return self._n

    def __getattr__(self, name):
        data = self.__dict__.get("_data")
        if data is not None and name in data:
            return data[name][: self._n]
        raise AttributeError(name)

    @property
    def nbytes(self):
        """Bytes held per allocated particle slot, all fields."""
        return sum(a.itemsize for a in self._data.values())

    def _reserve(self, n_total):
        if n_total <= self._capacity:
            return
        capacity = max(n_total, 2 * self._capacity)
        for name, old in self._data.items():
            new = np.zeros(capacity, dtype=old.dtype)
            new[: self._n] = old[: self._n]
            self._data[name] = new
        self._capacity = capacity

    def append(self, x, y, z, density, temperature, vx=0.0, vy=0.0, vz=0.0):
        """Add particles; scalars broadcast over the new ones."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        k = x.shape[0]
        if k == 0:
            return
        self._reserve(self._n + k)
        sl = slice(self._n, self._n + k)
        values = dict(x=x, y=y, z=z, vx=vx, vy=vy, vz=vz, density=density,
                      temperature=temperature, strain_rate=0.0, pressure=0.0,
                      surface_heat=0.0)
        for name, value in values.items():
            self._data[name][sl] = value
        self._data["is_surface"][sl] = False
        self._data["is_solid"][sl] = False
        self._data["ident"][sl] = np.arange(self._next_ident, self._next_ident + k)
        self._next_ident += k
        self._n += k

    def remove(self, mask):
        """Drop the particles where ``mask`` is true, keeping the order."""
        mask = np.asarray(mask, dtype=bool)
        keep = ~mask
        n_keep = int(keep.sum())
        for arr in self._data.values():
            arr[:n_keep] = arr[: self._n][keep]
        self._n = n_keep

    def reorder(self, order):
        """Permute the live particles: new position ``k`` takes old ``order[k]``."""
        for arr in self._data.values():
            arr[: self._n] = arr[: self._n][order]

    def state(self):
        """A dict copy of the live particle arrays (for checkpoints, tests)."""
        return {name: arr[: self._n].copy() for name, arr in self._data.items()}

    def update_hash(self, digest):
        """Feed the live particles' bytes, and their count, to ``digest``
        (a :mod:`hashlib` object)."""
        digest.update(np.int64(self._n).tobytes())
        for arr in self._data.values():
            digest.update(arr[: self._n])

    def checkpoint(self):
        """Everything needed to restore these particles exactly."""
        return {"arrays": self.state(), "next_ident": self._next_ident}

    @classmethod
    def from_checkpoint(cls, saved):
        """Particles restored from :meth:`checkpoint`."""
        arrays = saved["arrays"]
        n = arrays["x"].shape[0]
        new = cls(capacity=max(n, 1024))
        for name, values in arrays.items():
            new._data[name][:n] = values
        new._n = n
        new._next_ident = int(saved["next_ident"])
        return new
