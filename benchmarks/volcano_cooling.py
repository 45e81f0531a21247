"""The seed's scene with cooling: the demo volcano erupting VFT basalt.

Runs a volcano with ``VFT.basalt()`` three times: cooling with a surface
crust (``Thermal(crust=Crust())``), cooling without one (``Thermal()``, the
surface radiates at each particle's mean temperature) and isothermal; and
prints every ``--every`` simulated seconds the run-out (farthest particle
from the vent), the front speed, the largest particle speed, the coolest
surface temperature (the skin's, with a crust), the thickest crust, the
temperature at the vent, the solid fraction and the lava lost through the
DEM edge; then, per run, the run-out, the time the front stopped (the first
report after which it advanced less than a tenth of a particle spacing per
report, losing no lava, if it did), the solid fraction at the end and the steps per second.

``--scene demo`` is the demo volcano of ``landlab-lava demo``
(``landlab_lava.cli`` settings: a 20 m cone of 100 m radius, 0.75 m
particles, 10 m3/s for 90 s, method "auto"); ``--scene small`` is a smaller
cone, the scene of ``tests/test_crust.py`` (0.5 m particles, 3 m3/s for
40 s, method "implicit"); ``--scene old-demo`` is the demo of the first
release (a 31-degree cone, 2 m particles, 100 m3/s for the whole run,
method "wcsph"), whose front no crust of literature strength stops.

    python benchmarks/volcano_cooling.py [--scene demo|small] [--duration S]
        [--every S] [--runs crust,radiation,off]
"""
import argparse
import time

import numpy as np

from landlab_lava import LavaFlow, Thermal, Vent
from landlab_lava.cli import (DEMO_DURATION, DEMO_EFFUSION_RATE, DEMO_ERUPTION,
                              DEMO_METHOD, DEMO_SCENE, DEMO_SPACING, DEMO_TEMPERATURE,
                              DEMO_VENT_RADIUS)
from landlab_lava.rheology import VFT
from landlab_lava.scenes import synthetic_volcano
from landlab_lava import Crust

SCENES = {
    "demo": dict(scene=DEMO_SCENE, spacing=DEMO_SPACING, rate=DEMO_EFFUSION_RATE,
                 radius=DEMO_VENT_RADIUS, stop=DEMO_ERUPTION, method=DEMO_METHOD,
                 duration=DEMO_DURATION, every=10.0),
    "old-demo": dict(scene={"crater_radius": 40.0, "crater_depth": 4.0,
                            "slope_noise": 0.05, "tilt": 0.02},
                     spacing=2.0, rate=100.0, radius=10.0, stop=float("inf"),
                     method="wcsph", duration=240.0, every=20.0),
    "small": dict(scene=dict(shape=(41, 41), spacing=2.0, height=8.0, radius=30.0,
                             crater_radius=4.0, crater_depth=0.5, slope_noise=0.05,
                             tilt=0.02),
                  spacing=0.5, rate=3.0, radius=2.0, stop=40.0, method="implicit",
                  duration=120.0, every=10.0),
}
RUNS = {"crust": lambda: Thermal(crust=Crust()), "radiation": Thermal, "off": lambda: False}


def run(setup, thermal, duration, every, report=True):
    grid, (vx, vy) = synthetic_volcano(**setup["scene"])
    vent = Vent(x=vx, y=vy, effusion_rate=setup["rate"], temperature=DEMO_TEMPERATURE,
                radius=setup["radius"], stop=setup["stop"])
    lava = LavaFlow(grid, vents=[vent], particle_spacing=setup["spacing"],
                    rheology=VFT.basalt(), thermal=thermal, method=setup["method"])
    crust = lava.thermal.crust if lava.thermal is not None else None
    fronts, lost = [], []
    start = time.perf_counter()
    for _ in range(int(round(duration / every))):
        lava.run_one_step(every)
        p = lava.method.particles  # the liquid particles, with their skins
        r = np.hypot(p.x - vx, p.y - vy)
        front = float(r.max()) if r.size else 0.0
        speed = float(np.sqrt(p.vx**2 + p.vy**2 + p.vz**2).max()) if r.size else 0.0
        t = p.temperature
        skin, thick = t, np.zeros(p.n)
        if crust is not None:
            rho = lava.method.rest_density
            skin = crust.skin_temperature(lava.thermal, t, p.surface_heat, rho)
            thick = crust.crust_thickness(lava.thermal, t, p.surface_heat, rho)
        surface = p.is_surface
        near = r < setup["radius"]
        st = lava.stats
        if report:
            print(f"t {lava.time:6.0f} s  run-out {front:6.1f} m  front speed "
                  f"{(front - (fronts[-1] if fronts else 0.0)) / every:6.2f} m/s  max speed "
                  f"{speed:6.3f} m/s  coolest surface "
                  f"{skin[surface].min() if surface.any() else np.nan:7.1f} degC  crust "
                  f"{100 * thick.max() if thick.size else 0.0:5.2f} cm  vent "
                  f"{t[near].max() if near.any() else np.nan:7.1f} degC  solid "
                  f"{st['n_solid'] / max(st['n_particles'], 1):5.1%}  lost "
                  f"{st['lost_volume']:7.1f} m3", flush=True)
        fronts.append(front)
        lost.append(st["lost_volume"])
    wall = time.perf_counter() - start
    stopped = None
    for k in range(len(fronts) - 1):
        # still, and holding all its lava (a front held at the DEM's edge
        # while lava leaves is not a stopped front)
        if (all(abs(b - a) < 0.1 * setup["spacing"] for a, b in zip(fronts[k:], fronts[k + 1:]))
                and lost[-1] == lost[k]):
            stopped = (k + 1) * every
            break
    st = lava.stats
    return dict(run_out=fronts[-1], stopped=stopped, steps_per_s=st["steps"] / wall,
                wall=wall, solid=st["n_solid"] / max(st["n_particles"], 1),
                lost=st["lost_volume"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", choices=sorted(SCENES), default="demo")
    parser.add_argument("--duration", type=float)
    parser.add_argument("--every", type=float)
    parser.add_argument("--runs", default="crust,radiation,off")
    args = parser.parse_args()
    setup = SCENES[args.scene]
    duration = args.duration or setup["duration"]
    every = args.every or setup["every"]
    run(setup, RUNS["crust"](), every, every, report=False)  # compile
    results = {}
    for name in args.runs.split(","):
        print(f"{args.scene} volcano, {name}")
        results[name] = run(setup, RUNS[name](), duration, every)
    for name, res in results.items():
        stop = (f"front stopped by t = {res['stopped']:.0f} s" if res["stopped"] is not None
                else "front did not stop")
        print(f"{name:9s}: run-out {res['run_out']:.1f} m, {stop}, solid at the end "
              f"{res['solid']:.1%}, lost {res['lost']:.0f} m3, {res['steps_per_s']:.0f} "
              f"steps/s ({res['wall']:.0f} s wall)")


if __name__ == "__main__":
    main()
