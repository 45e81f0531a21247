"""Soak test: a long run, printing memory (RSS) and throughput over time.

The default scenario is the demo volcano (``landlab-lava demo``: VFT basalt
at 1150 degC, 10 m3/s for 90 s from the crater of a 20 m cone, with a
crust, ``method="auto"``) followed for 10 times the demo's duration
(1,800 s instead of 180 s). A line every ``--every`` simulated seconds:
simulated time, wall time, resident memory, particles, steps and
particle-steps per second over the last interval; at the end, the growth of
memory over the second half of the run (a leak shows as a steady slope
once the particle count is steady) and the throughput of the first and
last intervals.

Usage::

    python benchmarks/soak.py                       # 1,800 s, the demo's scene
    python benchmarks/soak.py --factor 2            # 360 s (a shorter check)
    python benchmarks/soak.py --eruption 900        # a vent open 10x longer too
    python benchmarks/soak.py --scenario sheet-month  # (with the sheet method)

Scenarios are the functions in :data:`SCENARIOS`: each returns ``(lava,
duration, label)`` ready to run; the sheet method's month-long run is the
hook :func:`sheet_month`, to fill in when ``method="sheet"`` lands.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def rss_mb():
    """Resident memory of this process now (MB), from /proc (Linux), else
    the peak from getrusage."""
    try:
        with open("/proc/self/statm") as stream:
            pages = int(stream.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def demo_volcano(factor=10.0, eruption=None, spacing=None):
    """The demo's scene (``landlab_lava.cli`` DEMO_* constants), followed for
    ``factor`` times the demo's duration; ``eruption`` (s) keeps the vent
    open longer than the demo's 90 s."""
    from landlab_lava import LavaFlow, Thermal, Vent, cli
    from landlab_lava.rheology import Newtonian
    from landlab_lava.scenes import synthetic_volcano
    from landlab_lava.thermal import Crust

    grid, (vx, vy) = synthetic_volcano(**cli.DEMO_SCENE)
    lava = LavaFlow(
        grid,
        vents=[Vent(x=vx, y=vy, effusion_rate=cli.DEMO_EFFUSION_RATE,
                    temperature=cli.DEMO_TEMPERATURE, radius=cli.DEMO_VENT_RADIUS,
                    stop=cli.DEMO_ERUPTION if eruption is None else eruption)],
        particle_spacing=cli.DEMO_SPACING if spacing is None else spacing,
        density=cli.DEMO_DENSITY, rheology=VFT.basalt(), thermal=Thermal(crust=Crust()),
        method=cli.DEMO_METHOD)
    return lava, factor * cli.DEMO_DURATION, (
        f"demo volcano x{factor:g} ({factor * cli.DEMO_DURATION:g} s, vent open "
        f"{cli.DEMO_ERUPTION if eruption is None else eruption:g} s)")


def sheet_month(factor=None, eruption=None, **_):
    """The sheet method for a simulated month on a real DEM: matplotlib's
    Jacksboro fault DEM resampled to 50 m (``benchmarks/sheet_speed.py``),
    5e6 Pa s lava at 1150 degC with heat transfer (the issue's mapped-flow
    scene; VFT basalt at 72 Pa s is fast and thin there, Courant-bound at
    ~0.1 s steps and outside lubrication's validity), from the highest node
    of the DEM's central third at 80 m3/s for ``eruption`` s (default 30
    days), through ``LavaFlow(method="sheet")``; ``factor`` scales the month."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from landlab import RasterModelGrid
    from sheet_speed import jacksboro_50m

    from landlab_lava import LavaFlow, Vent
    from landlab_lava.rheology import Newtonian

    terrain, _ = jacksboro_50m()
    ny, nx = terrain.shape
    grid = RasterModelGrid((ny, nx), xy_spacing=50.0)
    grid.add_field("topographic__elevation", terrain.elevation.ravel().copy(), at="node")
    z = terrain.elevation
    sub = z[ny // 3: 2 * ny // 3, nx // 3: 2 * nx // 3]
    r, c = np.unravel_index(np.argmax(sub), sub.shape)
    month = 30 * 86400.0 * (1.0 if factor is None else factor / 10.0)
    vent = Vent(x=(c + nx // 3) * 50.0, y=(r + ny // 3) * 50.0, effusion_rate=80.0,
                temperature=1150.0, radius=50.0, stop=month if eruption is None else eruption)
    lava = LavaFlow(grid, vents=[vent], rheology=Newtonian(5e6), method="sheet")
    return lava, month, (f"sheet method, Jacksboro DEM at 50 m ({ny} x {nx} nodes), 80 m3/s "
                         f"of 5e6 Pa s lava with heat for {vent.stop / 86400:.0f} days, "
                         f"{month / 86400:.0f} simulated days")


#: Scenarios by name: functions returning ``(lava, duration, label)``.
SCENARIOS = {"demo-volcano": demo_volcano, "sheet-month": sheet_month}


def soak(lava, duration, every, out=sys.stdout):
    """Run ``lava`` for ``duration`` simulated seconds in calls of ``every``;
    print a line per call; return the rows."""
    rows = []
    start = time.perf_counter()
    steps0, psteps0, wall0 = 0, 0.0, 0.0
    print(f"{'t (s)':>9} {'wall (s)':>9} {'RSS (MB)':>9} {'particles':>9} "
          f"{'steps/s':>9} {'p-steps/s':>10}", file=out, flush=True)
    rows.append((0.0, 0.0, rss_mb(), 0, 0.0, 0.0))
    t = 0.0
    while t < duration - 1e-9:
        chunk = min(every, duration - t)
        lava.run_one_step(chunk)
        t = lava.time
        wall = time.perf_counter() - start
        stats = lava.stats
        steps, psteps = stats["steps"], float(stats.get("particle_steps", 0))
        interval = max(wall - wall0, 1e-9)
        size = stats["n_active"] if stats.get("method") == "sheet" else stats["n_particles"]
        row = (t, wall, rss_mb(), size, (steps - steps0) / interval,
               (psteps - psteps0) / interval)
        rows.append(row)
        steps0, psteps0, wall0 = steps, psteps, wall
        print(f"{row[0]:9.0f} {row[1]:9.1f} {row[2]:9.1f} {row[3]:9d} {row[4]:9.1f} "
              f"{row[5]:10.0f}", file=out, flush=True)
    return rows


def summary(rows, out=sys.stdout):
    half = [r for r in rows if r[0] >= rows[-1][0] / 2]
    first, last = rows[1], rows[-1]
    growth = half[-1][2] - half[0][2]
    span = max(half[-1][0] - half[0][0], 1e-9)
    print(f"RSS {rows[0][2]:.0f} MB at start, {max(r[2] for r in rows):.0f} MB peak, "
          f"{last[2]:.0f} MB at the end; over the second half "
          f"{growth:+.1f} MB ({1000 * growth / span:+.2f} MB per 1000 simulated s) with "
          f"{half[0][3]} -> {half[-1][3]} particles", file=out)
    print(f"throughput {first[4]:.0f} steps/s ({first[5]:.0f} particle-steps/s) in the "
          f"first interval, {last[4]:.0f} steps/s ({last[5]:.0f} particle-steps/s) in the "
          f"last; {last[1]:.0f} s wall for {last[0]:.0f} s simulated", file=out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", choices=sorted(SCENARIOS), default="demo-volcano")
    parser.add_argument("--factor", type=float, default=10.0,
                        help="times the demo's duration (180 s)")
    parser.add_argument("--eruption", type=float, default=None,
                        help="seconds the vent stays open (default: the demo's 90 s)")
    parser.add_argument("--every", type=float, default=30.0,
                        help="simulated seconds between two lines")
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    if args.threads is not None:
        import numba

        numba.set_num_threads(args.threads)
    lava, duration, label = SCENARIOS[args.scenario](factor=args.factor,
                                                     eruption=args.eruption)
    print(f"soak: {label}", flush=True)
    rows = soak(lava, duration, args.every)
    summary(rows)
    stats = lava.stats
    print(f"method {stats['method']}; erupted {stats['erupted_volume']:.1f} m3, lost "
          f"{stats['lost_volume']:.1f} m3, {stats.get('n_solid', 0)} solid particles, "
          f"{stats['n_active']} active (wet nodes for the sheet)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
