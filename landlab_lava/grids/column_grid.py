"""The 2.5D column grid: linear-time neighbour search for thin flows.

After Stora et al. (1999), section 3.1. Lava spreads far sideways but stays
thin, so a full 3D voxel grid over the DEM would be mostly empty. Instead the
horizontal plane is cut into square *columns* of side ``cell_size`` (the
kernel support radius) and each column is cut vertically into a few *layers*
of the same height, starting at the lowest particle in that column. Only the
vertical range the lava occupies above a point is covered, so memory is one
base height and one offset per column plus one offset per layer: the cells
are the layers from the lowest to the highest particle of each column,
about the particle count for lava a few layers thick, whatever the relief.

Each rebuild:

1. the horizontal window is the particles' bounding box, snapped to
   multiples of ``cell_size`` from a fixed anchor (so the window follows the
   lava, not the DEM);
2. a particle's column is ``(floor((x - x0) / s), floor((y - y0) / s))`` and
   its layer ``floor((z - base[column]) / s)``;
3. cells are numbered column by column, layer by layer, and the particles
   are counting-sorted by cell; the solver reorders its arrays in that order
   so that neighbours sit close in memory.

A query point then finds every particle closer than ``cell_size`` in at most
nine contiguous runs of the sorted arrays: for each of the 3 x 3 columns
around it, the layers overlapping ``[z - s, z + s]`` are consecutive cells.
"""
import math

import numpy as np
from numba import njit

#: The most candidate runs a query can return (3 x 3 columns).
MAX_RUNS = 9


@njit(cache=True)
def _build(x, y, z, cell_size, anchor_x, anchor_y):
    n = x.shape[0]
    inv = 1.0 / cell_size
    if n == 0:
        return (anchor_x, anchor_y, 1, 1, np.full(1, np.inf),
                np.zeros(2, dtype=np.int64), np.zeros(1, dtype=np.int64),
                np.zeros(0, dtype=np.int64))
    xmin = x[0]
    xmax = x[0]
    ymin = y[0]
    ymax = y[0]
    for i in range(1, n):
        xmin = min(xmin, x[i])
        xmax = max(xmax, x[i])
        ymin = min(ymin, y[i])
        ymax = max(ymax, y[i])
    x0 = anchor_x + math.floor((xmin - anchor_x) * inv) * cell_size
    y0 = anchor_y + math.floor((ymin - anchor_y) * inv) * cell_size
    ncx = int((xmax - x0) * inv) + 1
    ncy = int((ymax - y0) * inv) + 1
    ncol = ncx * ncy

    column = np.empty(n, dtype=np.int64)
    base = np.full(ncol, np.inf)
    for i in range(n):
        cx = min(int((x[i] - x0) * inv), ncx - 1)
        cy = min(int((y[i] - y0) * inv), ncy - 1)
        c = cy * ncx + cx
        column[i] = c
        if z[i] < base[c]:
            base[c] = z[i]

    layer = np.empty(n, dtype=np.int64)
    n_layers = np.zeros(ncol, dtype=np.int64)
    for i in range(n):
        c = column[i]
        k = int((z[i] - base[c]) * inv)
        layer[i] = k
        if k + 1 > n_layers[c]:
            n_layers[c] = k + 1

    column_start = np.empty(ncol + 1, dtype=np.int64)
    column_start[0] = 0
    for c in range(ncol):
        column_start[c + 1] = column_start[c] + n_layers[c]
    ncell = column_start[ncol]

    count = np.zeros(ncell + 1, dtype=np.int64)
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = column_start[column[i]] + layer[i]
        cell[i] = k
        count[k + 1] += 1
    cell_start = np.empty(ncell + 1, dtype=np.int64)
    cell_start[0] = 0
    for k in range(ncell):
        cell_start[k + 1] = cell_start[k] + count[k + 1]
    fill = cell_start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = cell[i]
        order[fill[k]] = i
        fill[k] += 1
    return x0, y0, ncx, ncy, base, column_start, cell_start, order


@njit(cache=True, inline="always")
def home_column(px, py, x0, y0, cell_size):
    """Column indices ``(cx, cy)`` of a point (may lie outside the window)."""
    inv = 1.0 / cell_size
    return int(math.floor((px - x0) * inv)), int(math.floor((py - y0) * inv))


@njit(cache=True, inline="always")
def column_run(c, pz, cell_size, base, column_start, cell_start):
    """Sorted-index run ``(start, stop)`` of the particles of column ``c`` in
    the layers that overlap ``[pz - cell_size, pz + cell_size]``.

    An empty run has ``stop <= start``.
    """
    n_layers = column_start[c + 1] - column_start[c]
    if n_layers == 0:
        return 0, 0
    inv = 1.0 / cell_size
    k_lo = int(math.floor((pz - cell_size - base[c]) * inv))
    k_hi = int(math.floor((pz + cell_size - base[c]) * inv))
    if k_hi < 0 or k_lo >= n_layers:
        return 0, 0
    k_lo = max(k_lo, 0)
    k_hi = min(k_hi, n_layers - 1)
    return cell_start[column_start[c] + k_lo], cell_start[column_start[c] + k_hi + 1]


@njit(cache=True, inline="always")
def candidate_runs(px, py, pz, x0, y0, cell_size, ncx, ncy, base,
                   column_start, cell_start, run_start, run_stop):
    """Fill ``run_start``/``run_stop`` with the sorted-index runs that hold
    every particle closer than ``cell_size`` to ``(px, py, pz)``.

    Returns the number of runs (at most :data:`MAX_RUNS`). The runs are a
    superset: callers still test the distance. The solver's kernels walk the
    same runs inline (:func:`home_column`, :func:`column_run`).
    """
    cx, cy = home_column(px, py, x0, y0, cell_size)
    n_runs = 0
    for jy in range(max(cy - 1, 0), min(cy + 2, ncy)):
        for jx in range(max(cx - 1, 0), min(cx + 2, ncx)):
            start, stop = column_run(jy * ncx + jx, pz, cell_size, base,
                                     column_start, cell_start)
            if stop > start:
                run_start[n_runs] = start
                run_stop[n_runs] = stop
                n_runs += 1
    return n_runs


@njit(cache=True)
def _neighbour_lists(x, y, z, radius, cell_size, x0, y0, ncx, ncy, base,
                     column_start, cell_start):
    n = x.shape[0]
    r2max = radius * radius
    run_start = np.empty(MAX_RUNS, dtype=np.int64)
    run_stop = np.empty(MAX_RUNS, dtype=np.int64)
    count = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        n_runs = candidate_runs(x[i], y[i], z[i], x0, y0, cell_size, ncx, ncy,
                                base, column_start, cell_start, run_start,
                                run_stop)
        for r in range(n_runs):
            for j in range(run_start[r], run_stop[r]):
                if j == i:
                    continue
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                dz = z[i] - z[j]
                if dx * dx + dy * dy + dz * dz < r2max:
                    count[i + 1] += 1
    for i in range(n):
        count[i + 1] += count[i]
    neighbours = np.empty(count[n], dtype=np.int64)
    for i in range(n):
        n_runs = candidate_runs(x[i], y[i], z[i], x0, y0, cell_size, ncx, ncy,
                                base, column_start, cell_start, run_start,
                                run_stop)
        k = count[i]
        for r in range(n_runs):
            for j in range(run_start[r], run_stop[r]):
                if j == i:
                    continue
                dx = x[i] - x[j]
                dy = y[i] - y[j]
                dz = z[i] - z[j]
                if dx * dx + dy * dy + dz * dz < r2max:
                    neighbours[k] = j
                    k += 1
    return count, neighbours


class ColumnGrid:
    """A 2.5D column grid over the lava's horizontal footprint.

    Parameters
    ----------
    cell_size : float
        The search radius (m): columns are this wide (to one part in 1e9)
        and layers this high. The solver uses the kernel support radius
        ``2 h``.
    anchor : tuple of float, optional
        A fixed point the column boundaries are aligned to (the DEM's lower
        left corner), so that windows of successive rebuilds line up.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.grids.column_grid import ColumnGrid
    >>> x = np.array([0.0, 0.5, 3.5]); y = np.zeros(3); z = np.zeros(3)
    >>> grid = ColumnGrid(cell_size=1.0)
    >>> order = grid.build(x, y, z)
    >>> grid.n_columns, grid.n_cells
    (4, 2)
    >>> offsets, neighbours = grid.neighbour_lists(x[order], y[order], z[order])
    >>> [sorted(order[neighbours[offsets[i]:offsets[i + 1]]].tolist()) for i in range(3)]
    [[1], [0], []]
    """

    def __init__(self, cell_size, anchor=(0.0, 0.0)):
        cell_size = float(cell_size)
        if not (np.isfinite(cell_size) and cell_size > 0.0):
            raise ValueError(f"cell_size must be a finite number > 0 m, got {cell_size!r}")
        self.radius = cell_size
        # Cells a hair wider than the search radius: rounding in
        # floor((x - x0) / s) can then never put two points closer than the
        # radius two columns apart.
        self.cell_size = cell_size * (1.0 + 1e-9)
        self.anchor = (float(anchor[0]), float(anchor[1]))
        self._built = False

    def build(self, x, y, z):
        """Sort particles into columns and layers; return the permutation.

        ``order[k]`` is the index (in the given arrays) of the particle that
        goes to sorted position ``k``. Queries afterwards refer to the arrays
        reordered by ``order``.
        """
        (self.x0, self.y0, self.ncx, self.ncy, self.base, self.column_start,
         self.cell_start, order) = _build(x, y, z, self.cell_size, *self.anchor)
        self._built = True
        return order

    @property
    def n_columns(self):
        """Number of columns in the current window."""
        return self.ncx * self.ncy

    @property
    def n_cells(self):
        """Number of (column, layer) cells: in each column, the layers from its
        lowest to its highest particle."""
        return int(self.column_start[-1])

    def arrays(self):
        """The tuple the numba kernels take: ``(x0, y0, cell_size, ncx, ncy,
        base, column_start, cell_start)``."""
        return (self.x0, self.y0, self.cell_size, self.ncx, self.ncy,
                self.base, self.column_start, self.cell_start)

    def neighbour_lists(self, x, y, z):
        """Neighbours closer than ``cell_size`` of every particle, as CSR.

        ``x, y, z`` must be in sorted order (reordered by :meth:`build`).
        Returns ``(offsets, neighbours)``: the neighbours of particle ``i``
        are ``neighbours[offsets[i]:offsets[i + 1]]``, in sorted indices,
        the particle itself excluded.
        """
        if not self._built:
            raise RuntimeError("call build() before neighbour_lists()")
        return _neighbour_lists(x, y, z, self.radius, self.cell_size, self.x0, self.y0,
                                self.ncx, self.ncy, self.base,
                                self.column_start, self.cell_start)
