"""Huppert (1982) axisymmetric viscous spreading at several resolutions.

A cylinder of Newtonian lava (radius 0.5 m, height 0.3 m, nu = 0.5 m2/s)
spreads on a flat plane; the front radius is compared with
``r_N = 0.894 (g V^3 t / (3 nu))^(1/8)`` and the centre height with
``0.531 (3 nu V / (g t))^(1/4)``. Two front estimates are printed: the
outermost particle plus half a spacing, and the 95 % volume radius divided
by its similarity value ``sqrt(1 - 0.05^(3/4))`` (the one the test uses).

    python benchmarks/huppert.py [--spacings 0.075 0.05 0.0375 0.025] [--time 3]
"""
import argparse
import math
import time

import numpy as np
from landlab import RasterModelGrid

from landlab_lava import LavaFlow
from landlab_lava.rheology import Newtonian

G = 9.81


def run(spacing, duration, nu=0.5, rho=2500.0, radius=0.5, height=0.3):
    grid = RasterModelGrid((41, 41), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    lava = LavaFlow(grid, particle_spacing=spacing, density=rho,
                    rheology=Newtonian(nu * rho))
    lava.add_lava(x=2.0, y=2.0, radius=radius, height=height)
    volume = lava.stats["added_volume"]
    start = time.perf_counter()
    lava.run_one_step(duration)
    wall = time.perf_counter() - start
    p = lava.particles
    r = np.hypot(p.x.values - 2.0, p.y.values - 2.0)
    t = lava.time
    r_theory = 0.894 * (G * volume**3 * t / (3 * nu)) ** 0.125
    h_theory = 0.531 * (3 * nu * volume / (G * t)) ** 0.25
    r_front = np.quantile(r, 0.95) / math.sqrt(1.0 - 0.05**0.75)
    r_outer = r.max() + 0.5 * spacing
    h_centre = p.z.values[r < 2 * spacing].max() + 0.5 * spacing
    return dict(spacing=spacing, n=lava.stats["n_particles"],
                steps=lava.stats["steps"], wall=wall,
                front_error=r_front / r_theory - 1.0,
                outer_error=r_outer / r_theory - 1.0,
                height_error=h_centre / h_theory - 1.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacings", type=float, nargs="+",
                        default=[0.075, 0.05, 0.0375, 0.025])
    parser.add_argument("--time", type=float, default=3.0)
    args = parser.parse_args()
    run(0.1, 0.01)  # compile
    print(f"Huppert axisymmetric, t = {args.time} s")
    print(f"{'spacing':>8} {'particles':>9} {'steps':>6} {'wall s':>7} "
          f"{'front95':>8} {'outer':>7} {'h(0)':>7}")
    for s in args.spacings:
        row = run(s, args.time)
        print(f"{s:8.4f} {row['n']:9d} {row['steps']:6d} {row['wall']:7.1f} "
              f"{100 * row['front_error']:+7.1f}% {100 * row['outer_error']:+6.1f}% "
              f"{100 * row['height_error']:+6.1f}%", flush=True)


if __name__ == "__main__":
    main()
