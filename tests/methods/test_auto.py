"""``method="auto"`` among sheet, implicit and wcsph: it says why, takes the
sheet for a kilometre-scale viscous eruption, and not for a dam break or
where a particle size was asked."""
import numpy as np
from landlab import RasterModelGrid

from landlab_lava import LavaFlow, Vent
from landlab_lava.methods.auto import sheet_scale
from landlab_lava.rheology import Newtonian


def _km_scene(**kwargs):
    grid = RasterModelGrid((60, 60), xy_spacing=50.0)
    grid.add_field("topographic__elevation", 0.03 * (3000.0 - grid.x_of_node), at="node")
    vent = Vent(x=500.0, y=1500.0, effusion_rate=80.0, radius=60.0, temperature=1100.0)
    return grid, LavaFlow(grid, vents=[vent], rheology=Newtonian(5e6), thermal=False,
                          method="auto", **kwargs)


def test_auto_takes_the_sheet_for_a_kilometre_scale_eruption():
    grid, lava = _km_scene()
    lava.run_one_step(3600.0)
    assert lava.stats["method"] == "sheet"
    assert "Re*" in lava.stats["method_reason"] and "sheet valid" in lava.stats["method_reason"]
    volume = float((grid.at_node["lava__thickness"] * grid.dx * grid.dy).sum())
    assert volume == lava.stats["erupted_volume"] - lava.stats["lost_volume"]


def test_auto_takes_particles_where_a_particle_size_is_asked():
    _, lava = _km_scene(particle_spacing=25.0)
    lava.run_one_step(1.0)
    assert lava.stats["method"] in ("wcsph", "implicit")
    assert "a particle size was asked" in lava.stats["method_reason"]


def test_auto_does_not_take_the_sheet_for_a_dam_break():
    grid = RasterModelGrid((12, 24), xy_spacing=0.1)
    grid.add_zeros("topographic__elevation", at="node")
    grid.set_closed_boundaries_at_grid_edges(True, True, True, True)
    lava = LavaFlow(grid, rheology=Newtonian(1.0), thermal=False, method="auto")
    lava.add_lava(box=((0.05, 0.55), (0.05, 1.05), 0.4), temperature=1100.0)
    lava.run_one_step(0.01)
    assert lava.stats["method"] in ("wcsph", "implicit")
    assert "not sheet" in lava.stats["method_reason"]


def test_the_sheet_scale_of_a_vent():
    """H is the thickness scale of a current fed at a constant rate
    (Huppert 1982), L at least the grid spacing."""
    grid, lava = _km_scene()
    view = lava._terrain_view()
    h, length, slope = sheet_scale(view, lava._settings["vents"], [], 5e6, 2500.0, 9.81,
                                   3600.0)
    assert h == np.float64((3 * 5e6 * 80.0 / (2500.0 * 9.81)) ** 0.25)
    assert length >= 50.0
    assert abs(slope - 0.03) < 1e-9
