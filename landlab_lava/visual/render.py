"""Frames and films of the lava skin on its terrain, drawn headless.

Scene
-----
* The terrain: the DEM (``topographic__elevation`` of the slice) as two
  triangles per grid cell, an earth colour lit by the sun (Lambert shading
  with an ambient term: a hillshade in 3D).
* The lava: the skin of :mod:`landlab_lava.visual.skin`, each fan triangle
  cut into small triangles about :data:`TARGET_PIXELS` pixels across (the
  seed's rule: the small triangles that sample the texture keep the same
  size on screen), coloured by the temperature colour map; incandescent
  lava emits its colour whatever the light, crust is lit like rock.
* The sky: a vertical gradient behind everything.

The sun is at azimuth 315 degrees (north-west), 45 degrees high, as in the
maps' hillshade.

Default view
------------
:func:`default_camera`: a perspective camera (40 degrees vertical field of
view) looking at the centre of the lava's footprint (the plan bounding
box of the particles of the last slice),
from azimuth 200 degrees (south-south-west, so that the north-west sun
lights the relief from the side) and 50 degrees above the horizon (high
enough to see over a cone's near flank into its crater), at the distance
at which a disk around the footprint (its half-diagonal plus six particle
spacings) spans the picture's height.
The camera stays fixed through a film.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np

from .raster import Camera, project, rasterise
from .skin import build_skin, lava_colour, skin_mesh

__all__ = [
    "TAG_SKY",
    "TAG_TERRAIN",
    "TAG_LAVA",
    "TARGET_PIXELS",
    "Frame",
    "TerrainMesh",
    "default_camera",
    "estimate_spacing",
    "render_frame",
    "render_skin_film",
]

#: What a pixel shows (the tag buffer of a frame).
TAG_SKY, TAG_TERRAIN, TAG_LAVA = 0, 1, 2
#: Screen size (pixels) the skin's small triangles aim at.
TARGET_PIXELS = 4.0
#: Fewest and most cuts along a fan triangle's edge: at least three, so that
#: a region has corners inside it to carry its clinker's shape and colour
#: even when it covers only a few pixels.
MIN_SUBDIVISIONS, MAX_SUBDIVISIONS = 3, 8
#: The sun: azimuth (degrees clockwise from north) and altitude (degrees).
SUN = (315.0, 45.0)
#: The default view: azimuth and elevation (degrees) and field of view.
VIEW_AZIMUTH, VIEW_ELEVATION, VIEW_FOV = 200.0, 50.0, 40.0
#: Largest width of the frames in the GIF (pixels; frames are scaled down).
GIF_MAX_WIDTH = 640

_TERRAIN_LOW = np.array([0.42, 0.45, 0.33])   # grassy plain
_TERRAIN_HIGH = np.array([0.55, 0.50, 0.44])  # bare ash and rock
_SKY_TOP = np.array([0.50, 0.64, 0.82])
_SKY_HORIZON = np.array([0.84, 0.86, 0.88])


def _sun_direction():
    azimuth, altitude = np.deg2rad(SUN)
    return np.array([math.cos(altitude) * math.sin(azimuth),
                     math.cos(altitude) * math.cos(azimuth), math.sin(altitude)])


class TerrainMesh:
    """A DEM on a regular grid of nodes.

    Parameters
    ----------
    x, y : array_like of float
        Node coordinates along the columns and rows (m, increasing).
    z : array_like of float, shape (len(y), len(x))
        Elevation (m); NaN where there is no ground (those cells are not
        drawn).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.visual.render import TerrainMesh
    >>> t = TerrainMesh([0.0, 1.0], [0.0, 1.0], [[0.0, 1.0], [2.0, 3.0]])
    >>> float(t.height(np.array([0.5]), np.array([0.5]))[0])
    1.5
    """

    def __init__(self, x, y, z):
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.z = np.asarray(z, dtype=float)
        if self.z.shape != (self.y.size, self.x.size):
            raise ValueError(f"z: expected shape {(self.y.size, self.x.size)}, "
                             f"got {self.z.shape}")
        self._filled = np.where(np.isfinite(self.z), self.z, np.nanmin(self.z)
                                if np.isfinite(self.z).any() else 0.0)

    def height(self, x, y):
        """Bilinear elevation at points (clamped to the grid)."""
        def locate(values, axis):
            k = np.clip(np.searchsorted(axis, values) - 1, 0, max(axis.size - 2, 0))
            span = np.where(axis.size > 1, axis[np.minimum(k + 1, axis.size - 1)] - axis[k], 1.0)
            return k, np.clip((values - axis[k]) / np.where(span > 0, span, 1.0), 0.0, 1.0)

        i, fx = locate(np.asarray(x, dtype=float), self.x)
        j, fy = locate(np.asarray(y, dtype=float), self.y)
        i1 = np.minimum(i + 1, self.x.size - 1)
        j1 = np.minimum(j + 1, self.y.size - 1)
        z = self._filled
        return ((1 - fx) * (1 - fy) * z[j, i] + fx * (1 - fy) * z[j, i1]
                + (1 - fx) * fy * z[j1, i] + fx * fy * z[j1, i1])

    def mesh(self):
        """Vertices, unit normals, colours and triangles of the lit DEM."""
        ny, nx = self.z.shape
        xx, yy = np.meshgrid(self.x, self.y)
        vertices = np.stack([xx.ravel(), yy.ravel(), self._filled.ravel()], axis=1)
        dzdy, dzdx = np.gradient(self._filled, self.y, self.x) if min(nx, ny) > 1 else (
            np.zeros_like(self.z), np.zeros_like(self.z))
        normals = np.stack([-dzdx.ravel(), -dzdy.ravel(), np.ones(nx * ny)], axis=1)
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        lambert = np.clip(normals @ _sun_direction(), 0.0, 1.0)
        finite = self._filled[np.isfinite(self.z)]
        low, high = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
        level = np.clip((vertices[:, 2] - low) / max(high - low, 1e-9), 0.0, 1.0) ** 0.7
        albedo = (1 - level)[:, None] * _TERRAIN_LOW + level[:, None] * _TERRAIN_HIGH
        colours = albedo * (0.28 + 0.85 * lambert)[:, None]
        node = np.arange(nx * ny).reshape(ny, nx)
        a, b = node[:-1, :-1].ravel(), node[:-1, 1:].ravel()
        c, d = node[1:, :-1].ravel(), node[1:, 1:].ravel()
        triangles = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
        ok = np.isfinite(self.z.ravel())
        triangles = triangles[ok[triangles].all(axis=1)]
        return vertices, normals, colours, triangles.astype(np.int64)


def default_camera(terrain, lava_xy=None, width=1280, height=720, spacing=1.0):
    """The documented default view of a flow (see the module).

    Parameters
    ----------
    terrain : TerrainMesh
    lava_xy : array_like of float, shape (n, 2), optional
        Plan positions of the lava (the particles of the last slice): their
        bounding box is framed (the whole DEM if none).
    width, height : int, optional
        Picture size (pixels).
    spacing : float, optional
        Particle spacing (m), a margin around the footprint.

    Returns
    -------
    Camera

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.visual.render import TerrainMesh, default_camera
    >>> t = TerrainMesh(np.arange(11.0), np.arange(11.0), np.zeros((11, 11)))
    >>> cam = default_camera(t, [[2.0, 2.0], [8.0, 8.0]], 64, 36)
    >>> cam.target.tolist(), bool(cam.eye[1] < 5 and cam.eye[2] > 0)
    ([5.0, 5.0, 0.0], True)
    """
    lava_xy = np.zeros((0, 2)) if lava_xy is None else np.asarray(lava_xy, dtype=float)
    lava_xy = lava_xy.reshape(-1, 2)
    if lava_xy.shape[0] == 0:
        xx, yy = np.meshgrid(terrain.x, terrain.y)
        lava_xy = np.stack([xx.ravel(), yy.ravel()], axis=1)
        margin = 0.0
    else:
        margin = 6.0 * spacing
    (x_lo, y_lo), (x_hi, y_hi) = lava_xy.min(axis=0), lava_xy.max(axis=0)
    radius = 0.5 * math.hypot(x_hi - x_lo, y_hi - y_lo) + margin
    radius = max(radius, 1e-6)
    centre = np.array([0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi)])
    ground = float(terrain.height(centre[:1], centre[1:])[0])
    target = np.array([centre[0], centre[1], ground])
    azimuth, elevation = np.deg2rad([VIEW_AZIMUTH, VIEW_ELEVATION])
    half_fov = math.radians(0.5 * VIEW_FOV) * min(1.0, width / height)
    distance = radius / math.tan(half_fov)
    direction = np.array([math.cos(elevation) * math.sin(azimuth),
                          math.cos(elevation) * math.cos(azimuth), math.sin(elevation)])
    return Camera(eye=target + distance * direction, target=target, fov=VIEW_FOV,
                  width=width, height=height, near=1e-3 * distance)


def estimate_spacing(points, thickness=None, cell_area=None):
    """The particle spacing of a snapshot (its files do not store it).

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        All the particles, liquid and solid.
    thickness : ndarray, optional
        ``lava__thickness`` of the same slice: the grid holds ``spacing**3``
        of lava per particle, so ``spacing = (sum(thickness) * cell_area /
        n) ** (1/3)``, exact.
    cell_area : float, optional
        Area of a grid cell (m2), with ``thickness``.

    Returns
    -------
    float
        Without ``thickness``, the median distance to the nearest other
        particle (a lattice's spacing; a little less in compressed lava).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_lava.visual.render import estimate_spacing
    >>> g = np.arange(4.0) * 2.0
    >>> pts = np.stack(np.meshgrid(g, g, g), axis=-1).reshape(-1, 3)
    >>> estimate_spacing(pts), estimate_spacing(pts, np.full(64, 8.0), 1.0)
    (2.0, 2.0)
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if points.shape[0] == 0:
        raise ValueError("points: no particle to estimate the spacing from")
    if thickness is not None and cell_area is not None:
        volume = float(np.nansum(thickness)) * float(cell_area)
        if volume > 0:
            return round(float(np.cbrt(volume / points.shape[0])), 12)
    if points.shape[0] < 2:
        raise ValueError("points: one particle does not give a spacing; pass spacing")
    from scipy.spatial import cKDTree

    distance, _ = cKDTree(points).query(points, k=2)
    return float(np.median(distance[:, 1]))


class Frame:
    """A rendered picture.

    Attributes
    ----------
    image : ndarray of uint8, shape (height, width, 3)
    tags : ndarray of int64, shape (height, width)
        What each pixel shows: :data:`TAG_SKY`, :data:`TAG_TERRAIN`,
        :data:`TAG_LAVA`.
    n_triangles : int
        Triangles sent to the rasteriser (skin and terrain).
    n_skin_triangles : int
        Of which the skin's.
    n_regions : int
        Voronoi regions of the skin (surface samples drawn).
    subdivisions : int
        Cuts along each fan triangle's edge.
    """

    def __init__(self, image, tags, n_triangles, n_skin_triangles, n_regions, subdivisions):
        self.image = image
        self.tags = tags
        self.n_triangles = n_triangles
        self.n_skin_triangles = n_skin_triangles
        self.n_regions = n_regions
        self.subdivisions = subdivisions

    def save(self, path):
        """Write the picture as a PNG."""
        from PIL import Image

        Image.fromarray(self.image).save(path, format="PNG", optimize=False)


def _subdivisions_for(skin, camera):
    """Cuts per fan edge so that the small triangles are about TARGET_PIXELS."""
    if skin.fans.shape[0] == 0:
        return MIN_SUBDIVISIONS
    a = np.concatenate([skin.centres[skin.fans[:, 0], :2], skin.centres[skin.fans[:, 0], 2:]],
                       axis=1)
    b = np.concatenate([skin.vertices[skin.fans[:, 1]], skin.centres[skin.fans[:, 0], 2:]],
                       axis=1)
    sa, sb = project(camera, a), project(camera, b)
    ok = (sa[:, 2] > 0) & (sb[:, 2] > 0)
    if not ok.any():
        return MIN_SUBDIVISIONS
    length = float(np.median(np.hypot(*(sa[ok, :2] - sb[ok, :2]).T)))
    return int(np.clip(round(length / TARGET_PIXELS), MIN_SUBDIVISIONS, MAX_SUBDIVISIONS))


def _sky(height, width):
    rows = np.linspace(0.0, 1.0, height)[:, None] ** 0.8
    sky = (1 - rows) * _SKY_TOP + rows * _SKY_HORIZON
    return np.ascontiguousarray(np.broadcast_to(sky[:, None, :], (height, width, 3)))


def render_frame(particles, terrain, camera, spacing, subdivisions=None):
    """Draw the lava skin of one particle snapshot on its terrain.

    Parameters
    ----------
    particles : xarray.Dataset
        A snapshot in the layout of :attr:`LavaFlow.particles` (from
        :func:`~landlab_lava.io.netcdf.open_particles` with a slice): ``x``,
        ``y``, ``z``, ``temperature``, ``is_surface``, coordinate
        ``particle`` (the identities).
    terrain : TerrainMesh
    camera : Camera
    spacing : float
        Particle spacing (m).
    subdivisions : int, optional
        Cuts along each fan triangle's edge; by default chosen so that the
        small triangles are about :data:`TARGET_PIXELS` pixels across.

    Returns
    -------
    Frame
    """
    missing = [name for name in ("x", "y", "z", "temperature", "is_surface")
               if name not in particles]
    if missing:
        raise ValueError(f"particles: the snapshot lacks {missing}")
    image = _sky(camera.height, camera.width)
    depth = np.zeros((camera.height, camera.width))
    tags = np.zeros((camera.height, camera.width), dtype=np.int64)
    light = _sun_direction()

    vertices, _, colours, triangles = terrain.mesh()
    n_terrain = triangles.shape[0]
    rasterise(project(camera, vertices), np.ascontiguousarray(colours), triangles,
              np.full(n_terrain, TAG_TERRAIN, dtype=np.int64), image, depth, tags)

    n_skin, n_regions, cuts = 0, 0, 0
    if particles.sizes.get("particle", 0):
        points = np.stack([np.asarray(particles[c].values, dtype=float) for c in "xyz"], 1)
        ident = np.asarray(particles["particle"].values, dtype=np.int64)
        skin = build_skin(points, particles["is_surface"].values,
                          particles["temperature"].values, ident, spacing,
                          terrain=terrain.height)
        n_regions = skin.n_regions
        if n_regions:
            cuts = subdivisions or _subdivisions_for(skin, camera)
            vertices, normals, temperature, triangles = skin_mesh(skin, cuts)
            lambert = np.clip(normals @ light, 0.0, 1.0)
            glow = np.clip((temperature - 850.0) / 250.0, 0.0, 1.0)
            lit = glow + (1.0 - glow) * (0.30 + 0.95 * lambert)
            colours = np.clip(lava_colour(temperature) * lit[:, None], 0.0, 1.0)
            n_skin = triangles.shape[0]
            rasterise(project(camera, vertices), colours, triangles,
                      np.full(n_skin, TAG_LAVA, dtype=np.int64), image, depth, tags)
    picture = (np.clip(image, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    return Frame(picture, tags, n_terrain + n_skin, n_skin, n_regions, cuts)


def _series_slice(ds, k):
    x = np.asarray(ds["x"].values, dtype=float)
    y = np.asarray(ds["y"].values, dtype=float)
    z = np.asarray(ds["topographic__elevation"].isel(time=k).values, dtype=float)
    if "status_at_node" in ds:
        closed = np.asarray(ds["status_at_node"].values).reshape(z.shape) == 4
        z = np.where(closed, np.nan, z)
    thickness = (np.asarray(ds["lava__thickness"].isel(time=k).values, dtype=float)
                 if "lava__thickness" in ds else np.zeros_like(z))
    return TerrainMesh(x, y, z), thickness


def render_skin_film(path, width=1280, height=720, fps=5.0, max_frames=100, spacing=None,
                     frames_dir=None, out=None):
    """PNG frames and a GIF (and an MP4 where ffmpeg is found) of a run's skin.

    Parameters
    ----------
    path : str or os.PathLike
        The series file ``<stem>.nc`` written with particle snapshots
        (``<stem>_particles.nc`` beside it).
    width, height : int, optional
        Frame size (pixels).
    fps : float, optional
        Frames per second of the film.
    max_frames : int, optional
        At most this many frames (slices subsampled evenly, the last kept).
    spacing : float, optional
        Particle spacing (m); by default from the last slice
        (:func:`estimate_spacing`).
    frames_dir : path, optional
        Folder of the PNG frames; by default ``<stem>_skin`` beside the file.
    out : callable, optional
        Called with each path written (a progress report).

    Returns
    -------
    dict
        ``frames`` (list of paths), ``gif``, ``mp4`` (None without ffmpeg),
        ``seconds_per_frame`` (median), ``triangles`` and ``regions`` (of
        the last frame).

    Raises
    ------
    FileNotFoundError
        If the series or its particle file is missing.
    ValueError
        If the files hold no slice, or a size is not a positive integer.
    """
    import time as _time

    from PIL import Image

    from ..io.maps import _safe_write
    from ..io.netcdf import open_output, open_particles, sibling_paths

    for name, value in (("width", width), ("height", height), ("max_frames", max_frames)):
        if not (isinstance(value, (int, np.integer)) and value >= 1):
            raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps: expected a number > 0, got {fps!r}")
    path = Path(path)
    particle_path = sibling_paths(path)["particles"]
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {str(path)!r}")
    if not particle_path.is_file():
        raise FileNotFoundError(
            f"no particle snapshots beside {path.name} (expected {particle_path.name}; "
            "write them with [run] particles = true in the scene file, or use "
            "the series of 'landlab-lava demo', demo_series.nc)")
    with open_output(path) as ds:
        n = ds.sizes.get("time", 0)
        if n == 0 or "topographic__elevation" not in ds:
            raise ValueError(f"{path.name} holds no complete slice with topographic__elevation")
        with open_particles(particle_path) as obs:
            n = min(n, int(obs["complete_slices"].values))
        if n == 0:
            raise ValueError(f"{particle_path.name} holds no complete slice")
        slices = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
        cell_area = float(abs((ds["x"].values[1] - ds["x"].values[0])
                              * (ds["y"].values[1] - ds["y"].values[0])))
        last_terrain, last_thickness = _series_slice(ds, n - 1)
        last = open_particles(particle_path, slice=n - 1)
        points = np.stack([np.asarray(last[c].values, dtype=float) for c in "xyz"], 1)
        if spacing is None:
            if points.shape[0] == 0:
                raise ValueError(f"{particle_path.name}: no particle in the last slice")
            spacing = estimate_spacing(points, last_thickness, cell_area)
        camera = default_camera(last_terrain, points[:, :2], width, height, spacing)
        frames_dir = Path(frames_dir) if frames_dir is not None else path.with_name(
            f"{path.stem}_skin")
        frames_dir.mkdir(parents=True, exist_ok=True)
        written, pictures, seconds = [], [], []
        frame = None
        for count, k in enumerate(slices):
            terrain, _ = _series_slice(ds, int(k))
            snapshot = open_particles(particle_path, slice=int(k))
            start = _time.perf_counter()
            frame = render_frame(snapshot, terrain, camera, spacing)
            seconds.append(_time.perf_counter() - start)
            target = frames_dir / f"{path.stem}_skin_{count:04d}.png"
            _safe_write(target, frame.save, suffix=".png")
            written.append(target)
            pictures.append(frame.image)
            if out is not None:
                out(target)
    gif = path.with_name(f"{path.stem}_skin.gif")
    scale = min(1.0, GIF_MAX_WIDTH / width)
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    images = [Image.fromarray(p).resize(size, Image.LANCZOS) if scale < 1 else
              Image.fromarray(p) for p in pictures]

    def save_gif(tmp):
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(round(1000.0 / fps)), loop=0)

    _safe_write(gif, save_gif, suffix=".gif")
    if out is not None:
        out(gif)
    mp4 = None
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is not None:
        mp4 = path.with_name(f"{path.stem}_skin.mp4")
        pattern = str(frames_dir / f"{path.stem}_skin_%04d.png")

        def encode(tmp):
            subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-framerate", f"{fps:g}",
                            "-i", pattern, "-pix_fmt", "yuv420p", "-vf",
                            "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(tmp)], check=True)

        _safe_write(mp4, encode, suffix=".mp4")
        if out is not None:
            out(mp4)
    return {"frames": written, "gif": gif, "mp4": mp4,
            "seconds_per_frame": float(np.median(seconds)),
            "triangles": frame.n_triangles, "skin_triangles": frame.n_skin_triangles,
            "regions": frame.n_regions, "spacing": spacing}
