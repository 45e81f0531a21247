"""From particles to node fields on a raster.

Each particle is a cube of side ``s``; seen from above it is a square
footprint of side ``s`` centred on the particle. Its volume ``s^3`` is shared
among the node cells its footprint overlaps, in proportion to the overlap
area, so the thickness ``sum over particles of s^3 * overlap / (s^2 dx dy)``
conserves volume exactly and stays smooth when particles are coarser than
the DEM. Shares that would fall on a wall or exit node (which have no cell),
or beyond the raster's edge, go to the particle's own node instead; a
particle whose own node is off the raster counts at the nearest edge node.
So the volume of the thickness field, ``sum(thickness) * dx * dy``, is the
particles' volume ``n * s^3`` to rounding, whatever the particles' positions.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from .terrain import FLOW

#: The node raster: ``kind`` (FLOW/WALL/EXIT per node, ``(ny, nx)``), the
#: coordinates of node 0 and the spacing (m).
NodeRaster = namedtuple("NodeRaster", ["kind", "x0", "y0", "dx", "dy"])
#: The node arrays :func:`particles_to_nodes` fills (flattened row-major).
NodeFields = namedtuple("NodeFields", ["thickness", "solid_thickness", "mean_temperature",
                                       "top_z", "top_temperature"])


def node_fields(n_nodes):
    """Empty :data:`NodeFields` for ``n_nodes`` nodes."""
    return NodeFields(*(np.empty(n_nodes) for _ in NodeFields._fields))


@njit(cache=True)
def particles_to_nodes(x, y, z, temperature, is_solid, spacing, raster, out):
    """Fill the node arrays of ``out`` (a :data:`NodeFields`, flattened
    row-major, shape of ``raster.kind``) from the particles.

    ``thickness`` and ``solid_thickness`` in m; ``mean_temperature`` is the
    volume-weighted mean (NaN without lava); ``top_temperature`` is the
    temperature of the highest particle over the node (NaN without lava).
    """
    kind, x0, y0, dx, dy = raster
    thickness, solid_thickness, mean_temperature, top_z, top_temperature = out
    ny, nx = kind.shape
    thickness[:] = 0.0
    solid_thickness[:] = 0.0
    mean_temperature[:] = 0.0
    top_z[:] = -np.inf
    top_temperature[:] = np.nan
    half = 0.5 * spacing
    depth_per_area = spacing / (dx * dy)  # s^3 / s^2 / (dx dy) per unit overlap
    for i in range(x.shape[0]):
        if not (math.isfinite(x[i]) and math.isfinite(y[i])):
            continue
        # the own node, or the nearest edge node for a particle off the raster
        c_home = min(max(int(math.floor((x[i] - x0) / dx + 0.5)), 0), nx - 1)
        r_home = min(max(int(math.floor((y[i] - y0) / dy + 0.5)), 0), ny - 1)
        home = r_home * nx + c_home
        # every cell the footprint overlaps, those beyond the edge included
        c_lo = int(math.floor((x[i] - half - x0) / dx + 0.5))
        c_hi = int(math.floor((x[i] + half - x0) / dx + 0.5))
        r_lo = int(math.floor((y[i] - half - y0) / dy + 0.5))
        r_hi = int(math.floor((y[i] + half - y0) / dy + 0.5))
        for r in range(r_lo, r_hi + 1):
            oy = (min(y[i] + half, y0 + (r + 0.5) * dy)
                  - max(y[i] - half, y0 + (r - 0.5) * dy))
            if oy <= 0.0:
                continue
            for c in range(c_lo, c_hi + 1):
                ox = (min(x[i] + half, x0 + (c + 0.5) * dx)
                      - max(x[i] - half, x0 + (c - 0.5) * dx))
                if ox <= 0.0:
                    continue
                if 0 <= r < ny and 0 <= c < nx and kind[r, c] == FLOW:
                    node = r * nx + c
                else:
                    node = home
                depth = ox * oy * depth_per_area
                thickness[node] += depth
                if is_solid[i]:
                    solid_thickness[node] += depth
                mean_temperature[node] += depth * temperature[i]
                if z[i] > top_z[node]:
                    top_z[node] = z[i]
                    top_temperature[node] = temperature[i]
    for node in range(thickness.shape[0]):
        if thickness[node] > 0.0:
            mean_temperature[node] /= thickness[node]
        else:
            mean_temperature[node] = np.nan
