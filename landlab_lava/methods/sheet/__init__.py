"""The depth-averaged lubrication method, ``method="sheet"``.

:class:`SheetMethod` lives on the grid's nodes and links (no particles):
lava thickness and mean temperature at the nodes, volume fluxes on the
links from lubrication theory with the Bingham plug-flow form, heat carried
with the flux and lost through a skin to the air and by conduction to the
ground. :func:`sheet_validity` says before a run whether the approximation
holds for a scene.
"""
from .method import SheetControls, SheetMethod
from .validity import MAX_ASPECT, MAX_REDUCED_REYNOLDS, MAX_SLOPE, sheet_validity

__all__ = ["SheetControls", "SheetMethod", "sheet_validity", "MAX_ASPECT", "MAX_REDUCED_REYNOLDS",
           "MAX_SLOPE"]
