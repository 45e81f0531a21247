"""The products of an ensemble: a CF netCDF file, GeoTIFFs and PNG maps.

In the output folder, ``<stem>`` the ensemble file's name without ``.toml``:

- ``<stem>_hazard.nc``: the maps of :data:`~landlab_lava.ensemble.run.MAPS`
  on ``(y, x)`` with the DEM's CRS as a ``spatial_ref`` grid mapping, and
  the run table on dimension ``run``: one variable per varied parameter
  (``param_<key>``, the key's dots as underscores, the key itself in the
  attribute ``ensemble_key``; a number, or its JSON text for a vent position or a
  curve), ``run_status`` (``ok``/``failed``), ``run_attempts``,
  ``run_error`` (empty for runs that finished): the failed-run table is the
  runs whose status is ``failed``;
- ``<stem>_<map>.tif`` for each map (float32, nodata -9999, the DEM's CRS);
- ``<stem>_probability.png``, ``<stem>_earliest_arrival.png``,
  ``<stem>_p90_thickness.png``: maps over a hillshade;
- ``<stem>_failed_runs.json`` if any run failed (run, parameters,
  attempts, error).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from .run import MAPS

__all__ = ["write_products", "parameter_variable"]


def parameter_variable(key):
    """The netCDF variable of a ``[vary]`` key: ``param_`` and the key, CF-safe.

    Examples
    --------
    >>> parameter_variable("rheology.viscosity")
    'param_rheology_viscosity'
    """
    return "param_" + re.sub(r"[^A-Za-z0-9_]", "_", key)


def _param_column(values):
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.float64)
    return np.array([v if isinstance(v, str) else json.dumps(v) for v in values], dtype=object)


def write_products(result):
    """Write the netCDF file, GeoTIFFs and PNG maps of an ensemble result.

    Parameters
    ----------
    result : EnsembleResult

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    import xarray as xr

    from ..io.gis import write_raster
    from ..io.maps import _coordinates, _safe_write, plot_lava_map
    from ..io.netcdf import _grid_mapping

    grid, ensemble = result.grid, result.ensemble
    folder = Path(result.output)
    folder.mkdir(parents=True, exist_ok=True)
    stem = ensemble.path.stem
    files = []
    x, y = _coordinates(grid)
    mapping = _grid_mapping(grid)
    data_vars = {}
    for name, (units, long_name) in MAPS.items():
        attrs = {"units": units, "long_name": long_name}
        if mapping is not None:
            attrs["grid_mapping"] = "spatial_ref"
        data_vars[name] = xr.Variable(("y", "x"), result.maps[name].reshape(grid.shape),
                                      attrs, encoding={"_FillValue": np.nan})
    if mapping is not None:
        data_vars["spatial_ref"] = xr.Variable((), np.int32(0), mapping)
    n = ensemble.runs
    failed = {f["run"]: f for f in result.failed}
    data_vars["run_status"] = xr.Variable(
        ("run",), np.array(["failed" if k in failed else "ok" for k in range(n)],
                           dtype=object), {"long_name": "ok or failed (after a retry)"})
    data_vars["run_attempts"] = xr.Variable(
        ("run",), np.array([failed[k]["attempts"] if k in failed else 1 for k in range(n)],
                           dtype=np.int32),
        {"long_name": "attempts of a failed run (a finished run: 1 or more)"})
    data_vars["run_error"] = xr.Variable(
        ("run",), np.array([failed[k]["error"] if k in failed else "" for k in range(n)],
                           dtype=object), {"long_name": "the error of a failed run"})
    for entry in ensemble.entries:
        values = [p[entry.key] for p in result.parameters]
        data_vars[parameter_variable(entry.key)] = xr.Variable(
            ("run",), _param_column(values),
            {"long_name": f"the run's {entry.key} ([vary] {entry.key}: {entry.kind})",
             "ensemble_key": entry.key})
    ds = xr.Dataset(
        data_vars,
        coords={"x": ("x", x, {"units": "m", "long_name": "x of node", "axis": "X",
                               "standard_name": "projection_x_coordinate"}),
                "y": ("y", y, {"units": "m", "long_name": "y of node", "axis": "Y",
                               "standard_name": "projection_y_coordinate"}),
                "run": ("run", np.arange(n, dtype=np.int32), {"long_name": "run number"})},
        attrs={"Conventions": "CF-1.8", "source": "landlab-lava ensemble",
               "title": ensemble.title, "ensemble_file": ensemble.path.name,
               "base_scene": ensemble.base.name, "runs": n, "seed": ensemble.seed,
               "threshold_m": ensemble.threshold, "runs_ok": result.n_ok,
               "runs_failed": len(result.failed),
               "history": f"landlab-lava ensemble {ensemble.path.name}"})
    path = folder / f"{stem}_hazard.nc"
    encoding = {name: {"_FillValue": None} for name in ds.variables
                if name not in MAPS and ds[name].dtype != object}
    files.append(_safe_write(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4",
                                                             format="NETCDF4",
                                                             encoding=encoding)))
    for name, (units, long_name) in MAPS.items():
        files.append(write_raster(grid, result.maps[name], folder / f"{stem}_{name}.tif",
                                  units=units, description=long_name))
    if result.failed:
        path = folder / f"{stem}_failed_runs.json"
        text = json.dumps(result.failed, indent=1)
        files.append(_safe_write(path, lambda tmp: Path(tmp).write_text(text)))
    # draw through temporary node fields, removed after
    for name, cmap, label, field in (
            ("probability", "magma_r", "probability of inundation", "inundation_probability"),
            ("earliest_arrival", "viridis", "earliest arrival", "earliest_arrival_time"),
            ("p90_thickness", "inferno", "90th percentile of max thickness",
             "p90_max_thickness")):
        if field in grid.at_node:
            raise ValueError(f"grid: already has a node field {field!r}")
        grid.add_field(field, np.array(result.maps[name]), at="node", clobber=True)
        try:
            values = result.maps[name]
            where = np.isfinite(values) & (values > 0 if name != "earliest_arrival" else True)
            ax = plot_lava_map(grid, field, title=f"{ensemble.title}: {label} "
                               f"({result.n_ok} runs)", cmap=cmap, where=where,
                               attrs={field: {"units": MAPS[name][0], "long_name": label}},
                               vmin=0.0, vmax=1.0 if name == "probability" else None)
            path = folder / f"{stem}_{name}.png"
            _safe_write(path, lambda tmp: ax.figure.savefig(tmp, format="png", dpi=120))
            files.append(path)
        finally:
            grid.delete_field("node", field)
    return files
