"""The lava skin, rendered headless (seed section 4, DESIGN section 5).

An optional layer on top of the solver: it reads particle snapshots
(:func:`landlab_lava.io.netcdf.open_particles`) and draws frames and films
of the flow's skin on its terrain, with no display and no GPU.

Modules
-------
field
    The particles' colour field and a sample point on its iso-surface for
    each surface particle.
skin
    Voronoi regions of the samples, fans of triangles, clinkers, noise and
    colour.
noise
    Fractal noise on a grid of equilateral triangles carrying random planes.
raster
    A numba z-buffer triangle rasteriser and a perspective camera.
render
    The scene (terrain, skin, sky), frames, and the film of a run.

Importing :mod:`landlab_lava` does not import this package.
"""

from .field import ISO_LEVEL, colour_field, surface_samples
from .noise import fractal_noise, plane_noise
from .raster import Camera, project, rasterise
from .render import (Frame, TerrainMesh, default_camera, estimate_spacing, render_frame,
                     render_skin_film)
from .skin import Skin, build_skin, evaluate_skin, lava_colour, skin_mesh

__all__ = [
    "ISO_LEVEL",
    "Camera",
    "Frame",
    "Skin",
    "TerrainMesh",
    "build_skin",
    "colour_field",
    "default_camera",
    "estimate_spacing",
    "evaluate_skin",
    "fractal_noise",
    "lava_colour",
    "plane_noise",
    "project",
    "rasterise",
    "render_frame",
    "render_skin_film",
    "skin_mesh",
    "surface_samples",
]
