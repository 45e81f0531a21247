"""What a coupled step costs: ``run_one_step`` when another component changed
the topography since the last call (the method rebuilds its terrain: ground
with walls filled, emission sites, the energy bound) against one where
nothing changed (one comparison of the elevation and status arrays).

    python benchmarks/coupling_cost.py [--nodes 200 1000] [--repeats 5]

Prints the median wall time of a call of each kind, and their ratio, for a
lava of a few thousand particles on flat DEMs of ``nodes x nodes``.
"""
import argparse
import statistics
import time

import numpy as np
from landlab import RasterModelGrid

from landlab_lava import LavaFlow
from landlab_lava.rheology import Newtonian


def timed_calls(nodes, coupled, calls=10, dt=0.02):
    grid = RasterModelGrid((nodes, nodes), xy_spacing=0.5)
    z = grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=0.1, rheology=Newtonian(1e3), thermal=False,
                    method="implicit")
    lava.add_lava(x=10.0, y=10.0, radius=1.5, height=0.5, temperature=1100.0)
    lava.run_one_step(dt)  # compile, settle
    times = []
    for _ in range(calls):
        if coupled:
            z += 1e-4 * np.sin(grid.x_of_node)  # a change a component would make
        start = time.perf_counter()
        lava.run_one_step(dt)
        times.append(time.perf_counter() - start)
    return statistics.median(times), lava.stats["n_particles"], lava.stats["steps"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="*", default=[200, 1000])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    for nodes in args.nodes:
        plain, coupled = [], []
        for _ in range(args.repeats):  # alternate, so that load falls on both
            plain.append(timed_calls(nodes, False)[0])
            t, n, steps = timed_calls(nodes, True)
            coupled.append(t)
        a, b = statistics.median(plain), statistics.median(coupled)
        print(f"{nodes} x {nodes} nodes, {n} particles: call {a * 1e3:.1f} ms unchanged, "
              f"{b * 1e3:.1f} ms after a change of the DEM: ratio {b / a:.2f}", flush=True)


if __name__ == "__main__":
    main()
