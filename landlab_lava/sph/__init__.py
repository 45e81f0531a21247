"""The SPH solver: plain arrays in, plain arrays out; no Landlab here.

One physics term per module (:mod:`kernels`, :mod:`boundary`, :mod:`scheme`
composes them); every kernel is a numba function with ``cache=True``.
"""
