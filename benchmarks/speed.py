"""Speed: a dam break in a closed box, particle-steps per second.

A block of Newtonian lava fills the left third of a walled box (closed
perimeter nodes) and collapses. For each particle count the run is timed
over a fixed number of steps after a warm-up; the median of ``--repeats``
runs is printed with the neighbour count, the bytes of solver state per
particle, and the first-call compile time with a cold and with a warm numba
cache (each in a fresh process).

    python benchmarks/speed.py [--sizes 10000 30000 100000] [--steps 50] [--repeats 3]
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

FIRST_STEP = """
import time
start = time.perf_counter()
from landlab import RasterModelGrid
from landlab_lava import LavaFlow
from landlab_lava.rheology import Newtonian
grid = RasterModelGrid((12, 12), xy_spacing=0.1)
grid.add_zeros("topographic__elevation", at="node")
grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
lava = LavaFlow(grid, particle_spacing=0.05, rheology=Newtonian(100.0))
lava.add_lava(box=((0.05, 0.5), (0.05, 1.05), 0.3))
lava.run_one_step(1e-4)
print(time.perf_counter() - start)
"""


def dam_break(n_particles, spacing=0.05):
    """A collapsing block of about ``n_particles`` in a closed box."""
    from landlab import RasterModelGrid

    from landlab_lava import LavaFlow
    from landlab_lava.rheology import Newtonian

    height = 16 * spacing
    area = n_particles / (height / spacing) * spacing**2
    width = np.sqrt(area / 2.0)  # block: width x (2 width) x height
    node = 2 * spacing
    nx = int(np.ceil(3 * width / node)) + 2
    ny = int(np.ceil(2 * width / node)) + 2
    grid = RasterModelGrid((ny, nx), xy_spacing=node)
    grid.add_zeros("topographic__elevation", at="node")
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    lava = LavaFlow(grid, particle_spacing=spacing, rheology=Newtonian(100.0), thermal=False)
    x0, y0 = 0.5 * node, 0.5 * node
    lava.add_lava(box=((x0, x0 + width), (y0, y0 + (ny - 2) * node), height))
    return lava


def neighbour_count(lava):
    solver = lava._solver
    p = solver.particles
    order = solver.column_grid.build(p.x, p.y, p.z)
    p.reorder(order)
    offsets, _ = solver.column_grid.neighbour_lists(p.x, p.y, p.z)
    return float(np.mean(np.diff(offsets)))


def time_run(n, steps):
    lava = dam_break(n)
    solver = lava._solver
    for _ in range(5):
        solver.step(1.0)
    start = time.perf_counter()
    for _ in range(steps):
        solver.step(1.0)
    wall = time.perf_counter() - start
    return lava, solver.particles.n * steps / wall


def first_call(cache_dir=None):
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", FIRST_STEP], env=env, check=True,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10000, 30000, 100000])
    parser.add_argument("--steps", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-compile", action="store_true",
                        help="skip the first-call compile timings")
    args = parser.parse_args()
    if not args.no_compile:
        with tempfile.TemporaryDirectory() as cold:
            print(f"first step, cold numba cache: {first_call(cold):.1f} s")
        first_call()  # fill the default cache
        print(f"first step, warm numba cache: {first_call():.1f} s")
    print(f"{'particles':>10} {'neighbours':>10} {'bytes/particle':>14} "
          f"{'particle-steps/s':>17} {'runs':>30}")
    for n in args.sizes:
        rates = []
        for _ in range(args.repeats):
            lava, rate = time_run(n, args.steps)
            rates.append(rate)
        solver = lava._solver
        state_bytes = solver.particles.nbytes + 8 * 9  # + per-step scratch arrays
        print(f"{solver.particles.n:10d} {neighbour_count(lava):10.1f} {state_bytes:14d} "
              f"{statistics.median(rates):17.3e} "
              f"{' '.join(f'{r:.2e}' for r in rates):>30}", flush=True)


if __name__ == "__main__":
    main()
