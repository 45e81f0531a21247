"""The seed's scene with cooling: the demo volcano erupting VFT basalt.

Runs the demo volcano (``landlab_lava.cli`` demo settings) with
``VFT.basalt()``, once with heat transfer and once isothermal, and prints
every ``--every`` simulated seconds the run-out (farthest particle from the
vent), the front speed, the coolest surface temperature, the temperature at
the vent, the solid fraction and the lava lost through the DEM edge; then
the steps per second of both runs.

    python benchmarks/volcano_cooling.py [--duration 240] [--every 20]
"""
import argparse
import time

import numpy as np

from landlab_lava import LavaFlow, Vent
from landlab_lava.cli import (DEMO_EFFUSION_RATE, DEMO_SCENE, DEMO_SPACING,
                              DEMO_TEMPERATURE, DEMO_VENT_RADIUS)
from landlab_lava.rheology import VFT
from landlab_lava.scenes import synthetic_volcano


def run(thermal, duration, every, report=True):
    grid, (vx, vy) = synthetic_volcano(**DEMO_SCENE)
    vent = Vent(x=vx, y=vy, effusion_rate=DEMO_EFFUSION_RATE,
                temperature=DEMO_TEMPERATURE, radius=DEMO_VENT_RADIUS)
    lava = LavaFlow(grid, vents=[vent], particle_spacing=DEMO_SPACING,
                    rheology=VFT.basalt(), thermal=thermal)
    last_front = 0.0
    start = time.perf_counter()
    for _ in range(int(round(duration / every))):
        lava.run_one_step(every)
        p = lava.particles
        r = np.hypot(p.x.values - vx, p.y.values - vy)
        front = float(r.max()) if r.size else 0.0
        surface = p.is_surface.values & ~p.is_solid.values
        t = p.temperature.values
        near = r < DEMO_VENT_RADIUS
        st = lava.stats
        if report:
            print(f"t {lava.time:6.0f} s  run-out {front:6.0f} m  front speed "
                  f"{(front - last_front) / every:6.2f} m/s  coolest surface "
                  f"{t[surface].min() if surface.any() else np.nan:7.1f} degC  vent "
                  f"{t[near].max() if near.any() else np.nan:7.1f} degC  solid "
                  f"{st['n_solid'] / max(st['n_particles'], 1):5.1%}  lost "
                  f"{st['lost_volume']:7.0f} m3", flush=True)
        last_front = front
    wall = time.perf_counter() - start
    return lava.stats["steps"] / wall, wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=240.0)
    parser.add_argument("--every", type=float, default=20.0)
    args = parser.parse_args()
    run(True, args.every, args.every, report=False)  # compile
    print("cooling on (Thermal() defaults)")
    on, wall_on = run(True, args.duration, args.every)
    print("cooling off")
    off, wall_off = run(False, args.duration, args.every)
    print(f"steps/s: cooling on {on:.0f} ({wall_on:.0f} s), off {off:.0f} "
          f"({wall_off:.0f} s), ratio {on / off:.2f}")


if __name__ == "__main__":
    main()
