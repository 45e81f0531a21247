"""SPlisHSPlasH (pip ``pysplishsplash``) on the speed benchmark's dam break.

``python benchmarks/speed.py --peers`` uses this module; it can also be run
alone::

    python benchmarks/peers.py --fix-libs           # repair the wheel (once)
    python benchmarks/peers.py 100000 [--steps 50]  # one timed run

Repairing the wheel
-------------------
The ``pysplishsplash`` wheel bundles ``libGLdispatch``, ``libGLX`` and
``libOpenGL`` in its ``pysplishsplash.libs`` folder; on a system that has its
own copies of these libraries (Debian's ``libgldispatch0``, ``libglx0``,
``libopengl0``) ``import pysplishsplash`` segfaults. :func:`fix_libs` copies
the system's copies, found with ``ldconfig -p``, over those three bundled
files (keeping the bundled names, which the extension module links to). It
needs write access to the site-packages folder; if the system lacks the
libraries, install them first (``apt-get install libopengl0 libglx0
libgldispatch0``). CI never runs this: ``pysplishsplash`` is only in the
optional ``bench`` extra.

The scene
---------
The same work as :func:`speed.dam_break`: a block of ``n`` particles at the
same spacing, ``width x 2 width x 16 spacings``, in a closed box three block
widths long, on WCSPH (``simulationMethod`` 0) with a fixed step, no
viscosity solver of its own beyond the standard one, particle-based (Akinci)
boundaries. SPlisHSPlasH's support radius is fixed at four particle radii,
that is twice the spacing, and its ``FluidBlocks`` are sampled on a cubic
lattice of that spacing, so each particle has about 32 neighbours (self
included); ``speed.py --peers`` runs landlab-lava with the same support
radius over spacing (``h = spacing``) for the comparison. SPlisHSPlasH's
y axis is up. The run goes in a child process: the wheel has its own OpenMP
runtime, and a crash there must not take the benchmark down.
"""
import argparse
import glob
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile

#: SPlisHSPlasH's WCSPH state equation ``p = k ((rho / rho0)^e - 1)``
#: (``STIFFNESS = None``: ours, ``k = rho0 c^2``, ``e = 1``). The cost of a
#: step does not depend on it, but the neighbour count does: with ours its
#: block (its lattice, its kernel sum) rings, 26 -> 32 -> 20 neighbours over
#: 55 steps, so its work per step would drift away from ours; this soft one
#: keeps it near rest at ours (26 -> 27), as landlab-lava's block is.
STIFFNESS = 1000.0
EXPONENT = 1

#: The bundled libraries that clash with the system's, by soname stem.
CLASHING = ("libGLdispatch", "libGLX", "libOpenGL")


def _libs_folder():
    spec = importlib.util.find_spec("pysplishsplash")
    if spec is None or spec.origin is None:
        return None
    return os.path.join(os.path.dirname(spec.origin), "pysplishsplash.libs")


def _system_library(stem):
    """Path of the system's ``stem.so.0`` from ``ldconfig -p``, or None."""
    out = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True).stdout
    found = []
    for line in out.splitlines():
        name, sep, path = line.strip().partition(" => ")
        if sep and name.split(" ")[0] == f"{stem}.so.0":
            found.append((("x86-64" not in name), path.strip()))
    return min(found)[1] if found else None


def importable(timeout=120):
    """Whether ``import pysplishsplash`` works (tried in a child process)."""
    if importlib.util.find_spec("pysplishsplash") is None:
        return False
    result = subprocess.run([sys.executable, "-c", "import pysplishsplash"],
                            capture_output=True, timeout=timeout)
    return result.returncode == 0


def fix_libs(verbose=True):
    """Copy the system's ``libGLdispatch``, ``libGLX`` and ``libOpenGL`` over
    the copies the wheel bundles. Returns the list of files replaced."""
    folder = _libs_folder()
    if folder is None or not os.path.isdir(folder):
        raise RuntimeError("pysplishsplash is not installed (pip install '.[bench]')")
    replaced = []
    for stem in CLASHING:
        bundled = glob.glob(os.path.join(folder, f"{stem}-*.so*"))
        system = _system_library(stem)
        if not bundled:
            continue
        if system is None:
            raise RuntimeError(f"no system {stem}.so.0 (ldconfig -p); install it, e.g. "
                               "apt-get install libopengl0 libglx0 libgldispatch0")
        for target in bundled:
            with open(system, "rb") as a, open(target, "rb") as b:
                if a.read() == b.read():
                    continue
            shutil.copyfile(system, target)
            replaced.append(target)
            if verbose:
                print(f"peers: {os.path.basename(target)} <- {system}", file=sys.stderr)
    return replaced


def ensure_importable():
    """Make ``import pysplishsplash`` work if it can be made to; returns
    whether it works."""
    if importlib.util.find_spec("pysplishsplash") is None:
        return False
    if importable():
        return True
    fix_libs()
    return importable()


def dam_break_scene(lattice, box, spacing=0.05, steps=50, sound_speed=10.0,
                    rest_density=2500.0):
    """The scene dict of the speed benchmark's dam break for SPlisHSPlasH,
    and its fixed step.

    ``lattice`` is ``(nx, ny, nz)``, the particles of landlab-lava's block
    along x, across (y) and up (z); ``box`` its box's inner ``(length,
    width)``. SPlisHSPlasH's y is up. A ``FluidBlocks`` entry puts
    ``round(extent / spacing) - 1`` particles along each axis, at ``start +
    k spacing``, so the block ``[-spacing / 2, (n + 1/2) spacing]`` holds
    the same lattice at the same places, ``(k + 1/2) spacing``. The state
    equation ``p = k (rho / rho0 - 1)`` with ``k = rho0 c^2`` is ours,
    ``P = c^2 (rho - rho0)``; the step is ours at rest, ``0.25 h / c``.
    """
    nx, ny, nz = lattice
    length, depth = box
    radius = 0.5 * spacing
    box_height = 4.0 * nz * spacing
    lo = -0.5 * spacing
    dt = 0.25 * spacing / sound_speed
    stiffness = rest_density * sound_speed**2
    scene = {
        "Configuration": {
            "particleRadius": radius,
            "simulationMethod": 0,
            "timeStepSize": dt,
            "cflMethod": 0,
            "gravitation": [0.0, -9.81, 0.0],
            "WCSPH": {"stiffness": STIFFNESS or stiffness, "exponent": EXPONENT},
            "boundaryHandlingMethod": 2,
            "enableZSort": True,
            "stopAt": (steps + 1.5) * dt,
            "numberOfStepsPerRenderUpdate": 1,
            "enablePartioExport": False,
            "enableVTKExport": False,
        },
        "Materials": [{
            "id": "Fluid",
            "density0": rest_density,
            "viscosityMethod": 1,
            "Standard viscosity": {"viscosity": 0.01},
        }],
        "RigidBodies": [{
            "geometryFile": "__BOX__",
            "translation": [0.5 * length, 0.5 * box_height, 0.5 * depth],
            "rotationAxis": [1, 0, 0],
            "rotationAngle": 0,
            "scale": [length, box_height, depth],
            "color": [0.1, 0.4, 0.6, 1.0],
            "isDynamic": False,
            "isWall": True,
            "mapInvert": True,
            "mapThickness": 0.0,
            "mapResolution": [40, 20, 20],
        }],
        "FluidBlocks": [{
            "denseMode": 0,
            "start": [lo, lo, lo],
            "end": [lo + (nx + 1) * spacing, lo + (nz + 1) * spacing,
                    lo + (ny + 1) * spacing],
            "translation": [0.0, 0.0, 0.0],
            "scale": [1, 1, 1],
        }],
    }
    return scene, dt


CHILD = r"""
import json, sys, time
import pysplishsplash as sph
scene_file, steps, warmup = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
base = sph.Exec.SimulatorBase()
base.init(["pySPlisHSPlasH", "--no-gui", "--no-cache", "--no-initial-pause",
           "--output-dir", sys.argv[4], scene_file], "pySPlisHSPlasH")
stamps = []
result = {}


def count_neighbours():
    sim = sph.Simulation.getCurrent()
    n = sim.getFluidModel(0).numActiveParticles()
    total = sum(sim.numberOfNeighbors(0, 0, i) for i in range(n))
    return n, total / n


def extent():
    fluid = sph.Simulation.getCurrent().getFluidModel(0)
    import numpy as np
    x = np.array([fluid.getPosition(i) for i in range(fluid.numActiveParticles())])
    return x.min(axis=0).tolist(), x.max(axis=0).tolist()


def on_step():
    stamps.append(time.perf_counter())
    if len(stamps) == 1:
        result["n"], result["neighbours_first"] = count_neighbours()
        stamps[0] = time.perf_counter()
    if len(stamps) == warmup + steps + 1:
        result["n"], result["neighbours_last"] = count_neighbours()


base.setTimeStepCB(on_step)
base.initSimulation()
result["lo"], result["hi"] = extent()
base.runSimulation()  # deferred init, then steps until stopAt
wall = stamps[warmup + steps] - stamps[warmup]
result["rate"] = result["n"] * steps / wall
result["neighbours"] = 0.5 * (result["neighbours_first"] + result["neighbours_last"])
result["steps_run"] = len(stamps)
print(json.dumps(result))
base.cleanup()
"""

UNIT_BOX = """v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 4 3
f 1 3 2
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
"""


def run(lattice, box, steps=50, warmup=5, spacing=0.05, sound_speed=10.0, timeout=1800):
    """Time SPlisHSPlasH's WCSPH on the dam break (see :func:`dam_break_scene`).

    Returns a dict ``{"n", "rate" (particle-steps/s), "neighbours" (fluid
    neighbours per fluid particle, self excluded), "lo", "hi" (the block's
    particle extent, SPlisHSPlasH axes)}``.
    """
    with tempfile.TemporaryDirectory() as tmp:
        scene, _ = dam_break_scene(lattice, box, spacing, steps + warmup + 2, sound_speed)
        box = os.path.join(tmp, "UnitBox.obj")
        with open(box, "w") as f:
            f.write(UNIT_BOX)
        scene["RigidBodies"][0]["geometryFile"] = box
        scene_file = os.path.join(tmp, "dam_break.json")
        with open(scene_file, "w") as f:
            json.dump(scene, f, indent=1)
        script = os.path.join(tmp, "child.py")
        with open(script, "w") as f:
            f.write(CHILD)
        out = subprocess.run([sys.executable, script, scene_file, str(steps), str(warmup),
                              os.path.join(tmp, "out")], capture_output=True, text=True,
                             timeout=timeout, cwd=tmp)
        if out.returncode != 0:
            raise RuntimeError(f"SPlisHSPlasH run failed ({out.returncode}):\n"
                               f"{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
        lines = [l for l in out.stdout.splitlines() if l.startswith("{")]
        if not lines:
            raise RuntimeError(f"SPlisHSPlasH printed no result:\n{out.stdout[-3000:]}")
        return json.loads(lines[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sizes", type=int, nargs="*", default=[],
                        help="particle counts of speed.py's dam break")
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--fix-libs", action="store_true")
    args = parser.parse_args()
    if args.fix_libs:
        print("replaced:", fix_libs() or "nothing")
        print("import works:", importable())
    if args.sizes:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import speed
    for n in args.sizes:
        lava = speed.dam_break(n)
        print(run(speed.lattice_counts(lava), speed.box_size(lava), args.steps,
                  sound_speed=lava.method.sound_speed))


if __name__ == "__main__":
    main()
