"""The DEM as the solver sees it: height, normal, walls and exits.

The terrain is a raster of node elevations (row ``r`` at ``y0 + r dy``,
column ``c`` at ``x0 + c dx``, as a Landlab ``RasterModelGrid``), read with
bilinear interpolation. Each node is one of

- ``FLOW``: ground that lava rests on and flows over;
- ``WALL``: a closed node; its cell (the square of side ``dx`` x ``dy``
  around it) is a vertical wall of infinite height. Walls are met at their
  cell faces, half-way between a wall node and its open neighbour;
- ``EXIT``: an open boundary node; lava whose nearest node is an exit leaves
  the domain.

Elevations of wall nodes, and non-finite elevations of exit nodes, are
never used as ground (they may be NODATA): for interpolation they are
replaced by the elevation of the nearest node with a usable one.
"""
import math

import numpy as np
from numba import njit
from scipy import ndimage

FLOW = 0
WALL = 1
EXIT = 2


class Terrain:
    """Raster terrain for the solver.

    Parameters
    ----------
    elevation : ndarray of float, shape (n_rows, n_cols)
        Node elevations (m).
    kind : ndarray of int8, shape (n_rows, n_cols)
        ``FLOW``, ``WALL`` or ``EXIT`` per node.
    spacing : tuple of float
        ``(dy, dx)`` node spacing (m).
    origin : tuple of float
        ``(y0, x0)``: coordinates of node ``(0, 0)`` (m).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.grids.terrain import Terrain, FLOW
    >>> z = np.add.outer(np.zeros(3), [0.0, 1.0, 2.0])
    >>> terrain = Terrain(z, np.full((3, 3), FLOW, dtype=np.int8), (1.0, 1.0), (0.0, 0.0))
    >>> height, nx, ny, nz = terrain.height_and_normal(0.5, 1.0)
    >>> [round(float(v), 6) for v in (height, nx * np.sqrt(2), nz * np.sqrt(2))]
    [0.5, -1.0, 1.0]
    """

    def __init__(self, elevation, kind, spacing, origin):
        elevation = np.asarray(elevation, dtype=float)
        kind = np.asarray(kind, dtype=np.int8)
        if elevation.ndim != 2 or elevation.shape != kind.shape:
            raise ValueError("elevation and kind must be 2D arrays of one shape")
        if min(elevation.shape) < 2:
            raise ValueError("the terrain needs at least 2 x 2 nodes")
        wall = kind == WALL
        if wall.all():
            raise ValueError("every node is closed: there is no ground for lava")
        # walls, and exits without a finite elevation (NODATA at an open
        # edge), take the elevation of the nearest usable node
        unusable = wall | ~np.isfinite(elevation)
        if unusable.all():
            raise ValueError("no open node has a finite elevation")
        ground = elevation.copy()
        if unusable.any():
            nearest = ndimage.distance_transform_edt(
                unusable, return_distances=False, return_indices=True
            )
            ground = elevation[nearest[0], nearest[1]]
        self.ground = np.ascontiguousarray(ground)
        self.kind = np.ascontiguousarray(kind)
        self.dy, self.dx = float(spacing[0]), float(spacing[1])
        self.y0, self.x0 = float(origin[0]), float(origin[1])

    @property
    def shape(self):
        """``(n_rows, n_cols)`` of the node raster."""
        return self.ground.shape

    @property
    def extent(self):
        """``(xmin, xmax, ymin, ymax)`` of the node cells (m)."""
        ny, nx = self.shape
        return (self.x0 - 0.5 * self.dx, self.x0 + (nx - 0.5) * self.dx,
                self.y0 - 0.5 * self.dy, self.y0 + (ny - 0.5) * self.dy)

    def arrays(self):
        """The tuple the numba kernels take."""
        return (self.ground, self.kind, self.x0, self.y0, self.dx, self.dy)

    def height_and_normal(self, x, y):
        """Ground height and unit upward normal at one point."""
        return ground_height_normal(x, y, *self.arrays())

    def heights(self, x, y):
        """Ground heights at arrays of points."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        out = np.empty(x.shape)
        _heights(x.ravel(), y.ravel(), self.ground, self.x0, self.y0, self.dx,
                 self.dy, out.ravel())
        return out

    def node_kind_at(self, x, y):
        """Kind of the nearest node (``EXIT`` outside the raster)."""
        return nearest_node_kind(x, y, self.kind, self.x0, self.y0, self.dx, self.dy)


@njit(cache=True, inline="always")
def ground_height_normal(px, py, ground, kind, x0, y0, dx, dy):
    """Bilinear ground height and unit upward normal at ``(px, py)``.

    Points outside the raster take the value of its edge.
    """
    ny, nx = ground.shape
    fx = (px - x0) / dx
    fy = (py - y0) / dy
    c = min(max(int(math.floor(fx)), 0), nx - 2)
    r = min(max(int(math.floor(fy)), 0), ny - 2)
    tx = min(max(fx - c, 0.0), 1.0)
    ty = min(max(fy - r, 0.0), 1.0)
    z00 = ground[r, c]
    z01 = ground[r, c + 1]
    z10 = ground[r + 1, c]
    z11 = ground[r + 1, c + 1]
    height = ((1.0 - tx) * (1.0 - ty) * z00 + tx * (1.0 - ty) * z01
              + (1.0 - tx) * ty * z10 + tx * ty * z11)
    gx = ((1.0 - ty) * (z01 - z00) + ty * (z11 - z10)) / dx
    gy = ((1.0 - tx) * (z10 - z00) + tx * (z11 - z01)) / dy
    norm = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
    return height, -gx * norm, -gy * norm, norm


@njit(cache=True)
def _heights(x, y, ground, x0, y0, dx, dy, out):
    kind = np.zeros((1, 1), dtype=np.int8)
    for i in range(x.shape[0]):
        out[i] = ground_height_normal(x[i], y[i], ground, kind, x0, y0, dx, dy)[0]


@njit(cache=True, inline="always")
def nearest_node(px, py, x0, y0, dx, dy, ny, nx):
    """Row and column of the node nearest ``(px, py)``; -1 outside."""
    c = int(math.floor((px - x0) / dx + 0.5))
    r = int(math.floor((py - y0) / dy + 0.5))
    if c < 0 or c >= nx or r < 0 or r >= ny:
        return -1, -1
    return r, c


@njit(cache=True)
def nearest_node_kind(px, py, kind, x0, y0, dx, dy):
    """Kind of the node nearest ``(px, py)``; ``EXIT`` outside the raster."""
    ny, nx = kind.shape
    r, c = nearest_node(px, py, x0, y0, dx, dy, ny, nx)
    if r < 0:
        return EXIT
    return kind[r, c]


@njit(cache=True, inline="always")
def wall_distances(px, py, kind, x0, y0, dx, dy, reach):
    """Distances from ``(px, py)`` to the nearest wall face in the four axis
    directions ``(-x, +x, -y, +y)``; ``inf`` where none is within ``reach``.
    """
    ny, nx = kind.shape
    r, c = nearest_node(px, py, x0, y0, dx, dy, ny, nx)
    d_west = np.inf
    d_east = np.inf
    d_south = np.inf
    d_north = np.inf
    if r < 0:
        return d_west, d_east, d_south, d_north
    steps_x = int(reach / dx) + 1
    steps_y = int(reach / dy) + 1
    for k in range(1, steps_x + 1):
        if c - k < 0:
            break
        if kind[r, c - k] == WALL:
            d_west = px - (x0 + (c - k + 0.5) * dx)
            break
    for k in range(1, steps_x + 1):
        if c + k >= nx:
            break
        if kind[r, c + k] == WALL:
            d_east = (x0 + (c + k - 0.5) * dx) - px
            break
    for k in range(1, steps_y + 1):
        if r - k < 0:
            break
        if kind[r - k, c] == WALL:
            d_south = py - (y0 + (r - k + 0.5) * dy)
            break
    for k in range(1, steps_y + 1):
        if r + k >= ny:
            break
        if kind[r + k, c] == WALL:
            d_north = (y0 + (r + k - 0.5) * dy) - py
            break
    return d_west, d_east, d_south, d_north


@njit(cache=True, inline="always")
def wall_face(k, d_west, d_east, d_south, d_north):
    """Face ``k`` (0 to 3) of :func:`wall_distances`'s four: its distance and
    the ``(nx, ny)`` of its unit normal into the lava."""
    if k == 0:
        return d_west, 1.0, 0.0
    if k == 1:
        return d_east, -1.0, 0.0
    if k == 2:
        return d_south, 0.0, 1.0
    return d_north, 0.0, -1.0
