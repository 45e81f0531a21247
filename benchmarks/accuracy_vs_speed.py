"""What each method costs for what accuracy: error against wall time.

For each method (``wcsph``, ``implicit``) and particle spacings from coarse
to fine, four cases with references (DESIGN section 6), each with the
method's own default step control:

(a) Huppert (1982) axisymmetric constant volume (nu = 0.5 m2/s, t = 3 s):
    the 95 % volume radius over its similarity value, against
    ``r_N = 0.894 (g V^3 t / (3 nu))^(1/8)``; and the same at 1e4 Pa s
    (nu = 4 m2/s, t = 24 s, the same r / R0), where the explicit viscous
    limit binds (the explicit method only at the coarse spacings: the
    finer ones take it hours);
(b) Poiseuille flow (Morris et al. 1997): lava falling between two walls
    0.2 m apart (nu = 1 m2/s), after five diffusion times, L2 error of the
    velocity profile against the transient series solution;
(c) the Bingham heap (tau_y = 2000 Pa): its rest radius after 1 s against
    ``R = (15 V / (8 pi sqrt(2 tau_y / (rho g))))^(2/5)``;
(d) the radiative cooling of a thin resting slab (5 s), against
    ``T0 (1 + 3 eps sigma T0^3 t / (rho c d))^(-1/3)``.

Writes ``benchmarks/charts/accuracy_vs_speed.png`` (error against wall time,
log-log, one line per method, the Pareto front over both in grey) and
``benchmarks/charts/accuracy_vs_speed.csv``.

    python benchmarks/accuracy_vs_speed.py [--cases huppert poiseuille bingham cooling]
"""
import argparse
import csv
import math
import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
G = 9.81
METHODS = ("wcsph", "implicit")
COLOURS = {"wcsph": "tab:red", "implicit": "tab:blue"}
SPACINGS = {
    "huppert": [0.1, 0.075, 0.05, 0.0375],
    "huppert_viscous": [0.1, 0.075, 0.05, 0.0375],
    "poiseuille": [0.05, 0.025, 0.2 / 12],
    "bingham": [0.2, 0.15, 0.1],
    "cooling": [0.4, 0.2, 0.1],
}
#: Spacings a method skips in a case (too slow to be worth the figure).
SKIP = {("huppert_viscous", "wcsph"): (0.05, 0.0375)}


def _flat(shape, spacing):
    from landlab import RasterModelGrid

    grid = RasterModelGrid(shape, xy_spacing=spacing)
    grid.add_zeros("topographic__elevation", at="node")
    return grid


def _timed(lava, duration):
    start = time.perf_counter()
    lava.run_one_step(duration)
    return time.perf_counter() - start


def huppert(method, spacing, nu=0.5, duration=3.0):
    from landlab_lava import LavaFlow
    from landlab_lava.rheology import Newtonian

    lava = LavaFlow(_flat((41, 41), 0.1), particle_spacing=spacing, density=2500.0,
                    rheology=Newtonian(nu * 2500.0), thermal=False, method=method)
    lava.add_lava(x=2.0, y=2.0, radius=0.5, height=0.3)
    volume = lava.stats["added_volume"]
    wall = _timed(lava, duration)
    p = lava.particles
    r = np.hypot(p.x.values - 2.0, p.y.values - 2.0)
    theory = 0.894 * (G * volume**3 * lava.time / (3 * nu)) ** 0.125
    front = np.quantile(r, 0.95) / math.sqrt(1.0 - 0.05**0.75)
    return abs(front / theory - 1.0), wall, lava


def huppert_viscous(method, spacing):
    return huppert(method, spacing, nu=4.0, duration=24.0)


def poiseuille(method, spacing, nu=1.0, length=0.2, layers=12):
    from landlab_lava import LavaFlow
    from landlab_lava.rheology import Newtonian
    from landlab_lava.scenes import shaft

    grid, box = shaft()
    lava = LavaFlow(grid, particle_spacing=spacing, density=1000.0,
                    rheology=Newtonian(nu * 1000.0), thermal=False, method=method)
    lava.add_lava(box=(*box, layers * 0.025))
    # the lava now hangs free in the shaft (read at the next run_one_step)
    grid.at_node["topographic__elevation"] -= 100.0
    wall = _timed(lava, 5.0 * (length / 2) ** 2 / nu)
    p = lava.particles
    x, y, z, w = p.x.values - 0.15, p.y.values, p.z.values, -p.vz.values
    middle = (abs(y - 0.65) < 0.3) & (abs(z - np.median(z)) < 0.25 * layers * 0.025)
    column = np.floor(x[middle] / spacing).astype(int)
    keys = np.unique(column)
    measured = np.array([w[middle][column == k].mean() for k in keys])
    at = np.array([x[middle][column == k].mean() for k in keys])
    odd = 2 * np.arange(40) + 1
    exact = (G / (2 * nu) * at * (length - at)
             - (4 * G * length**2 / (nu * math.pi**3) / odd**3
                * np.sin(np.outer(at, odd) * math.pi / length)
                * np.exp(-nu * (odd * math.pi / length) ** 2 * lava.time)).sum(axis=1))
    return math.sqrt(((measured - exact) ** 2).sum() / (exact**2).sum()), wall, lava


def bingham(method, spacing, tau=2000.0, rho=2500.0):
    from landlab_lava import LavaFlow
    from landlab_lava.rheology import Bingham, Newtonian

    lava = LavaFlow(_flat((49, 49), 0.1), particle_spacing=spacing, density=rho,
                    rheology=Bingham(Newtonian(100.0), tau, regularisation=50.0),
                    thermal=False, method=method)
    lava.add_lava(x=2.4, y=2.4, radius=0.8, height=0.6)
    volume = lava.stats["added_volume"]
    radius = (15 * volume / (8 * math.pi * math.sqrt(2 * tau / (rho * G)))) ** 0.4
    wall = _timed(lava, 1.0)
    p = lava.particles
    r = np.hypot(p.x.values - 2.4, p.y.values - 2.4)
    return abs((r.max() + 0.5 * spacing) / radius - 1.0), wall, lava


def cooling(method, spacing, rho=2500.0, c=10.0, eps=0.95, duration=5.0):
    from landlab_lava import LavaFlow, Thermal
    from landlab_lava.rheology import Newtonian
    from landlab_lava.params.thermal import STEFAN_BOLTZMANN

    kelvin = 273.15
    thermal = Thermal(emissivity=eps, convection_coefficient=0.0, heat_capacity=c,
                      air_temperature=-kelvin, ground_conductivity=0.0, solidus=-200.0)
    side = 2.4
    nodes = int(round(side / 0.1)) + 1
    lava = LavaFlow(_flat((nodes + 9, nodes + 9), 0.1), particle_spacing=spacing,
                    density=rho, rheology=Newtonian(1e5), thermal=thermal, method=method)
    lava.add_lava(box=((0.4, 0.4 + side), (0.4, 0.4 + side), spacing), temperature=1200.0)
    wall = _timed(lava, duration)
    t0 = 1200.0 + kelvin
    expected = t0 * (1.0 + 3 * eps * STEFAN_BOLTZMANN * t0**3 * duration
                     / (rho * c * spacing)) ** (-1 / 3)
    measured = float(lava.particles.temperature.mean()) + kelvin
    return abs(measured - expected) / (t0 - expected), wall, lava


CASES = {"huppert": huppert, "huppert_viscous": huppert_viscous,
         "poiseuille": poiseuille, "bingham": bingham, "cooling": cooling}
TITLES = {"huppert": "(a) Huppert front, 1250 Pa s",
          "huppert_viscous": "(a') Huppert front, 1e4 Pa s",
          "poiseuille": "(b) Poiseuille profile (L2)",
          "bingham": "(c) Bingham heap radius", "cooling": "(d) radiative slab"}


def pareto(points):
    """The points no other point beats in both wall time and error."""
    front = []
    for wall, error in sorted(points):
        if not front or error < front[-1][1]:
            front.append((wall, error))
    return front


def chart(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = [c for c in CASES if any(r["case"] == c for r in rows)]
    columns = min(3, len(cases))
    lines = -(-len(cases) // columns)
    fig, axes = plt.subplots(lines, columns, figsize=(4.2 * columns, 3.6 * lines), dpi=110,
                             squeeze=False)
    for ax in axes.flat[len(cases):]:
        ax.set_visible(False)
    for ax, case in zip(axes.flat, cases):
        points = []
        for method in METHODS:
            mine = [r for r in rows if r["case"] == case and r["method"] == method
                    and r["error"] == r["error"]]
            if not mine:
                continue
            ax.plot([r["wall"] for r in mine], [max(r["error"], 1e-5) for r in mine], "o-",
                    color=COLOURS[method], label=method)
            for r in mine:
                ax.annotate(f"{r['spacing']:.3g}", (r["wall"], max(r["error"], 1e-5)),
                            fontsize=6, xytext=(3, 3), textcoords="offset points")
            points += [(r["wall"], max(r["error"], 1e-5)) for r in mine]
        front = pareto(points)
        ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="0.5",
                lw=3, alpha=0.35, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error")
        ax.set_title(TITLES[case], fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("accuracy against speed (labels: particle spacing, m)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write_table(path, rows):
    """The CSV of the points so far (rewritten after each run)."""
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--out", default=os.path.join(HERE, "charts"))
    parser.add_argument("--keep", action="store_true",
                        help="keep the CSV's rows of the cases not run now")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    from landlab_lava import LavaFlowInstabilityError

    table = os.path.join(args.out, "accuracy_vs_speed.csv")
    kept = []
    if args.keep and os.path.exists(table):
        with open(table) as stream:
            kept = [dict(r, spacing=float(r["spacing"]), particles=int(r["particles"]),
                         steps=int(r["steps"]), wall=float(r["wall"]),
                         error=float(r["error"]))
                    for r in csv.DictReader(stream) if r["case"] not in args.cases]

    for method in METHODS:  # compile outside the figures
        huppert(method, 0.15, duration=0.05)
    rows = []
    print(f"{'case':10s} {'method':8s} {'spacing':>8s} {'particles':>9s} {'steps':>7s} "
          f"{'wall s':>8s} {'error':>9s}")
    for case in args.cases:
        for method in METHODS:
            for spacing in SPACINGS[case]:
                if spacing in SKIP.get((case, method), ()):
                    continue
                try:
                    error, wall, lava = CASES[case](method, spacing)
                    n, steps = lava.stats["n_particles"], lava.stats["steps"]
                except LavaFlowInstabilityError as failure:
                    error, wall, n, steps = math.nan, math.nan, 0, 0
                    print("   unstable:", failure)
                rows.append(dict(case=case, method=method, spacing=spacing, particles=n,
                                 steps=steps, wall=wall, error=error))
                print(f"{case:10s} {method:8s} {spacing:8.4f} {n:9d} {steps:7d} "
                      f"{wall:8.2f} {100 * error:8.2f}%", flush=True)
                write_table(table, kept + rows)
    rows = kept + rows
    rows.sort(key=lambda r: list(CASES).index(r["case"]))
    write_table(table, rows)
    chart(rows, os.path.join(args.out, "accuracy_vs_speed.png"))
    print("wrote", os.path.join(args.out, "accuracy_vs_speed.png"))


if __name__ == "__main__":
    main()
