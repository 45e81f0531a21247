"""landlab-lava: lava flows on Landlab grids by smoothed particle hydrodynamics.

After Stora, Agliati, Cani, Neyret & Gascuel (1999), "Animating Lava Flows".

>>> from landlab_lava import LavaFlow, Thermal, Vent, LavaFlowInstabilityError
"""
import os

# numba's OpenMP threads spin while they wait for work by default; on a
# machine whose cores are shared with other work that spinning steals the
# cores the other threads need, and a run was measured 4 times slower.
# Passive waiting costs little here (a few parallel loops per step). Set
# OMP_WAIT_POLICY yourself, before importing landlab_lava, to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
from .components.lava_flow import LavaFlow
from .errors import LavaFlowInstabilityError
from .sph.sources import Vent
from .thermal import Thermal

__all__ = ["LavaFlow", "LavaFlowInstabilityError", "Thermal", "Vent"]
__version__ = "0.1.0"
