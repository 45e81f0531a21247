"""Running an ensemble on Dask, storing each run, and reducing to hazard maps.

Storage: each finished run is one ``<output>/runs/run_NNNNNN.npz`` (no
pickles: float64 node arrays ``max_thickness``, ``arrival_time``,
``deposit`` and the run's parameters as a JSON string), written under a
temporary name and renamed, so an interrupted ensemble leaves only whole
files; rerunning it loads those (after checking that their parameters are
the ones this ensemble gives the run) and runs only the missing ones.

Reduction, exact and bitwise reproducible: the driver reduces runs in run
order as they arrive (a run that finishes early waits on disk until the
runs before it are in), holding one run at a time: the count of runs
thicker than the threshold (probability), the sum of max thickness (mean)
and the elementwise minimum of arrival time (earliest). The quantiles (90th
percentile of max thickness and median arrival, ``numpy.quantile``,
linear) are exact over the stored runs, read back from disk in blocks of
nodes whose size bounds memory (``block_bytes``). Failed runs are left out
of every statistic and listed in the failed-run table; every statistic is
over the ``n_ok`` runs that finished.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import traceback
import uuid
from pathlib import Path

import numpy as np

__all__ = ["run_member", "run_ensemble", "EnsembleResult", "FIELDS", "MAPS"]

#: What a run returns, by node: name -> Landlab node field.
FIELDS = {"max_thickness": "lava__max_thickness", "arrival_time": "lava__arrival_time",
          "deposit": "lava_deposit__thickness"}
#: The hazard maps: name -> (units, long name).
MAPS = {
    "probability": ("1", "probability of inundation (max thickness > threshold)"),
    "mean_thickness": ("m", "mean of the runs' max lava thickness"),
    "p90_thickness": ("m", "90th percentile of the runs' max lava thickness"),
    "mean_deposit": ("m", "mean of the runs' solidified lava thickness"),
    "earliest_arrival": ("s", "earliest arrival time of lava over the runs"),
    "median_arrival": ("s", "time by which lava has reached the node in half of the runs"),
}


# --------------------------------------------------------------- one run
def run_member(base, data, params, k):
    """Run one member of an ensemble (on a worker) and return its node fields.

    Parameters
    ----------
    base : str
        The base scene file (names it in messages; anchors relative paths).
    data : dict
        The scene's tables with this run's parameters set.
    params : dict
        The run's varied parameters (returned as they are, for the record).
    k : int
        The run's number.

    Returns
    -------
    dict
        ``k``, ``params``, float64 arrays named as :data:`FIELDS`, ``wall``
        (s of this run on the worker) and ``steps``.
    """
    from ..scenes.files import build_scene

    start = time.perf_counter()
    grid, lava, settings = build_scene(base, data)
    lava.run_one_step(settings.duration)
    out = {name: np.array(grid.at_node[field], dtype=np.float64)
           for name, field in FIELDS.items()}
    out.update(k=k, params=params, wall=time.perf_counter() - start,
               steps=int(lava.stats.get("steps", 0)))
    return out


def warm_up():
    """Compile the sheet method's numba kernels in this process (a tiny run).

    Returns
    -------
    float
        Seconds it took.
    """
    from landlab import RasterModelGrid

    from ..components.lava_flow import LavaFlow
    from ..params.vents import Vent
    from ..rheology import Newtonian, VFT

    start = time.perf_counter()
    for thermal in (False, True):
        grid = RasterModelGrid((7, 7), xy_spacing=10.0)
        grid.add_field("topographic__elevation", -grid.x_of_node * 0.1, at="node")
        lava = LavaFlow(grid, vents=[Vent(x=30.0, y=30.0, effusion_rate=1.0, radius=10.0)],
                        rheology=VFT.basalt() if thermal else Newtonian(viscosity=1e4),
                        thermal=thermal, method="sheet")
        lava.run_one_step(60.0)
    return time.perf_counter() - start


try:  # a worker plugin: every worker, including one that joins later, warms up once
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPlugin
except ImportError:  # pragma: no cover - dask is an optional extra
    _WorkerPlugin = object


class WarmUpPlugin(_WorkerPlugin):
    """Dask worker plugin: :func:`warm_up` once when a worker starts."""

    name = "landlab-lava-warm-up"

    def setup(self, worker):
        worker.landlab_lava_warm_up_s = warm_up()


def _worker_info(dask_worker):
    import landlab_lava

    return {"warm_up_s": getattr(dask_worker, "landlab_lava_warm_up_s", None),
            "module": landlab_lava.__file__}


# --------------------------------------------------------------- storage
def _run_path(folder, k):
    return Path(folder) / f"run_{k:06d}.npz"


def _params_json(params):
    return json.dumps(params, sort_keys=True)


def store_run(folder, result):
    """Write one run's result atomically as ``run_NNNNNN.npz`` (no pickles).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> folder = tempfile.mkdtemp()
    >>> run = {name: np.arange(3.0) for name in FIELDS}
    >>> path = store_run(folder, dict(run, k=7, params={"vent_x": 1.5}, wall=0.1))
    >>> path.name
    'run_000007.npz'
    >>> load_run(folder, 7, {"vent_x": 1.5})["deposit"].tolist()
    [0.0, 1.0, 2.0]
    >>> load_run(folder, 8) is None
    True
    """
    path = _run_path(folder, result["k"])
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.tmp.npz")
    arrays = {name: result[name] for name in FIELDS}
    try:
        with open(tmp, "wb") as stream:
            np.savez(stream, params=np.array(_params_json(result["params"])),
                     wall=np.array(float(result.get("wall", np.nan))), **arrays)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def load_run(folder, k, params=None):
    """A stored run's arrays, or None if it is not there (or is not whole).

    Raises
    ------
    ValueError
        If it is there but was run with other parameters than ``params``.
    """
    path = _run_path(folder, k)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as stored:
            out = {name: stored[name] for name in FIELDS}
            stored_params = str(stored["params"])
            out["wall"] = float(stored["wall"])
    except (OSError, ValueError, KeyError):
        return None  # not a whole file: run it again
    if params is not None and stored_params != _params_json(params):
        raise ValueError(
            f"{path}: stored with other parameters ({stored_params}) than this ensemble "
            f"gives run {k} ({_params_json(params)}); use another output folder or remove it")
    return out


# --------------------------------------------------------------- reduction
class _Reducer:
    """Count, sum and minimum over runs in run order (exact, bitwise)."""

    def __init__(self, n_nodes, threshold):
        self.threshold = threshold
        self.count = np.zeros(n_nodes, dtype=np.int64)
        self.sum_thickness = np.zeros(n_nodes)
        self.sum_deposit = np.zeros(n_nodes)
        self.earliest = np.full(n_nodes, np.inf)
        self.n_ok = 0

    def add(self, run):
        self.count += run["max_thickness"] > self.threshold
        self.sum_thickness += run["max_thickness"]
        self.sum_deposit += run["deposit"]
        arrival = np.where(np.isnan(run["arrival_time"]), np.inf, run["arrival_time"])
        np.minimum(self.earliest, arrival, out=self.earliest)
        self.n_ok += 1


def _quantiles(folder, ok_runs, n_nodes, block_bytes):
    """Exact per-node quantiles over stored runs, ``block_bytes`` of memory at a time."""
    p90 = np.full(n_nodes, np.nan)
    median = np.full(n_nodes, np.nan)
    if not ok_runs:
        return p90, median
    block = max(1, int(block_bytes // (16 * len(ok_runs))))
    for start in range(0, n_nodes, block):
        stop = min(n_nodes, start + block)
        thick = np.empty((len(ok_runs), stop - start))
        arrive = np.empty_like(thick)
        for i, k in enumerate(ok_runs):
            run = load_run(folder, k)
            thick[i] = run["max_thickness"][start:stop]
            arrive[i] = run["arrival_time"][start:stop]
        p90[start:stop] = np.quantile(thick, 0.9, axis=0)
        arrive = np.where(np.isnan(arrive), np.inf, arrive)
        with np.errstate(invalid="ignore"):
            m = np.quantile(arrive, 0.5, axis=0)
        median[start:stop] = np.where(np.isfinite(m), m, np.nan)
    return p90, median


class EnsembleResult:
    """What :func:`run_ensemble` gives back.

    Attributes
    ----------
    maps : dict
        Name (:data:`MAPS`) -> float64 node array.
    parameters : list of dict
        Every run's varied parameters.
    failed : list of dict
        ``run``, ``params``, ``attempts``, ``error`` of each run that failed
        twice.
    n_ok, n_resumed, n_run : int
        Runs that finished, that were found stored, that ran now.
    attempts : dict
        Run -> attempts made now (1, or 2 after a retry).
    timing : dict
        Wall times: ``total``, ``warm_up`` (per worker), ``run_wall`` (the
        runs' own time, summed), ``per_run_overhead``.
    files : list of pathlib.Path
        The products written.
    """

    def __init__(self, **kwargs):
        self.__dict__.update(kwargs)


# --------------------------------------------------------------- driver
def _client(scheduler, workers):
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError, ValueError, TypeError) as error:
            raise OSError(f"scheduler: cannot connect to {scheduler!r}: "
                          f"{' '.join(str(error).split())}") from None
    # the workers import this package from where the driver does (a checkout
    # not installed included): its folder goes first on their PYTHONPATH
    root = str(Path(__file__).resolve().parents[2])
    path = os.environ.get("PYTHONPATH", "")
    env = {"PYTHONPATH": root + (os.pathsep + path if path else ""),
           "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, env=env)
    return Client(cluster), cluster


def _error_text(error):
    return " ".join(f"{type(error).__name__}: {error}".split())


def run_ensemble(ensemble, output=None, scheduler=None, workers=None, serial=False,
                 progress=True, block_bytes=256 * 2**20, write=True):
    """Run every member of an ensemble and reduce them to hazard maps.

    Parameters
    ----------
    ensemble : Ensemble or str or os.PathLike
        An :class:`~landlab_lava.ensemble.Ensemble` or its file.
    output : str or os.PathLike, optional
        The folder of the products (default: the file's ``output``).
        Runs are stored in ``<output>/runs/``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); by
        default a ``LocalCluster`` of ``workers`` processes is started (and
        closed at the end). Workers of a remote cluster need landlab-lava
        installed, and the base scene's files at the same paths.
    workers : int, optional
        Processes of the LocalCluster (default 2; ignored with ``scheduler``).
    serial : bool, optional
        Run in this process, without Dask (the same results, bit for bit).
    progress : bool, optional
        Show a progress bar over runs (tqdm).
    block_bytes : int, optional
        Memory bound of the quantile pass.
    write : bool, optional
        Write the netCDF file, GeoTIFFs and PNG maps.

    Returns
    -------
    EnsembleResult
    """
    from .spec import Ensemble, EnsembleError
    from ..scenes.files import SceneError, build_scene, load_scene

    start = time.perf_counter()
    if not isinstance(ensemble, Ensemble):
        ensemble = Ensemble(ensemble)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    output = Path(output) if output is not None else ensemble.output
    params = ensemble.parameters()
    # check the base scene and the first run's scene here, before any work (vent
    # positions from a zone or a probability raster: against the DEM, below)
    try:
        base = load_scene(ensemble.base)
    except SceneError as error:
        raise EnsembleError(f"{ensemble.file}: base: {error}") from None
    _check_values(ensemble, params, build_scene)  # each entry alone on the base scene
    if params:
        try:
            build_scene(ensemble.base, ensemble.scene_data(_fixed(ensemble, params[0])))
        except SceneError as error:
            raise EnsembleError(f"{ensemble.file}: run 0 "
                                f"{json.dumps(_fixed(ensemble, params[0]))}: {error}") from None
    grid = base["grid"]
    ensemble.bind_grid(grid)
    params = ensemble.parameters()  # with the probability rasters bound
    _check_positions(ensemble, params, grid)
    runs_folder = output / "runs"
    runs_folder.mkdir(parents=True, exist_ok=True)

    n = ensemble.runs
    stored = {}
    for k in range(n):
        if _run_path(runs_folder, k).is_file():
            found = load_run(runs_folder, k, params[k])
            if found is not None:
                stored[k] = found["wall"]
    todo = [k for k in range(n) if k not in stored]

    reducer = _Reducer(grid.number_of_nodes, ensemble.threshold)
    status = {k: "ok" for k in stored}
    failed = {}
    next_k = [0]

    def advance():  # reduce every run now possible, in run order
        while next_k[0] < n and next_k[0] in status:
            k = next_k[0]
            if status[k] == "ok":
                reducer.add(load_run(runs_folder, k))
            next_k[0] += 1

    from tqdm import tqdm

    bar = tqdm(total=n, initial=len(stored), desc=ensemble.path.stem, unit="run",
               disable=not progress, dynamic_ncols=True)
    advance()
    walls = dict(stored)
    warm = {}
    run_start = time.perf_counter()
    base_path = str(ensemble.base)

    attempts = {}

    def finished(k, result):
        store_run(runs_folder, result)
        walls[k] = result["wall"]
        status[k] = "ok"
        bar.update(1)
        advance()

    def failure(k, attempts, error):
        failed[k] = {"run": k, "params": params[k], "attempts": attempts,
                     "error": _error_text(error)}
        status[k] = "failed"
        bar.update(1)
        advance()

    try:
        if serial:
            if todo:
                warm["this process"] = warm_up()
            run_start = time.perf_counter()
            for k in todo:
                for attempt in (1, 2):
                    attempts[k] = attempt
                    try:
                        result = run_member(base_path, ensemble.scene_data(params[k]),
                                            params[k], k)
                    except Exception as error:  # noqa: BLE001 - reported in the table
                        if attempt == 2:
                            failure(k, 2, error)
                    else:
                        finished(k, result)
                        break
        elif todo:
            from distributed import as_completed

            client, cluster = _client(scheduler, workers or 2)
            try:
                try:
                    client.register_plugin(WarmUpPlugin())
                    info = client.run(_worker_info)
                except Exception as error:  # noqa: BLE001 - say what to do, in one line
                    raise OSError(
                        "scheduler: its workers cannot run landlab-lava (install it on "
                        f"them, with the same version): {_error_text(error)}") from None
                if not info:
                    raise OSError(f"scheduler {scheduler!r}: has no workers")
                warm = {w: i["warm_up_s"] for w, i in info.items()}
                modules = sorted({i["module"] for i in info.values()})
                run_start = time.perf_counter()
                futures = {}
                for k in todo:
                    future = client.submit(run_member, base_path,
                                           ensemble.scene_data(params[k]), params[k], k,
                                           key=f"lava-run-{k}-{uuid.uuid4().hex[:8]}",
                                           pure=False)
                    futures[future] = (k, 1)
                    attempts[k] = 1
                pending = as_completed(list(futures))
                for future in pending:
                    k, attempt = futures.pop(future)
                    if future.status == "finished":
                        finished(k, future.result())
                    else:
                        error = future.exception()
                        if attempt == 1:  # retry once, as a new task
                            again = client.submit(
                                run_member, base_path, ensemble.scene_data(params[k]),
                                params[k], k, key=f"lava-run-{k}-retry-{uuid.uuid4().hex[:8]}",
                                pure=False)
                            futures[again] = (k, 2)
                            attempts[k] = 2
                            pending.add(again)
                        else:
                            failure(k, 2, error)
                    future.release()
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    finally:
        bar.close()
    run_time = time.perf_counter() - run_start

    ok_runs = [k for k in range(n) if status.get(k) == "ok"]
    p90, median = _quantiles(runs_folder, ok_runs, grid.number_of_nodes, block_bytes)
    m = reducer.n_ok
    with np.errstate(invalid="ignore", divide="ignore"):
        maps = {
            "probability": reducer.count / m if m else np.full(grid.number_of_nodes, np.nan),
            "mean_thickness": reducer.sum_thickness / m if m else np.full(
                grid.number_of_nodes, np.nan),
            "p90_thickness": p90,
            "mean_deposit": reducer.sum_deposit / m if m else np.full(
                grid.number_of_nodes, np.nan),
            "earliest_arrival": np.where(np.isfinite(reducer.earliest), reducer.earliest,
                                         np.nan),
            "median_arrival": median,
        }
    ran = [k for k in todo if status.get(k) == "ok"]
    if serial or not todo:
        import landlab_lava

        modules = [landlab_lava.__file__]
    run_wall = float(sum(walls[k] for k in ran))
    n_workers = max(1, len(warm)) if not serial else 1
    overhead = ((run_time * n_workers - run_wall) / len(ran)) if ran else float("nan")
    timing = {"total": time.perf_counter() - start, "runs": run_time, "warm_up": warm,
              "run_wall": run_wall, "per_run_overhead": overhead, "workers": n_workers,
              "worker_modules": modules}
    result = EnsembleResult(
        maps=maps, parameters=params, failed=[failed[k] for k in sorted(failed)],
        n_ok=m, n_resumed=len(stored), n_run=len(ran), timing=timing, files=[],
        attempts=attempts,
        grid=grid, ensemble=ensemble, output=output)
    if write:
        from .products import write_products

        result.files = write_products(result)
    return result


def _fixed(ensemble, params):
    """A run's parameters without the vent positions drawn from a zone or a raster."""
    drawn = {e.key for e in ensemble.entries if e.kind in ("zone", "probability")}
    return {key: value for key, value in params.items() if key not in drawn}


def _extremes(entry):
    """The values of an entry a run may take, or its bounds (a distribution)."""
    if entry.kind in ("list", "choice", "range"):
        return list(entry.values)
    if entry.kind in ("uniform", "loguniform"):
        return list(entry.values)
    if entry.kind == "curve" and not isinstance(entry.scale, float):
        return [[[t, f * scale] for t, f in entry.values] for scale in _extremes(entry.scale)]
    return []  # normal: unbounded; zone, probability: checked by _check_positions


def _check_values(ensemble, params, build_scene):
    """Build the scene (not run it) with each value, or each bound, of each entry."""
    from .spec import EnsembleError
    from ..scenes.files import SceneError

    if not params:
        return
    for entry in ensemble.entries:
        seen = []
        for value in _extremes(entry):
            if value in seen:
                continue
            seen.append(value)
            trial = {entry.key: value}
            try:
                build_scene(ensemble.base, ensemble.scene_data(trial))
            except SceneError as error:
                raise EnsembleError(f"{ensemble.file}: [vary] {entry.key} = {value!r}: "
                                    f"{error}") from None


def _check_positions(ensemble, params, grid):
    """Numbers given for vent 1's position must lie on the DEM."""
    from .spec import EnsembleError

    x0, y0 = float(grid.x_of_node.min()), float(grid.y_of_node.min())
    x1, y1 = float(grid.x_of_node.max()), float(grid.y_of_node.max())
    crs = ensemble.base_data["vents"][0].get("crs") if ensemble.base_data.get("vents") else None
    for entry in ensemble.entries:
        axis = {"vents.1.x": "x", "vents.1.y": "y", "vent": "xy"}.get(entry.target)
        if axis is None or (crs is not None and entry.target != "vent"):
            continue
        for k, p in enumerate(params):
            value = p[entry.key]
            xy = value if axis == "xy" else ([value, None] if axis == "x" else [None, value])
            for v, low, high, name in ((xy[0], x0, x1, "x"), (xy[1], y0, y1, "y")):
                if v is None:
                    continue
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                        low <= v <= high):
                    raise EnsembleError(
                        f"{ensemble.file}: [vary] {entry.key} gives run {k} a vent {name} of "
                        f"{v!r}, outside the DEM's nodes [{low:g}, {high:g}] m")
