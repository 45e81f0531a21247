"""The sheet method's step against the explicit diffusion limit.

For three flows the step the method takes (linearly implicit, limited by
the Courant condition of the ground-driven flux, the cooling of the flow's
core and the yield control) is recorded with the explicit limit of the
same step, ``dt_explicit = 1 / (2 M_max (1 / dx^2 + 1 / dy^2))`` with
``M_max`` the largest link mobility (``rho g h^3 / (3 mu)`` for a Newtonian
sheet). Writes ``benchmarks/charts/sheet_step.png`` and ``.csv``.

    python benchmarks/sheet_step.py
"""
import csv
import math
import os

import numpy as np

from landlab_lava import Vent
from landlab_lava.methods.base import TerrainView
from landlab_lava.methods.sheet import SheetControls, SheetMethod
from landlab_lava.rheology import Bingham, Newtonian

RHO, G = 2500.0, 9.81
HERE = os.path.dirname(os.path.abspath(__file__))


def record(sheet, duration):
    rows = []

    def progress(s):
        act = s._act[:s._n_act]
        m = max(float(s._mx[act].max()), float(s._my[act].max()))
        explicit = 1.0 / (2.0 * m * (1.0 / s.dx**2 + 1.0 / s.dy**2)) if m > 0 else math.nan
        rows.append((s.time, s._dt_last, explicit, s._dt_limit))
    sheet.advance(duration, progress=progress)
    return rows


def huppert():
    dx, n = 10.0, 101
    xs = (np.arange(n) - (n - 1) / 2) * dx
    x, y = np.meshgrid(xs, xs)
    st = np.zeros((n, n), dtype=np.uint8)
    st[0, :] = st[-1, :] = st[:, 0] = st[:, -1] = 1
    sheet = SheetMethod(TerrainView(np.zeros((n, n)), st, (dx, dx), (xs[0], xs[0])), [], RHO,
                        Newtonian(1e4), None, G, controls=SheetControls(max_step=1e9))
    sheet.add_cylinder(0.0, 0.0, 100.0, 10.0, 1100.0)
    return record(sheet, 2e6)


def bingham():
    dx, n = 2.0, 81
    xs = (np.arange(n) - (n - 1) / 2) * dx
    st = np.zeros((n, n), dtype=np.uint8)
    st[0, :] = st[-1, :] = st[:, 0] = st[:, -1] = 1
    sheet = SheetMethod(TerrainView(np.zeros((n, n)), st, (dx, dx), (xs[0], xs[0])), [], RHO,
                        Bingham(Newtonian(1e4), 1e3), None, G, controls=SheetControls(max_step=1e9))
    sheet.add_cylinder(0.0, 0.0, 25.0, 5.0, 1100.0)
    return record(sheet, 1e4)


def dem():
    from sheet_speed import jacksboro_50m

    terrain, _ = jacksboro_50m()
    ny, nx = terrain.shape
    z = terrain.elevation
    sub = z[ny // 3: 2 * ny // 3, nx // 3: 2 * nx // 3]
    r, c = np.unravel_index(np.argmax(sub), sub.shape)
    vent = Vent((c + nx // 3) * 50.0, (r + ny // 3) * 50.0, 80.0, 1150.0, radius=50.0)
    sheet = SheetMethod(terrain, [vent], RHO, Newtonian(5e6), None, G)
    return record(sheet, 5 * 86400.0)


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {"Huppert slump, flat, 1e4 Pa s, dx 10 m": huppert(),
            "Bingham slump, tau_y 1e3 Pa, dx 2 m": bingham(),
            "Jacksboro DEM 50 m, 80 m3/s, 5e6 Pa s": dem()}
    os.makedirs(os.path.join(HERE, "charts"), exist_ok=True)
    with open(os.path.join(HERE, "charts", "sheet_step.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "time_s", "dt_s", "dt_explicit_s", "limit"])
        for name, rows in runs.items():
            for row in rows:
                w.writerow([name, *row])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (name, rows) in zip(axes, runs.items()):
        t = np.array([r[0] for r in rows])
        dt = np.array([r[1] for r in rows])
        ex = np.array([r[2] for r in rows])
        ax.loglog(t, dt, label="step taken (implicit)")
        ax.loglog(t, ex, label="explicit diffusion limit")
        ratio = np.nanmedian(dt / ex)
        ax.set_title(f"{name}\n{len(rows)} steps, median ratio {ratio:.3g}", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("step (s)")
        ax.legend(fontsize=8)
        print(f"{name}: {len(rows)} steps, median dt/dt_explicit {ratio:.3g}, "
              f"max {np.nanmax(dt / ex):.3g}, "
              f"explicit steps needed {np.nansum(dt / ex):.4g}")
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, "charts", "sheet_step.png"), dpi=110)


if __name__ == "__main__":
    main()
