"""The lava skin of seed section 4 (landlab_lava.visual)."""

import math
import os

import numpy as np
import pytest
import xarray as xr

from landlab_lava import cli
from landlab_lava.visual import noise
from landlab_lava.visual.field import ISO_LEVEL, colour_field, surface_samples
from landlab_lava.visual.raster import rasterise, rasterise_reference
from landlab_lava.visual.render import (TAG_LAVA, TAG_TERRAIN, TerrainMesh, default_camera,
                                        project, render_frame)
from landlab_lava.visual.skin import build_skin, evaluate_skin, skin_mesh
from tiny_scene import tiny_cone_scene  # tests/tiny_scene.py

SPACING = 1.0


def _blob(radius=5.0, layers=2, tilt=(0.05, -0.08), seed=0, spacing=SPACING):
    """A jittered lattice disk of lava, ``layers`` deep, on a tilted plane."""
    rng = np.random.default_rng(seed)
    g = np.arange(-radius, radius + 1e-9, spacing)
    x, y = np.meshgrid(g, g, indexing="ij")
    inside = np.hypot(x, y) <= radius
    x, y = x[inside], y[inside]
    ground = tilt[0] * x + tilt[1] * y
    pts, surface = [], []
    for layer in range(layers):
        pts.append(np.stack([x, y, ground + (layer + 0.5) * spacing], 1))
        surface.append((layer == layers - 1) | (np.hypot(x, y) > radius - spacing))
    pts = np.concatenate(pts)
    pts += rng.uniform(-0.08, 0.08, pts.shape) * spacing
    surface = np.concatenate(surface)
    r = np.hypot(pts[:, 0], pts[:, 1]) / radius
    temperature = 1200.0 - 320.0 * r  # hot core, crust below 900 degC at the edge
    ident = rng.permutation(pts.shape[0]) + 100
    return pts, surface, temperature, ident


# ------------------------------------------------------------------- noise
def test_noise_kernel_matches_the_numpy_reference():
    rng = np.random.default_rng(1)
    uv = rng.uniform(-20.0, 20.0, (500, 2))
    for seed in (0, 12345, -7):
        np.testing.assert_allclose(noise.plane_noise(uv, seed),
                                   noise.plane_noise_reference(uv, seed), rtol=0, atol=1e-13)
    values = noise.plane_noise(uv, 3)[:, 0]
    assert values.std() > 0.2  # a noise, not a constant
    assert not np.allclose(values, noise.plane_noise(uv, 4)[:, 0])  # the seed matters


def test_noise_gradient_is_the_derivative_of_the_value():
    rng = np.random.default_rng(2)
    uv = rng.uniform(-5.0, 5.0, (200, 2))
    eps = 1e-6
    for func in (lambda p: noise.plane_noise(p, 9), lambda p: noise.fractal_noise(p, 9, 4)):
        grad = func(uv)[:, 1:]
        for axis in range(2):
            step = np.zeros(2)
            step[axis] = eps
            fd = (func(uv + step)[:, 0] - func(uv - step)[:, 0]) / (2 * eps)
            np.testing.assert_allclose(grad[:, axis], fd, atol=1e-5)


def test_noise_is_continuous_with_its_slope_across_the_grid_triangles():
    """Across every kind of border of the triangle grid, value and gradient agree."""
    rng = np.random.default_rng(3)
    sqrt3_2 = math.sqrt(3.0) / 2.0
    node = lambda i, j: np.array([i + 0.5 * j, j * sqrt3_2])  # noqa: E731
    eps = 1e-7
    checked = 0
    for _ in range(60):
        i, j = rng.integers(-30, 30, 2)
        for di, dj in ((1, 0), (0, 1), (-1, 1)):  # the three edge directions
            a, b = node(i, j), node(i + di, j + dj)
            edge = b - a
            normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            p = a + rng.uniform(0.05, 0.95) * edge
            sides = noise.plane_noise(np.stack([p + eps * normal, p - eps * normal]), 11)
            # Each side is computed from a different triangle's three planes.
            assert abs(sides[0, 0] - sides[1, 0]) < 1e-5
            np.testing.assert_allclose(sides[0, 1:], sides[1, 1:], atol=1e-5)
            checked += 1
    assert checked == 180
    # The weights do reach the borders: the noise is not zero along them.
    on_edges = noise.plane_noise(rng.uniform(-9, 9, (300, 2)) * [1, 0], 11)[:, 0]
    assert np.abs(on_edges).max() > 0.3


@pytest.mark.parametrize("gain", [0.5, 0.7])
def test_fractal_octaves_add_as_documented(gain):
    """F_n(u) = F_{n-1}(u) + gain**(n-1) N_{s_(n-1)}(2**(n-1) u)."""
    rng = np.random.default_rng(4)
    uv = rng.uniform(-3.0, 3.0, (300, 2))
    seed = 77
    previous = np.zeros((uv.shape[0], 3))
    for n in range(1, 5):
        total = noise.fractal_noise(uv, seed, octaves=n, gain=gain)
        octave = noise.plane_noise(2.0 ** (n - 1) * uv, noise.octave_seed(seed, n - 1))
        expected = previous.copy()
        expected[:, 0] += gain ** (n - 1) * octave[:, 0]
        expected[:, 1:] += gain ** (n - 1) * 2.0 ** (n - 1) * octave[:, 1:]
        np.testing.assert_allclose(total, expected, atol=1e-12)
        previous = total
    with pytest.raises(ValueError, match="octaves"):
        noise.fractal_noise(uv, seed, octaves=0)


# -------------------------------------------------------------- rasteriser
def test_rasteriser_matches_the_numpy_reference():
    rng = np.random.default_rng(5)
    width, height = 41, 29
    n = 30
    screen = np.column_stack([rng.uniform(-5, width + 5, n), rng.uniform(-5, height + 5, n),
                              rng.uniform(0.1, 1.0, n)])
    screen[7, 2] = 0.0  # behind the camera: its triangles are skipped
    colours = rng.uniform(0, 1, (n, 3))
    triangles = rng.integers(0, n, (25, 3)).astype(np.int64)
    image = np.zeros((height, width, 3))
    depth = np.zeros((height, width))
    tags = np.full((height, width), -1, dtype=np.int64)
    drawn = rasterise(screen, colours, triangles, np.arange(25, dtype=np.int64), image, depth,
                      tags)
    ref_image, ref_depth = rasterise_reference(screen, colours, triangles, width, height)
    np.testing.assert_allclose(depth, ref_depth, atol=1e-12)
    np.testing.assert_allclose(image, ref_image, atol=1e-12)
    assert 0 < drawn <= 25 and (depth > 0).mean() > 0.3
    assert ((tags >= 0) == (depth > 0)).all()


def test_rasteriser_keeps_the_nearest_triangle_whatever_the_order():
    screen = np.array([[0, 0, 0.5], [20, 0, 0.5], [0, 20, 0.5],  # far (1/d small)
                       [0, 0, 1.0], [20, 0, 1.0], [0, 20, 1.0]], dtype=float)
    colours = np.repeat([[1.0, 0, 0], [0, 0, 1.0]], 3, axis=0)
    for order in ([0, 1], [1, 0]):
        triangles = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int64)[order]
        image = np.zeros((10, 10, 3))
        tags = np.zeros((10, 10), dtype=np.int64)
        rasterise(screen, colours, triangles, np.array([1, 2], dtype=np.int64)[order], image,
                  np.zeros((10, 10)), tags)
        assert (tags[:5, :5] == 2).all() and np.allclose(image[:5, :5], [0, 0, 1])


# ---------------------------------------------------------- surface samples
def test_sample_points_lie_on_the_iso_surface():
    pts, surface, _, _ = _blob(layers=3)
    samples, found = surface_samples(pts, pts[surface], SPACING)
    assert found.mean() > 0.95
    phi = colour_field(samples[found], pts, SPACING)[:, 0]
    np.testing.assert_allclose(phi, ISO_LEVEL, atol=1e-6)
    top = surface & (np.hypot(pts[:, 0], pts[:, 1]) < 3.0)
    above = samples[top[surface] & found, 2] - pts[top & surface][found[top[surface]], 2]
    assert (above > 0).all() and (above < 1.5 * SPACING).all()  # outward, near the particle


# ------------------------------------------------------------------- skin
def _side_slope(skin, p, normal, region, eps):
    """One-sided slope of z along ``normal`` from the side of ``region``."""
    z = evaluate_skin(skin, np.stack([p, p + eps * normal]), [region, region])[:, 0]
    return (z[1] - z[0]) / eps


def test_skin_height_and_normal_are_continuous_across_every_shared_edge():
    pts, surface, temperature, ident = _blob()
    skin = build_skin(pts, surface, temperature, ident, SPACING)
    assert skin.n_regions > 60 and skin.fans.shape[0] > 4 * skin.n_regions
    scale = skin.height.max()  # the clinker height
    shared = skin.shared_edges()
    assert len(shared) > 1.2 * skin.fans.shape[0]
    apex = lambda t: (skin.centres[skin.fans[t, 0], :2]  # noqa: E731
                      + skin.vertices[skin.fans[t, 1]] + skin.vertices[skin.fans[t, 2]]) / 3
    eps = 1e-6 * SPACING
    worst_z = worst_n = worst_slope = 0.0
    borders = 0
    for p, q, t1, t2 in shared:
        r1, r2 = skin.fans[t1, 0], skin.fans[t2, 0]
        borders += r1 != r2
        along = np.linspace(0.1, 0.9, 5)[:, None] * (q - p) + p
        n = np.array([-(q - p)[1], (q - p)[0]])
        n /= np.linalg.norm(n)
        if np.dot(apex(t1) - p, n) < 0:
            n = -n  # n points into triangle t1
        one = evaluate_skin(skin, along, np.full(5, r1))
        two = evaluate_skin(skin, along, np.full(5, r2))
        worst_z = max(worst_z, np.abs(one[:, 0] - two[:, 0]).max())
        worst_n = max(worst_n, np.abs(one[:, 1:3] - two[:, 1:3]).max())
        for x in along[1::2]:
            # The slope across the edge seen from inside each triangle.
            slope_1 = _side_slope(skin, x, n, r1, eps)
            slope_2 = -_side_slope(skin, x, -n, r2, eps)
            worst_slope = max(worst_slope, abs(slope_1 - slope_2))
    assert borders > 1.5 * skin.n_regions  # region borders, not only a fan's inner edges
    assert worst_z <= 1e-9 * scale
    assert worst_n <= 1e-9
    assert worst_slope <= 1e-3 * scale / SPACING
    # The texture is not flat: the clinkers stand up to most of their height.
    centres = evaluate_skin(skin, skin.centres[:, :2], np.arange(skin.n_regions))
    assert (centres[:, 3] == 1.0).all()
    assert np.median(centres[:, 5] / skin.height) > 0.5


def test_clinker_is_high_at_the_centre_and_vanishes_at_the_border():
    pts, surface, temperature, ident = _blob()
    skin = build_skin(pts, surface, temperature, ident, SPACING)
    fans = skin.fans
    centre = skin.centres[fans[:, 0], :2]
    corner = skin.vertices[fans[:, 1]]
    border = 0.5 * (corner + skin.vertices[fans[:, 2]])
    at_centre = evaluate_skin(skin, centre, fans[:, 0])
    at_border = evaluate_skin(skin, border, fans[:, 0])
    assert (at_centre[:, 3] == 1.0).all() and (at_border[:, 3] < 1e-12).all()
    assert (np.abs(at_border[:, 5]) < 1e-12 * skin.height.max()).all()
    # Cold crust is blockier and taller than hot lava.
    hot, cold = np.argmax(skin.temperature), np.argmin(skin.temperature)
    assert skin.height[cold] > 2 * skin.height[hot] and skin.sharpness[cold] > skin.sharpness[hot]


def test_thin_triangles_are_merged_conformingly():
    pts, surface, temperature, ident = _blob(seed=8)
    merged = build_skin(pts, surface, temperature, ident, SPACING)
    plain = build_skin(pts, surface, temperature, ident, SPACING, thin_ratio=0.0)

    def apex_angles(skin):
        c = skin.centres[skin.fans[:, 0], :2]
        a = skin.vertices[skin.fans[:, 1]] - c
        b = skin.vertices[skin.fans[:, 2]] - c
        cos = np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1, 1)))

    assert apex_angles(plain).min() < 10.0  # a jittered lattice has thin fan triangles
    assert apex_angles(merged).min() > 15.0
    assert merged.fans.shape[0] < plain.fans.shape[0]
    # Conforming: every inner edge is shared by exactly two triangles.
    assert len(merged.shared_edges()) > 0.9 * 1.5 * merged.fans.shape[0] - 3 * merged.n_regions


def test_texture_moves_with_its_particle():
    """A small rigid translation of the particles moves each region's texture with it."""
    pts, surface, temperature, ident = _blob(seed=9)
    shift = np.array([0.23, -0.17, 0.05]) * SPACING
    before = build_skin(pts, surface, temperature, ident, SPACING)
    after = build_skin(pts + shift, surface, temperature, ident, SPACING)
    assert sorted(before.ident) == sorted(after.ident)
    match = {k: i for i, k in enumerate(after.ident)}
    rng = np.random.default_rng(10)
    fans = before.fans
    w = rng.dirichlet([1, 1, 1], fans.shape[0])
    where = (w[:, :1] * before.centres[fans[:, 0], :2] + w[:, 1:2] * before.vertices[fans[:, 1]]
             + w[:, 2:] * before.vertices[fans[:, 2]])
    region_after = np.array([match[k] for k in before.ident[fans[:, 0]]])
    old = evaluate_skin(before, where, fans[:, 0])
    new = evaluate_skin(after, where + shift[:2], region_after)
    scale = before.height.max()
    np.testing.assert_allclose(new[:, 3:], old[:, 3:], atol=1e-9 * scale)  # profile, noise
    np.testing.assert_allclose(new[:, 0], old[:, 0] + shift[2], atol=1e-9 * scale)
    # Sampled where it was, the moved texture differs: the pattern did move.
    still = evaluate_skin(after, where, region_after)
    assert np.abs(still[:, 5] - old[:, 5]).max() > 0.2 * scale


def test_skin_mesh_and_bad_input():
    pts, surface, temperature, ident = _blob(radius=3.0)
    skin = build_skin(pts, surface, temperature, ident, SPACING)
    vertices, normals, visible, triangles = skin_mesh(skin, subdivisions=3)
    assert triangles.shape == (9 * skin.fans.shape[0], 3)
    assert triangles.max() == vertices.shape[0] - 1 and (normals[:, 2] > 0).all()
    # Cracks show the lava's temperature, clinker tops are crust.
    assert visible.max() <= temperature.max() and visible.min() < temperature.min() - 100
    with pytest.raises(ValueError, match="spacing"):
        build_skin(pts, surface, temperature, ident, -1.0)
    with pytest.raises(ValueError, match="temperature"):
        build_skin(pts, surface, temperature[:-1], ident, SPACING)
    with pytest.raises(ValueError, match="subdivisions"):
        skin_mesh(skin, subdivisions=0)


# ------------------------------------------------------------------ frames
def _demo_like_scene():
    """A tilted valley DEM with a blob of lava on it, and its thickness field."""
    x = np.arange(0.0, 41.0)
    y = np.arange(0.0, 31.0)
    xx, yy = np.meshgrid(x, y)
    z = 0.05 * xx + 0.02 * (yy - 15.0) ** 2 / 3.0
    terrain = TerrainMesh(x, y, z)
    pts, surface, temperature, ident = _blob(radius=6.0, tilt=(0.0, 0.0))
    pts[:, 0] += 20.0
    pts[:, 1] += 15.0
    pts[:, 2] += terrain.height(pts[:, 0], pts[:, 1])
    particles = xr.Dataset(
        {"x": ("particle", pts[:, 0]), "y": ("particle", pts[:, 1]),
         "z": ("particle", pts[:, 2]), "temperature": ("particle", temperature),
         "is_surface": ("particle", surface)}, coords={"particle": ident})
    thickness = np.zeros_like(z)
    np.add.at(thickness, (np.rint(pts[:, 1]).astype(int), np.rint(pts[:, 0]).astype(int)),
              SPACING ** 3)
    return terrain, particles, thickness


def test_rendered_frame_shows_lava_where_there_is_lava_and_terrain_elsewhere():
    terrain, particles, thickness = _demo_like_scene()
    points = np.stack([particles.x.values, particles.y.values], 1)
    camera = default_camera(terrain, points, 320, 180, SPACING)
    frame = render_frame(particles, terrain, camera, SPACING)
    image = frame.image.astype(float) / 255
    assert image.std() > 0.05 and frame.n_skin_triangles > 1000
    lava_pixels = frame.tags == TAG_LAVA
    assert 0.05 < lava_pixels.mean() < 0.8

    lava = thickness > 0
    # Lava nodes with lava all around them, and nodes three cells clear of it.
    ring = np.ones_like(lava)
    far = np.ones_like(lava)
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            shifted = np.roll(np.roll(lava, dy, 0), dx, 1)
            far &= ~shifted
            if max(abs(dx), abs(dy)) <= 1:
                ring &= shifted
    far[[0, -1], :] = far[:, [0, -1]] = False  # the DEM's rim may round to the sky
    xx, yy = np.meshgrid(terrain.x, terrain.y)
    nodes = np.stack([xx.ravel(), yy.ravel(), terrain.z.ravel()], 1)
    screen = project(camera, nodes)
    col, row = np.floor(screen[:, 0]).astype(int), np.floor(screen[:, 1]).astype(int)
    seen = (col >= 0) & (col < 320) & (row >= 0) & (row < 180)
    tag = np.full(nodes.shape[0], -1)
    tag[seen] = frame.tags[row[seen], col[seen]]
    inner, clear = ring.ravel() & seen, far.ravel() & seen
    assert inner.sum() > 30 and clear.sum() > 100
    assert (tag[inner] == TAG_LAVA).mean() > 0.95
    assert (tag[clear] == TAG_TERRAIN).mean() > 0.95
    # Lava colours: red above green above blue; terrain is not.
    rgb = image[lava_pixels]
    assert ((rgb[:, 0] >= rgb[:, 1]) & (rgb[:, 1] >= rgb[:, 2])).mean() > 0.95
    glowing = (rgb[:, 0] > 0.6) & (rgb[:, 2] < 0.3)
    assert 0.02 < glowing.mean() < 0.9  # glowing cracks and dark crust
    ground = image[frame.tags == TAG_TERRAIN]
    assert (ground[:, 1] > ground[:, 0]).mean() > 0.3 or (np.abs(ground[:, 0] - ground[:, 1])
                                                           < 0.1).mean() > 0.9


_TINY_SCENE = tiny_cone_scene(effusion_rate=60.0, duration=1.2, output_interval=0.3,
                              particles="PARTICLES")


def test_render_skin_command_writes_frames_and_a_gif(tmp_path, capsys, monkeypatch):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(_TINY_SCENE.replace("PARTICLES", "true"))
    assert cli.main(["run", "tiny.toml", "--no-progress", "--no-maps"]) == 0
    capsys.readouterr()
    series = tmp_path / "out" / "tiny.nc"
    assert cli.main(["render", "--skin", str(series), "--resolution", "160x90"]) == 0
    report = capsys.readouterr().out.strip().splitlines()
    frames = sorted(os.listdir(tmp_path / "out" / "tiny_skin"))
    assert frames == [f"tiny_skin_{k:04d}.png" for k in range(5)]  # one per slice
    assert f"wrote {tmp_path / 'out' / 'tiny_skin.gif'}" in report
    assert "s per frame" in report[-1] and "triangles" in report[-1]
    with Image.open(tmp_path / "out" / "tiny_skin.gif") as gif:
        # (Pillow folds identical frames into one: the first, lava-free, ones may merge.)
        assert 3 <= gif.n_frames <= 5 and gif.size == (160, 90)
    with Image.open(tmp_path / "out" / "tiny_skin" / frames[-1]) as png:
        rgb = np.asarray(png.convert("RGB"), dtype=float) / 255
    assert rgb.shape == (90, 160, 3) and rgb.std() > 0.03
    glowing = (rgb[..., 0] > 0.6) & (rgb[..., 0] > rgb[..., 1] + 0.25) & (rgb[..., 2] < 0.3)
    assert glowing.sum() > 3  # lava came out and glows


def test_render_skin_bad_input_names_the_parameter(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text(
        _TINY_SCENE.replace("PARTICLES", "false").replace("duration = 1.2", "duration = 0.3"))
    assert cli.main(["run", "tiny.toml", "--no-progress", "--no-maps"]) == 0
    capsys.readouterr()
    series = str(tmp_path / "out" / "tiny.nc")
    assert cli.main(["render", "--skin", series]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--skin" in err and "tiny_particles.nc" in err
    assert "particles = true" in err
    for bad in ("12x9", "wide", "640x0", "1280x720x3"):
        assert cli.main(["render", "--skin", series, "--resolution", bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--resolution" in err
