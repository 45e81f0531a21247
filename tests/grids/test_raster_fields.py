"""particles_to_nodes keeps the particles' volume exactly, at the raster's
edge, over walls and exits, and for particles off the raster."""
import numpy as np
import pytest

from landlab_lava.grids.raster_fields import NodeRaster, node_fields, particles_to_nodes
from landlab_lava.grids.terrain import EXIT, FLOW, WALL


def _fields(x, y, spacing, kind, dx=1.0, dy=1.0, x0=0.0, y0=0.0):
    out = node_fields(kind.size)
    z = np.ones_like(x)
    particles_to_nodes(x, y, z, np.full(x.shape, 1000.0), np.zeros(x.shape, dtype=bool),
                       spacing, NodeRaster(kind, x0, y0, dx, dy), out)
    return list(out)


@pytest.mark.parametrize("spacing", [0.3, 0.8, 1.0, 2.5])
def test_volume_is_exact_at_the_edges(spacing):
    rng = np.random.default_rng(7)
    ny, nx, dx, dy = 4, 5, 1.0, 1.5
    kind = np.full((ny, nx), FLOW, dtype=np.int8)
    kind[0, 2] = WALL
    kind[:, -1] = EXIT
    # particles over the whole raster and up to two spacings beyond its cells
    x = rng.uniform(-0.5 * dx - 2 * spacing, (nx - 0.5) * dx + 2 * spacing, 400)
    y = rng.uniform(-0.5 * dy - 2 * spacing, (ny - 0.5) * dy + 2 * spacing, 400)
    thickness = _fields(x, y, spacing, kind, dx, dy)[0]
    assert thickness.sum() * dx * dy == pytest.approx(x.size * spacing**3, rel=1e-12)
    assert np.all(thickness >= 0.0)


def test_footprint_beyond_the_edge_goes_to_the_own_node():
    kind = np.full((4, 5), FLOW, dtype=np.int8)
    x = np.array([-0.3, 4.3, 2.0])
    y = np.array([0.2, 3.2, -0.45])
    thickness = _fields(x, y, 0.8, kind)[0]
    # was 1.008 of 1.536 m3: the shares beyond the edge were dropped
    assert thickness.sum() == pytest.approx(3 * 0.8**3, rel=1e-12)
    grid = thickness.reshape(kind.shape)
    # the first particle's footprint [-0.7, 0.1] x [-0.2, 0.6]: node (1, 0)
    # gets its cell's share 0.6 x 0.1; the rest, 0.2 of it beyond the edge,
    # goes to the particle's own node (0, 0)
    assert grid[1, 0] == pytest.approx(0.6 * 0.1 * 0.8, rel=1e-12)
    assert grid[0, 0] == pytest.approx(0.8**3 - 0.6 * 0.1 * 0.8, rel=1e-12)

def test_interior_particle_unchanged():
    kind = np.full((5, 5), FLOW, dtype=np.int8)
    thickness = _fields(np.array([2.0]), np.array([2.0]), 1.0, kind)[0]
    expected = np.zeros(25)
    expected[12] = 1.0
    np.testing.assert_array_equal(thickness, expected)
