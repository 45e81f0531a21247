"""Tests of landlab_lava.scenes (and the hillshade of its DEMs)."""

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava.io.maps import hillshade
from landlab_lava.scenes import flat_plane, synthetic_volcano


def _z(grid):
    return grid.at_node["topographic__elevation"].reshape(grid.shape)


def test_volcano_defaults_shape_and_vent():
    grid, (vx, vy) = synthetic_volcano()
    assert isinstance(grid, RasterModelGrid)
    assert grid.shape == (121, 121)
    assert grid.dx == 10.0
    assert (vx, vy) == pytest.approx((600.0, 600.0))
    assert np.all(np.isfinite(grid.at_node["topographic__elevation"]))


def test_volcano_peak_near_centre_and_crater_below_rim():
    grid, (vx, vy) = synthetic_volcano(crater_radius=60.0, crater_depth=20.0)
    z = grid.at_node["topographic__elevation"]
    peak = np.argmax(z)
    distance = np.hypot(grid.x_of_node[peak] - vx, grid.y_of_node[peak] - vy)
    # The highest point is on the crater's rim, not down the flank.
    assert distance <= 60.0 + grid.dx
    centre = grid.find_nearest_node((vx, vy))
    rim = np.abs(np.hypot(grid.x_of_node - vx, grid.y_of_node - vy) - 60.0) < 0.5 * grid.dx
    assert z[centre] < z[rim].min()
    assert z[rim].mean() - z[centre] == pytest.approx(20.0, abs=2.0)
    # Well above the plain.
    assert z[centre] > 200.0


def test_volcano_base_plain_is_low_and_tilted():
    grid, _ = synthetic_volcano(tilt=0.01)
    z = _z(grid)
    # Corners are outside the cone: only the regional tilt, dipping to -y.
    assert abs(z[0, 0]) < 10.0 and abs(z[-1, -1]) < 10.0
    assert z[0, 0] < z[-1, 0]
    flat, _ = synthetic_volcano(tilt=0.0)
    assert _z(flat)[0, 0] == 0.0 == _z(flat)[-1, 0]


def test_volcano_perimeter_stays_open():
    grid, _ = synthetic_volcano(shape=(11, 13), spacing=50.0)
    assert not np.any(grid.status_at_node[grid.perimeter_nodes] == grid.BC_NODE_IS_CLOSED)


def test_volcano_roughness_is_seeded():
    a, _ = synthetic_volcano(shape=(41, 41), slope_noise=0.05, seed=3)
    b, _ = synthetic_volcano(shape=(41, 41), slope_noise=0.05, seed=3)
    c, _ = synthetic_volcano(shape=(41, 41), slope_noise=0.05, seed=4)
    smooth, _ = synthetic_volcano(shape=(41, 41), slope_noise=0.0)
    za, zb, zc, zs = (g.at_node["topographic__elevation"] for g in (a, b, c, smooth))
    np.testing.assert_array_equal(za, zb)
    assert not np.array_equal(za, zc)
    noise = (za - zs).reshape(a.shape)
    dy, dx = np.gradient(noise, a.dx)
    assert np.sqrt(np.mean(dx**2 + dy**2)) == pytest.approx(0.05, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"shape": (2, 10)}, "shape"),
        ({"shape": (10,)}, "shape"),
        ({"shape": (10.5, 10)}, "shape"),
        ({"spacing": 0.0}, "spacing"),
        ({"spacing": -1.0}, "spacing"),
        ({"spacing": float("nan")}, "spacing"),
        ({"height": -5.0}, "height"),
        ({"radius": 0.0}, "radius"),
        ({"crater_radius": -1.0}, "crater_radius"),
        ({"crater_radius": 600.0}, "crater_radius"),
        ({"crater_depth": -1.0}, "crater_depth"),
        ({"crater_depth": 1000.0}, "crater_depth"),
        ({"slope_noise": -0.1}, "slope_noise"),
        ({"seed": 1.5}, "seed"),
        ({"tilt": -0.01}, "tilt"),
        ({"height": "tall"}, "height"),
    ],
)
def test_volcano_validation_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        synthetic_volcano(**kwargs)


def test_flat_plane():
    grid = flat_plane((7, 9), 2.5)
    assert grid.shape == (7, 9)
    assert grid.dx == 2.5
    np.testing.assert_array_equal(grid.at_node["topographic__elevation"], 0.0)
    assert not np.any(grid.status_at_node[grid.perimeter_nodes] == grid.BC_NODE_IS_CLOSED)
    with pytest.raises(ValueError, match="spacing"):
        flat_plane((7, 9), 0.0)
    with pytest.raises(ValueError, match="shape"):
        flat_plane((1, 9), 1.0)


def test_hillshade_range_and_shape():
    grid, _ = synthetic_volcano(shape=(61, 61), spacing=20.0, slope_noise=0.05)
    shade = hillshade(_z(grid), grid.dx)
    assert shade.shape == grid.shape
    assert np.all(np.isfinite(shade))
    assert shade.min() >= 0.0 and shade.max() <= 1.0
    # Lit from the north-west: the north-west flank is brighter than the south-east.
    n = grid.shape[0]
    assert shade[3 * n // 4, n // 4] > shade[n // 4, 3 * n // 4]


def test_hillshade_flat_and_validation():
    np.testing.assert_allclose(hillshade(np.zeros((4, 5)), 1.0), np.sin(np.deg2rad(45.0)))
    np.testing.assert_allclose(hillshade(np.zeros((4, 5)), (1.0, 2.0), altitude=90.0), 1.0)
    with pytest.raises(ValueError, match="dx"):
        hillshade(np.zeros((4, 5)), 0.0)
    with pytest.raises(ValueError, match="altitude"):
        hillshade(np.zeros((4, 5)), 1.0, altitude=120.0)
    with pytest.raises(ValueError, match="z"):
        hillshade(np.zeros(5), 1.0)


def test_docstring_examples():
    import doctest

    from landlab_lava import scenes
    from landlab_lava.io import maps

    for module in (scenes, maps):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, module.__name__
        assert result.attempted > 0, module.__name__
