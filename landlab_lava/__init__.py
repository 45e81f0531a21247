"""landlab-lava: lava flows on Landlab grids by smoothed particle hydrodynamics.

After Stora, Agliati, Cani, Neyret & Gascuel (1999), "Animating Lava Flows".

>>> from landlab_lava import LavaFlow, Thermal, Vent, LavaFlowInstabilityError
"""
from .components.lava_flow import LavaFlow
from .errors import LavaFlowInstabilityError
from .sph.sources import Vent
from .thermal import Thermal

__all__ = ["LavaFlow", "LavaFlowInstabilityError", "Thermal", "Vent"]
__version__ = "0.1.0"
