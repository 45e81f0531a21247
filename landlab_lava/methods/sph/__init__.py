"""The SPH pipeline that the ``wcsph`` and ``implicit`` methods share: plain
arrays in, plain arrays out; no Landlab here.

- :mod:`.bundles`: the named tuples the numba kernels take;
- :mod:`.kernels`: the Wendland C2 kernel;
- :mod:`.ground`: the semi-analytical ground and walls, and
  :func:`~.ground.boundary_planes`, the one loop over them;
- :mod:`.terms`: one module per physics term;
- :mod:`.passes`: the interaction pass that composes the pair terms;
- :mod:`.integrate`: time integration and the step limits;
- :mod:`.operators`: the implicit viscosity and pressure operators;
- :mod:`.particles`, :mod:`.emission`: particle storage and vents;
- :mod:`.pipeline`: :class:`~.pipeline.SPHMethod`, the steps both methods share.
"""
