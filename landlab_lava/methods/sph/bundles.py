"""The groups of arguments the numba kernels take, as named tuples.

A kernel takes a handful of these instead of dozens of positional arrays
and numbers; numba unpacks a named tuple at no cost. The column grid's and
the ground's bundles are made where those live
(:data:`~landlab_lava.grids.column_grid.Columns`,
:data:`~landlab_lava.methods.sph.ground.Ground`).

Examples
--------
>>> from landlab_lava.methods.sph.bundles import PairTerms
>>> PairTerms(conduction=True)
PairTerms(pressure=False, artificial_viscosity=False, density_diffusion=False, laminar_viscosity=False, relaxation=False, conduction=True, strain=False, strain_correction=False)
"""
from collections import namedtuple

#: The particle arrays a pass reads, in the column grid's sorted order.
State = namedtuple("State", ["x", "y", "z", "vx", "vy", "vz", "density", "temperature"])

#: The numbers of the material and the discretisation: particle ``mass``
#: (kg), smoothing length ``h`` and ``spacing`` (m), ``rest_density``
#: (kg/m3), ``sound_speed`` (m/s), ``gravity`` (m/s2), ``slip_length`` (m),
#: delta-SPH's ``delta``, Monaghan's ``alpha``, heat ``conductivity``
#: (W/m/K) and ``heat_capacity`` (J/kg/K).
Constants = namedtuple("Constants", [
    "mass", "h", "spacing", "rest_density", "sound_speed", "gravity", "slip_length",
    "delta", "alpha", "conductivity", "heat_capacity"])


#: Which terms of :mod:`.terms` the interaction pass composes (see
#: :func:`~landlab_lava.methods.sph.passes.interaction_rates`): each method
#: names its own. Continuity, the ground's and walls' pressure share and
#: gravity are always in. ``strain_correction`` computes the strain rate's
#: velocity gradient corrected for the kernel's missing share (Bonet & Lok
#: 1999; :func:`~landlab_lava.methods.sph.passes.corrected_gradient`).
PairTerms = namedtuple("PairTerms", [
    "pressure", "artificial_viscosity", "density_diffusion", "laminar_viscosity",
    "relaxation", "conduction", "strain", "strain_correction"], defaults=(False,) * 8)


#: The rates a pass writes (overwritten), one array each: accelerations
#: (m/s2), density rate (kg/m3/s), the kernel mean velocity (m/s) of the
#: seed's relaxation, temperature rate (K/s) and strain rate (1/s).
Rates = namedtuple("Rates", ["ax", "ay", "az", "density_rate", "mean_vx", "mean_vy",
                             "mean_vz", "temperature_rate", "strain_rate"])
