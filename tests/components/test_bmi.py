"""LavaFlow through Landlab's BMI wrapper."""
import numpy as np
from landlab.bmi import wrap_as_bmi

from landlab_lava import LavaFlow

CONFIG = """
lava_flow:
  particle_spacing: 0.5
  rheology: {law: newtonian, viscosity: 10000.0}
  thermal: false
  vents:
    - {x: 4.5, y: 4.5, effusion_rate: 0.5, temperature: 1150.0, radius: 0.5}
clock: {start: 0.0, stop: 1.0, step: 0.5}
grid:
  RasterModelGrid:
    - [10, 10]
    - xy_spacing: 1.0
    - fields:
        node:
          topographic__elevation:
            constant:
              - value: 0.0
"""


def test_wrapped_lava_flow_runs_and_reports_fields(tmp_path):
    path = tmp_path / "lava.yaml"
    path.write_text(CONFIG)
    model = wrap_as_bmi(LavaFlow)()
    model.initialize(str(path))
    assert model.get_component_name() == "LavaFlow"
    assert "lava__thickness" in model.get_output_var_names()
    assert model.get_var_units("lava__thickness") == "m"
    model.update()
    assert model.get_current_time() == 0.5
    model.update_until(1.0)
    thickness = np.empty(model.get_grid_size(model.get_var_grid("lava__thickness")))
    model.get_value("lava__thickness", thickness)
    assert thickness.sum() * 1.0 > 0.5 * 1.0 - 0.125 - 1e-9  # erupted, to a particle
    model.finalize()
