"""The sheet and the implicit SPH method on a scene both can run: a 1e4 Pa s
flow from a vent (0.5 m3/s for 60 s) down a 10-degree plane. Their fronts,
as the 95 %-volume downslope distance from the vent, agree within 10 %
(measured: 5 % at 60 s, 4 % at 90 s; the outermost lava 3 % and 10 %)."""
import math

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Vent
from landlab_lava.rheology import Newtonian

VENT_X = 8.0


def _plane(dx):
    ny, nx = int(24 / dx) + 1, int(60 / dx) + 1
    grid = RasterModelGrid((ny, nx), xy_spacing=dx)
    grid.add_field("topographic__elevation",
                   math.tan(math.radians(10.0)) * (60.0 - grid.x_of_node), at="node")
    return grid


def _quantile(distance, weight, q=0.95):
    order = np.argsort(distance)
    total = np.cumsum(weight[order])
    return float(distance[order][np.searchsorted(total, q * total[-1])])


def _fronts(method, dx, **kwargs):
    grid = _plane(dx)
    lava = LavaFlow(grid, vents=[Vent(x=VENT_X, y=12.0, effusion_rate=0.5, radius=1.0,
                                      stop=60.0)],
                    rheology=Newtonian(1e4), thermal=False, method=method, **kwargs)
    fronts = []
    for dt in (60.0, 30.0):
        lava.run_one_step(dt)
        if method == "sheet":
            h = grid.at_node["lava__thickness"]
            wet = h > 0.01
            fronts.append(_quantile(grid.x_of_node[wet] - VENT_X, h[wet]))
        else:
            x = lava.particles.x.values - VENT_X
            fronts.append(_quantile(x, np.ones_like(x)))
    return fronts


def test_sheet_and_implicit_agree_on_a_viscous_flow_down_a_plane():
    sheet = _fronts("sheet", 0.5)
    particles = _fronts("implicit", 1.0, particle_spacing=0.25)
    for a, b in zip(sheet, particles):
        assert a > 3.0  # it flowed
        assert a == pytest.approx(b, rel=0.10)
