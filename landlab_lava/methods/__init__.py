"""The methods behind :class:`~landlab_lava.LavaFlow`, one module or folder
each, all behind the interface of :mod:`.base`."""
