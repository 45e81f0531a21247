"""Speed of an ensemble on Dask: 1 worker against 2, and the overhead per run.

A 32-run ensemble of the sheet method on the shipped Big Tujunga SRTM DEM
(80 x 80 nodes, 30 m; vents in a fissure zone, peak effusion rate and
viscosity log-uniform, 12 h each, isothermal), as in
``tutorials/06_hazard_map.ipynb``; each configuration into a fresh output
folder (nothing resumed). Prints the wall time of the runs (from the first
task submitted to the last result, the cluster's start and warm-up
excluded, which are printed apart), the speed-up of 2 workers over 1, and
the overhead per run: (run wall time x workers - the runs' own solver time)
/ runs. Checks that the maps are the same bit for bit.

    python benchmarks/ensemble_speed.py [--runs 32] [--repeats 1]
"""
import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from landlab_lava.ensemble import MAPS, run_ensemble  # noqa: E402
from landlab_lava.io.dem import sample_geotiff  # noqa: E402

SCENE = """
[dem]
path = "{dem}"
[[vents]]
x = 394300.0
y = 3798550.0
effusion_rate = 20.0
radius = 30.0
[rheology]
law = "newtonian"
viscosity = 1e5
[thermal]
enabled = false
[run]
duration = 43200.0
method = "sheet"
"""
ENSEMBLE = """
base = "scene.toml"
runs = {runs}
seed = 2026
threshold = 0.5
[vary]
vent = {{zone = [[393600.0, 3798500.0], [395000.0, 3798600.0]], width = 200.0}}
effusion_rate = {{curve = [[0.0, 1.0], [7200.0, 1.0], [43200.0, 0.0]], scale = {{loguniform = [5.0, 40.0]}}}}
"rheology.viscosity" = {{loguniform = [1e4, 1e6]}}
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp())
    (folder / "scene.toml").write_text(SCENE.format(dem=sample_geotiff()))
    (folder / "ens.toml").write_text(ENSEMBLE.format(runs=args.runs))
    print(f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; {args.runs} runs")
    results = {}
    for repeat in range(args.repeats):
        for label, kwargs in (("serial", {"serial": True}), ("1 worker", {"workers": 1}),
                              ("2 workers", {"workers": 2})):
            start = time.perf_counter()
            out = folder / f"{label.replace(' ', '_')}_{repeat}"
            result = run_ensemble(folder / "ens.toml", output=out, progress=False, **kwargs)
            total = time.perf_counter() - start
            t = result.timing
            results.setdefault(label, []).append(result)
            warm = ", ".join(f"{v:.2f}" for v in t["warm_up"].values())
            print(f"{label:9s}: runs {t['runs']:.2f} s, total {total:.2f} s (cluster start, "
                  f"warm-up [{warm}] s, reduction and products included), solver "
                  f"{t['run_wall'] / result.n_run:.3f} s per run, overhead "
                  f"{t['per_run_overhead']:.3f} s per run; load {os.getloadavg()[0]:.1f}")
    one = np.median([r.timing["runs"] for r in results["1 worker"]])
    two = np.median([r.timing["runs"] for r in results["2 workers"]])
    print(f"speed-up of 2 workers over 1: {one / two:.2f} (median run times {one:.2f} s, "
          f"{two:.2f} s)")
    reference = results["serial"][0]
    same = all(np.array_equal(r.maps[m], reference.maps[m], equal_nan=True)
               for rs in results.values() for r in rs for m in MAPS)
    print(f"maps bitwise equal across serial, 1 and 2 workers: {same}")


if __name__ == "__main__":
    main()
