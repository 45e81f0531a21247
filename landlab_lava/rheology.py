"""The rheology laws: the public path ``landlab_lava.rheology`` of
:mod:`landlab_lava.params.rheology`.

>>> from landlab_lava.rheology import Newtonian, Stora1999, VFT, Bingham
"""
from .params.rheology import *  # noqa: F401,F403
from .params.rheology import __all__, rheology_from_spec  # noqa: F401
