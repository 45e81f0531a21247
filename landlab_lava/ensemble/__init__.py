"""Hazard maps from many runs: ensembles of lava flows on Dask (issue 15).

An ensemble file (TOML, :mod:`landlab_lava.ensemble.spec`) names a base
scene file and, in ``[vary]``, the parameters that change from run to run;
:func:`run_ensemble` runs them as ``dask.distributed`` tasks (a
``LocalCluster`` by default, or a scheduler's address), stores each run as
it finishes, reduces them to maps of the probability of inundation, mean
and 90th-percentile thickness, earliest and median arrival
(:mod:`landlab_lava.ensemble.run`) and writes a CF netCDF file, GeoTIFFs
and PNG maps (:mod:`landlab_lava.ensemble.products`).

``pip install "landlab-lava[ensemble]"`` installs Dask.
"""
from .run import FIELDS, MAPS, EnsembleResult, run_ensemble, run_member, warm_up
from .spec import DISTRIBUTIONS, SHORTHANDS, Ensemble, EnsembleError, load_ensemble

__all__ = ["Ensemble", "EnsembleError", "EnsembleResult", "load_ensemble", "run_ensemble",
           "run_member", "warm_up", "FIELDS", "MAPS", "SHORTHANDS", "DISTRIBUTIONS"]
