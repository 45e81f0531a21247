"""The methods behind :class:`~landlab_lava.LavaFlow`, one module or folder
each, all behind the interface of :mod:`.base`."""

#: The methods ``method=`` takes, by name; "auto" chooses among them.
METHODS = ("wcsph", "implicit", "sheet", "auto")


def method_class(name):
    """The class of the method ``name`` (not "auto")."""
    if name == "wcsph":
        from .wcsph import WCSPH
        return WCSPH
    if name == "implicit":
        from .implicit import Implicit
        return Implicit
    if name == "sheet":
        from .sheet import SheetMethod
        return SheetMethod
    raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {name!r}")
