"""The physics terms of the SPH methods, one module each, findable from the
seed's equations (Stora et al. 1999, section 2):

- :mod:`.pressure`: the state equation ``P = k (rho - rho0)`` and the
  symmetric pressure force (seed eq. 2);
- :mod:`.density`: continuity and delta-SPH density diffusion;
- :mod:`.viscosity`: the Morris laminar operator, Monaghan's artificial
  viscosity and the seed's relaxation toward the neighbours' mean velocity;
- :mod:`.conduction`: heat conduction inside the flow (Brookshaw);
- :mod:`.radiation`: radiation and convection from a surface;
- :mod:`.surface_exchange`: heat to the air and the ground;
- :mod:`.surface`: the seed's two criteria for surface particles;
- :mod:`.crust`: the skin of the surface and the crust's strength.

The kernel is in :mod:`..kernels`, the ground and walls in :mod:`..ground`,
the neighbour search in :mod:`landlab_lava.grids.column_grid`.
"""
