"""Ensemble files: a base scene and the parameters that vary, expanded into
runs reproducibly from one seed.

An ensemble file is TOML::

    base = "scene.toml"        # the base scene file (relative to this file)
    runs = 32                  # number of runs (integer >= 1)
    seed = 1                   # integer >= 0: the whole expansion follows from it
    threshold = 0.1            # m: a node is inundated where max thickness > it
    output = "hazard_output"   # folder of the products (relative to the current
                               # folder; default <stem>_output)

    [vary]                     # any number of entries, KEY = SPEC
    vent_x = {uniform = [100.0, 300.0]}
    effusion_rate = [10.0, 20.0, 40.0]
    "rheology.viscosity" = {loguniform = [1e4, 1e6]}
    vent = {zone = [[x0, y0], [x1, y1]], width = 50.0}

KEY is a scene parameter as ``"table.key"`` (``"rheology.viscosity"``,
``"thermal.emissivity"``, ``"run.duration"``, ``"dem.seed"``) or
``"vents.N.key"`` for vent N (from 1: ``"vents.2.temperature"``), or one of
the shorthands ``vent_x``, ``vent_y``, ``effusion_rate`` (of vent 1),
``duration`` and ``method`` (of ``[run]``), or ``vent`` (the position of
vent 1, below). SPEC is

- a list ``[a, b, c]``: the values in turn (run k takes element k mod n);
- ``{choice = [a, b, c]}``, optionally with ``weights = [...]``: one at random;
- ``{range = [start, stop, step]}``: the values ``start, start + step, ...``
  below ``stop``, in turn;
- ``{uniform = [low, high]}``, ``{loguniform = [low, high]}`` (low > 0),
  ``{normal = [mean, sd]}``: a random number;
- for ``effusion_rate``, ``{curve = [[t0, f0], [t1, f1], ...], scale = SPEC}``:
  the hydrograph ``f(t)`` times a factor drawn from ``scale`` (a number or
  a SPEC), e.g. the shape of an eruption with an uncertain peak rate;
- for ``vent``, ``{zone = [[x0, y0], [x1, y1]], width = W}``: a point
  uniform along the segment (a fissure zone) and uniform within W/2 of it
  across, or ``{probability = "vents.tif"}``: a node drawn with probability
  proportional to the raster's value (a GeoTIFF or any GDAL raster of the
  DEM's shape; NaN and nodata count as 0), the vent at its centre.

Run k draws its random values from ``numpy.random.default_rng([seed, k])``,
in the order of the ``[vary]`` entries, so a run's parameters depend only
on the seed, its number and the file, not on how many runs or workers
there are. Every bad entry raises :class:`EnsembleError` naming the key.
"""

from __future__ import annotations

import json
import math
import numbers
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..params.checks import check_number

__all__ = ["EnsembleError", "Ensemble", "load_ensemble", "SHORTHANDS", "DISTRIBUTIONS"]

#: Shorthand keys of ``[vary]`` and the scene parameter each stands for.
SHORTHANDS = {"vent_x": "vents.1.x", "vent_y": "vents.1.y",
              "effusion_rate": "vents.1.effusion_rate", "duration": "run.duration",
              "method": "run.method"}
#: The random distributions of ``[vary]``.
DISTRIBUTIONS = ("uniform", "loguniform", "normal")
_TOP = ("base", "runs", "seed", "threshold", "output", "vary", "title")
_TABLES = ("dem", "rheology", "thermal", "run")


class EnsembleError(ValueError):
    """An ensemble file that cannot be run; the message names the file and key."""


def _num(file, key, value, unit="", **bounds):
    try:
        return check_number(key, value, unit, **bounds)
    except ValueError as error:
        raise EnsembleError(f"{file}: {error}") from None


def _fail(file, key, what, value):
    text = repr(value) if len(repr(value)) < 80 else type(value).__name__
    raise EnsembleError(f"{file}: [vary] {key} {what}, got {text}")


@dataclass
class _Entry:
    key: str          # as written
    target: str       # dotted scene path, or "vent"
    kind: str         # list, choice, range, uniform, loguniform, normal, curve, zone, probability
    values: object = None
    weights: object = None
    scale: object = None   # an _Entry or a float, for curve
    extra: dict = field(default_factory=dict)

    def draw(self, k, rng):
        """The value for run k (rng: the run's generator)."""
        if self.kind in ("list", "range"):
            return self.values[k % len(self.values)]
        if self.kind == "choice":
            return self.values[int(rng.choice(len(self.values), p=self.weights))]
        if self.kind == "uniform":
            return float(rng.uniform(*self.values))
        if self.kind == "loguniform":
            low, high = np.log(self.values)
            return float(np.exp(rng.uniform(low, high)))
        if self.kind == "normal":
            return float(rng.normal(*self.values))
        if self.kind == "curve":
            scale = self.scale.draw(k, rng) if isinstance(self.scale, _Entry) else self.scale
            return [[t, f * scale] for t, f in self.values]
        if self.kind == "zone":
            (x0, y0), (x1, y1) = self.values
            along, across = rng.uniform(), rng.uniform(-0.5, 0.5)
            length = math.hypot(x1 - x0, y1 - y0)
            nx, ny = (-(y1 - y0) / length, (x1 - x0) / length) if length > 0 else (0.0, 0.0)
            w = self.extra["width"]
            return [x0 + along * (x1 - x0) + across * w * nx,
                    y0 + along * (y1 - y0) + across * w * ny]
        if self.kind == "probability":
            cdf = self.extra["cdf"]
            node = int(np.searchsorted(cdf, rng.uniform() * cdf[-1], side="right"))
            node = min(node, len(cdf) - 1)
            return [float(self.extra["x"][node]), float(self.extra["y"][node])]
        raise AssertionError(self.kind)


def _real_list(file, key, value, n=None, what="numbers"):
    ok = isinstance(value, list) and (n is None or len(value) == n) and len(value) > 0 and all(
        isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
        for v in value)
    if not ok:
        _fail(file, key, f"must be a list of {n or 'one or more'} finite {what}", value)
    return [float(v) for v in value]


def _parse_spec(file, key, target, spec, base_folder):
    if isinstance(spec, list):
        if not spec:
            _fail(file, key, "must be a non-empty list of values", spec)
        return _Entry(key, target, "list", list(spec))
    if not isinstance(spec, dict):
        _fail(file, key, "must be a list of values or a table such as {uniform = [a, b]}",
              spec)
    kinds = [k for k in ("choice", "range", *DISTRIBUTIONS, "curve", "zone", "probability")
             if k in spec]
    if len(kinds) != 1:
        _fail(file, key, "must have exactly one of choice, range, uniform, loguniform, "
              "normal, curve, zone, probability", spec)
    kind = kinds[0]
    allowed = {"choice": {"choice", "weights"}, "curve": {"curve", "scale"},
               "zone": {"zone", "width"}}.get(kind, {kind})
    for extra in spec:
        if extra not in allowed:
            _fail(file, key, f"has an unknown entry {extra!r} for {kind} "
                  f"(allowed: {', '.join(sorted(allowed))})", spec)
    if kind in ("curve", "zone", "probability") and target != {
            "curve": "vents.1.effusion_rate", "zone": "vent", "probability": "vent"}[kind] \
            and not (kind == "curve" and target.endswith(".effusion_rate")):
        _fail(file, key, f"{kind} is for {'effusion_rate' if kind == 'curve' else 'vent'} only",
              spec)
    value = spec[kind]
    if kind == "choice":
        if not isinstance(value, list) or not value:
            _fail(file, key, "choice must be a non-empty list", value)
        weights = None
        if "weights" in spec:
            weights = _real_list(file, f"{key} weights", spec["weights"], len(value))
            if any(w < 0 for w in weights) or sum(weights) <= 0:
                _fail(file, key, "weights must be >= 0 with a positive sum", spec["weights"])
            weights = np.asarray(weights) / sum(weights)
        return _Entry(key, target, "choice", list(value), weights)
    if kind == "range":
        start, stop, step = _real_list(file, f"{key} range", value, 3)
        if step <= 0 or stop <= start:
            _fail(file, key, "range must be [start, stop, step] with stop > start and "
                  "step > 0", value)
        n = int(math.ceil((stop - start) / step - 1e-9))
        return _Entry(key, target, "range", [start + i * step for i in range(n)])
    if kind in ("uniform", "loguniform"):
        low, high = _real_list(file, f"{key} {kind}", value, 2)
        if not high > low or (kind == "loguniform" and low <= 0):
            _fail(file, key, f"{kind} must be [low, high] with high > low"
                  + (" > 0" if kind == "loguniform" else ""), value)
        return _Entry(key, target, kind, (low, high))
    if kind == "normal":
        mean, sd = _real_list(file, f"{key} normal", value, 2)
        if sd <= 0:
            _fail(file, key, "normal must be [mean, sd] with sd > 0", value)
        return _Entry(key, target, kind, (mean, sd))
    if kind == "curve":
        ok = isinstance(value, list) and len(value) >= 2 and all(
            isinstance(p, list) and len(p) == 2 for p in value)
        if not ok:
            _fail(file, key, "curve must be a list of two or more [time, rate] pairs", value)
        points = [_real_list(file, f"{key} curve", p, 2) for p in value]
        times = [p[0] for p in points]
        if any(b <= a for a, b in zip(times, times[1:])) or any(p[1] < 0 for p in points):
            _fail(file, key, "curve pairs [time, rate] must have increasing times and "
                  "rates >= 0", value)
        scale = spec.get("scale", 1.0)
        if isinstance(scale, (list, dict)):
            scale = _parse_spec(file, f"{key} scale", "scale", scale, base_folder)
        else:
            scale = _num(file, f"[vary] {key} scale", scale, low=0.0)
        return _Entry(key, target, "curve", points, scale=scale)
    if kind == "zone":
        ok = isinstance(value, list) and len(value) == 2 and all(
            isinstance(p, list) for p in value)
        if not ok:
            _fail(file, key, "zone must be [[x0, y0], [x1, y1]] in m", value)
        points = [_real_list(file, f"{key} zone", p, 2) for p in value]
        width = _num(file, f"[vary] {key} width", spec.get("width", 0.0), "m", low=0.0)
        return _Entry(key, target, "zone", points, extra={"width": width})
    # probability raster
    if not isinstance(value, str):
        _fail(file, key, "probability must be the path of a raster", value)
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = base_folder / path
    if not path.is_file():
        _fail(file, key, f"probability: no such file (looked for {str(path)!r})", value)
    return _Entry(key, target, "probability", str(path))


def _target(file, key, n_vents):
    target = SHORTHANDS.get(key, key)
    if target == "vent":
        if n_vents < 1:
            _fail(file, key, "needs a [[vents]] table in the base scene", key)
        return target
    parts = target.split(".")
    if parts[0] == "vents":
        if len(parts) != 3 or not parts[1].isdigit() or not parts[2]:
            _fail(file, key, "must be vents.N.key (N from 1)", key)
        if not 1 <= int(parts[1]) <= n_vents:
            _fail(file, key, f"names vent {parts[1]}; the base scene has {n_vents} vent(s)",
                  key)
        return target
    if len(parts) < 2 or parts[0] not in _TABLES or not all(parts):
        _fail(file, key, "is not a known key: use vent, vent_x, vent_y, effusion_rate, "
              "duration, method, vents.N.key or table.key with table one of "
              + ", ".join(_TABLES), key)
    return target


def _set(data, target, value):
    """Set a dotted path in the scene's tables."""
    parts = target.split(".")
    if parts[0] == "vents":
        node = data["vents"][int(parts[1]) - 1]
        parts = parts[2:]
    else:
        node = data
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise EnsembleError(f"{target}: {part} is not a table in the base scene")
    node[parts[-1]] = value


def _jsonable(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


class Ensemble:
    """An ensemble file, read and checked.

    Attributes
    ----------
    path : pathlib.Path
        The ensemble file.
    base : pathlib.Path
        The base scene file.
    runs, seed : int
    threshold : float
        Inundation threshold (m).
    output : pathlib.Path
        Folder of the products.
    entries : list
        The ``[vary]`` entries, in file order.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with open(os.path.join(folder, "e.toml"), "w") as f:
    ...     _ = f.write('base = "s.toml"\\nruns = 3\\nseed = 1\\n'
    ...                 '[vary]\\n"rheology.viscosity" = [1e4, 1e5]\\n')
    >>> from landlab_lava.ensemble import Ensemble
    >>> ens = Ensemble(os.path.join(folder, "e.toml"), n_vents=1, check_base=False)
    >>> [run["rheology.viscosity"] for run in ens.parameters()]
    [10000.0, 100000.0, 10000.0]
    """

    def __init__(self, path, n_vents=None, check_base=True, grid=None):
        self.path = Path(path)
        file = self.path.name
        self.file = file
        try:
            with open(self.path, "rb") as stream:
                data = tomllib.load(stream)
        except FileNotFoundError:
            raise EnsembleError(f"{self.path}: no such ensemble file") from None
        except tomllib.TOMLDecodeError as error:
            raise EnsembleError(f"{file}: not valid TOML: {error}") from None
        for key in data:
            if key not in _TOP:
                raise EnsembleError(f"{file}: {key} is an unknown key (known keys: "
                                    f"{', '.join(_TOP)})")
        if not isinstance(data.get("base"), str):
            raise EnsembleError(f"{file}: base must be the path of the base scene file, got "
                                f"{data.get('base')!r}")
        base = Path(data["base"]).expanduser()
        self.base = base if base.is_absolute() else self.path.parent / base
        for key, low in (("runs", 1), ("seed", 0)):
            value = data.get(key, 1 if key == "runs" else 0)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise EnsembleError(f"{file}: {key} must be an integer >= {low}, got {value!r}")
            setattr(self, key, value)
        self.threshold = _num(file, "threshold", data.get("threshold", 0.0), "m", low=0.0)
        self.title = data.get("title", self.path.stem)
        if not isinstance(self.title, str):
            raise EnsembleError(f"{file}: title must be a string, got {self.title!r}")
        output = data.get("output", f"{self.path.stem}_output")
        if not isinstance(output, str):
            raise EnsembleError(f"{file}: output must be a folder path, got {output!r}")
        self.output = Path(output).expanduser()
        self.base_data = None
        if check_base:
            from ..scenes.files import SceneError, read_scene_toml

            if not self.base.is_file():
                raise EnsembleError(f"{file}: base: no such scene file {data['base']!r} "
                                    f"(looked for {str(self.base)!r})")
            try:
                self.base_data = read_scene_toml(self.base)
            except SceneError as error:
                raise EnsembleError(f"{file}: base: {error}") from None
            vents = self.base_data.get("vents", [])
            n_vents = len(vents) if isinstance(vents, list) else 0
        vary = data.get("vary", {})
        if not isinstance(vary, dict):
            raise EnsembleError(f"{file}: vary must be a table [vary], got {vary!r}")
        self.entries = []
        for key, spec in vary.items():
            target = _target(file, key, n_vents or 0)
            self.entries.append(_parse_spec(file, key, target, spec, self.path.parent))
        targets = [e.target for e in self.entries]
        for entry in self.entries:
            if targets.count(entry.target) > 1 or (entry.target == "vent" and (
                    "vents.1.x" in targets or "vents.1.y" in targets)):
                raise EnsembleError(f"{file}: [vary] {entry.key} sets the same parameter as "
                                    "another entry")
        if grid is not None:
            self.bind_grid(grid)

    def bind_grid(self, grid):
        """Read the vent-probability rasters against ``grid`` (the base DEM)."""
        for entry in self.entries:
            if entry.kind == "probability" and "cdf" not in entry.extra:
                entry.extra.update(_probability(self.file, entry, grid))

    def parameters(self):
        """The varied parameters of every run: a list of dicts, key -> value.

        Returns
        -------
        list of dict
            By run, ``{key as written: value}``; a ``vent`` entry gives
            ``[x, y]``; a curve, its ``[[t, rate], ...]``.
        """
        out = []
        for k in range(self.runs):
            rng = np.random.default_rng([self.seed, k])
            out.append({e.key: _jsonable(e.draw(k, rng)) for e in self.entries})
        return out

    def scene_data(self, params):
        """The base scene's tables with one run's parameters set in them.

        A ``[vary]`` key missing from ``params`` is left as the base scene has it.
        """
        data = json.loads(json.dumps(self.base_data))  # a deep copy of plain TOML values
        for entry in self.entries:
            if entry.key not in params:  # left as in the base scene
                continue
            value = params[entry.key]
            if entry.target == "vent":
                _set(data, "vents.1.x", value[0])
                _set(data, "vents.1.y", value[1])
                data["vents"][0].pop("crs", None)
            else:
                _set(data, entry.target, value)
        return data


def _probability(file, entry, grid):
    import rasterio

    from ..io.georef import get_georef

    with rasterio.open(entry.values) as src:
        image = src.read(1, masked=True).astype(float).filled(np.nan)
        transform, crs = tuple(src.transform)[:6], src.crs
    georef = get_georef(grid)
    if crs is not None and georef is not None and not np.allclose(
            transform, georef.transform, rtol=1e-9, atol=1e-3):
        _fail(file, entry.key, f"probability: the raster's transform {transform} is not the "
              f"DEM's {georef.transform}: resample it onto the DEM's pixels", entry.values)
    if image.shape != tuple(grid.shape):
        _fail(file, entry.key, f"probability: the raster is {image.shape[0]} x "
              f"{image.shape[1]}, the DEM {grid.shape[0]} x {grid.shape[1]}", entry.values)
    weights = np.nan_to_num(image[::-1].ravel(), nan=0.0)  # north-up -> Landlab order
    if (weights < 0).any() or not np.isfinite(weights).all() or weights.sum() <= 0:
        _fail(file, entry.key, "probability: values must be finite, >= 0, with a positive "
              "sum", entry.values)
    from landlab.grid.nodestatus import NodeStatus

    closed = np.asarray(grid.status_at_node) != NodeStatus.CORE
    if (weights[closed] > 0).any():
        _fail(file, entry.key, "probability: puts vents on boundary or closed (NODATA) "
              "nodes; set those to 0", entry.values)
    return {"cdf": np.cumsum(weights), "x": np.asarray(grid.x_of_node),
            "y": np.asarray(grid.y_of_node)}


def load_ensemble(path):
    """Read and check an ensemble file and its base scene.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Ensemble

    Raises
    ------
    EnsembleError
        On any bad entry; the message names the file and the key.
    """
    return Ensemble(path)
