"""A netCDF time series of the lava fields, safe to interrupt.

Files
-----
``<stem>.nc``
    The node fields of :class:`~landlab_lava.LavaFlow` (those of its
    ``_info`` that are on the grid, or the ``fields`` asked for), one slice
    per :meth:`NetCDFWriter.write`, on dims ``(time, y, x)``, with the
    coordinates ``time`` (``seconds since`` the start of the run: the
    ``start_date`` given, else a nominal 1970-01-01, see :data:`NOMINAL_START`),
    ``y`` and ``x`` (m, the node positions). Each variable has ``units`` and ``long_name``
    (the ``doc`` of ``_info``), and ``standard_name`` where CF has one. The
    file also carries Landlab's description of the raster (``shape``,
    ``xy_spacing``, ``xy_of_lower_left``, ``status_at_node`` and the global
    attribute ``grid_type``), so ``landlab.io.netcdf.from_netcdf`` rebuilds
    the grid, its node status included, from it.
``<stem>_final.nc``
    (``final=True``, the default) the grid and the fields of the latest
    slice in Landlab's own layout (``landlab.io.netcdf.to_netcdf``), read
    back whole by ``landlab.io.netcdf.from_netcdf``. Landlab's reader does
    not read a time series, so this is how a Landlab user gets the state
    back. Rewritten after each slice under a temporary name, then renamed.

CF-1.8
------
Both files follow CF-1.8 (checked in the tests with the IOOS
``compliance-checker``, ``--test cf:1.8``): ``Conventions = "CF-1.8"``;
``time`` in ``seconds since <start>`` with ``standard_name = "time"``;
units CF knows (``degC`` is written ``degree_Celsius``, :data:`CF_UNITS`);
``_FillValue`` (NaN) on the float fields; ``standard_name`` where CF has
one (:data:`STANDARD_NAMES`); and, for a grid with a CRS (``grid.georef``,
:mod:`landlab_lava.io.georef`), a ``spatial_ref`` variable with the CF
grid-mapping attributes of ``pyproj.CRS.to_cf()`` (``crs_wkt`` included)
named by each field's ``grid_mapping``. In ``<stem>_final.nc`` the fields
are on Landlab's ``(time, node)`` with the auxiliary coordinates
``x_of_node`` and ``y_of_node``. Read the series with :func:`open_output`
(times as seconds); ``xarray.open_dataset`` decodes them to dates.
``<stem>_particles.nc``
    (``particles=True``) the particle snapshots, as a contiguous list of
    observations: every variable of :attr:`LavaFlow.particles` on the one
    growing dimension ``obs``, with ``slice`` (the index of the time slice
    in ``<stem>.nc``), ``time`` (s) and ``particle_id`` (the particle's
    lasting identity) beside them; booleans are stored as bytes 0/1.
    :func:`open_particles` gives one slice as the :class:`xarray.Dataset`
    of :attr:`LavaFlow.particles`.

Safety
------
The files are netCDF classic (``NETCDF3_64BIT_OFFSET``), appended along
their one unlimited dimension. A file is first made complete, header and
all, under a temporary name and renamed into place, so it opens from the
first moment. A slice is written as: the data variables, then the ``time``
coordinate, then ``sync()`` (the record count in the header moves only on
a sync, and only after the data), then the scalar ``complete_slices`` (and
``complete_obs`` for particles) set to the new count, then ``sync()``
again. A process killed at any moment (SIGKILL included) leaves files that
open with :func:`xarray.open_dataset` and hold every complete slice;
:func:`open_output` and :func:`open_particles` read them trimmed to the
slices that ``complete_slices`` vouches for. Temporary files carry the
writer's process id in their name; a writer removes those of dead processes
when it creates its files.

A write that fails (disk full, file too large, no permission) raises one
:class:`OutputError` (an ``OSError``) naming the file, after closing the
files it had open without touching what they hold, so the interpreter never
crashes on half-closed netCDF handles; the component's state is untouched
and can be written elsewhere (a new writer, or a checkpoint). A writer
opened with :meth:`NetCDFWriter.reopen` appends to the files of an earlier,
interrupted run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .maps import (FIELD_ATTRS, _check_raster, _coordinates, _field_attrs, _node_array,
                   _safe_write, remove_stale_temporaries)

__all__ = [
    "NetCDFWriter",
    "OutputError",
    "open_output",
    "open_particles",
    "sibling_paths",
    "STANDARD_NAMES",
    "CF_UNITS",
    "NOMINAL_START",
    "time_units",
]

#: CF standard names of the node fields that have one.
STANDARD_NAMES = {"topographic__elevation": "surface_altitude"}

#: Units written in CF (UDUNITS) spelling instead of the component's.
CF_UNITS = {"degC": "degree_Celsius", "deg C": "degree_Celsius", "K": "K", "-": "1"}

#: The reference date of ``time`` when the run gives none: time 0 is the
#: start of the run; the date itself is nominal.
NOMINAL_START = "1970-01-01 00:00:00"

#: The name of the grid-mapping variable.
GRID_MAPPING = "spatial_ref"

#: The netCDF format of every file written here (classic, 64-bit offsets).
FORMAT = "NETCDF3_64BIT_OFFSET"

#: netCDF classic types for the dtypes a field or particle variable may have.
_CLASSIC_TYPES = {
    np.dtype("float64"): "f8",
    np.dtype("float32"): "f4",
    np.dtype("int32"): "i4",
    np.dtype("int16"): "i2",
    np.dtype("int8"): "i1",
}

_INT32_MAX = np.iinfo(np.int32).max


class OutputError(OSError):
    """A file of the output could not be written; the message names it."""


def _describe_failure(path, error):
    """``cannot write PATH: reason (N MB free on its disk)``."""
    import shutil

    reason = getattr(error, "strerror", None) or " ".join(str(error).split()) or (
        type(error).__name__)
    try:
        free = shutil.disk_usage(Path(path).parent).free
        room = f"; {free / 1e6:.3g} MB free on its disk"
    except OSError:
        room = ""
    return f"cannot write {str(path)!r}: {reason} (is the disk full?{room})"


def _forget(handle):
    """Drop a netCDF4 handle whose write failed without closing it.

    netCDF-C's ``nc_close`` of a classic file after a failed write crashes
    the interpreter (a segmentation fault, seen with netCDF4 1.7.5 when a
    file reaches the file-size limit); what the file held at its last
    ``sync`` is on disk already, so the handle is left open (its descriptor
    is freed at exit) and marked closed for netCDF4's finaliser.
    """
    if handle is None:
        return
    try:
        handle._isopen = 0
    except AttributeError:
        pass


def _close_quietly(handle):
    """Close a netCDF4 handle whatever state a failed write left it in.

    netCDF4 marks a dataset closed only when ``nc_close`` succeeds; after a
    failed one, its finaliser would close the freed file again and crash
    the interpreter (a segmentation fault at exit). The mark is set here
    either way. Returns the error of the close, or None.
    """
    if handle is None:
        return None
    try:
        if handle.isopen():
            handle.close()
    except Exception as error:  # noqa: BLE001 - reported by the caller
        try:
            handle._isopen = 0
        except AttributeError:
            pass
        return error
    return None


def sibling_paths(path):
    """The files a :class:`NetCDFWriter` writes for the series ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The time-series file, e.g. ``out/run.nc``.

    Returns
    -------
    dict of pathlib.Path
        ``{"series": out/run.nc, "final": out/run_final.nc,
        "particles": out/run_particles.nc}``.

    Examples
    --------
    >>> from landlab_lava.io.netcdf import sibling_paths
    >>> sorted(p.name for p in sibling_paths("out/run.nc").values())
    ['run.nc', 'run_final.nc', 'run_particles.nc']
    """
    path = Path(path)
    return {
        "series": path,
        "final": path.with_name(f"{path.stem}_final{path.suffix}"),
        "particles": path.with_name(f"{path.stem}_particles{path.suffix}"),
    }


def _classic_dtype(values, name):
    """The array as a dtype netCDF classic stores, and its type code."""
    values = np.asarray(values)
    if values.dtype == bool:
        values = values.astype(np.int8)
    elif values.dtype.kind in "iu":
        if values.size and (values.min() < -_INT32_MAX or values.max() > _INT32_MAX):
            raise ValueError(f"{name}: integer values beyond 32 bits cannot be stored")
        if values.dtype not in _CLASSIC_TYPES:
            values = values.astype(np.int32)
    elif values.dtype not in _CLASSIC_TYPES:
        values = values.astype(np.float64)
    return values, _CLASSIC_TYPES[values.dtype]


def _fill_value(code):
    return np.nan if code[0] == "f" else None


def time_units(start_date=None):
    """CF units of the time coordinate: ``seconds since`` the run's start.

    Parameters
    ----------
    start_date : str, datetime.datetime or None
        The date and time of the start of the run (time 0), ISO 8601
        (``"2021-09-19T14:10:00"``, UTC unless it says otherwise); None for
        :data:`NOMINAL_START`.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If ``start_date`` is not a date.

    Examples
    --------
    >>> time_units()
    'seconds since 1970-01-01 00:00:00'
    >>> time_units("2021-09-19T14:10")
    'seconds since 2021-09-19 14:10:00'
    >>> time_units("2021-09-19T16:10:00+02:00")
    'seconds since 2021-09-19 14:10:00'
    """
    import datetime as _dt

    if start_date is None:
        return f"seconds since {NOMINAL_START}"
    when = start_date
    if isinstance(when, str):
        try:
            when = _dt.datetime.fromisoformat(when.strip().replace("Z", "+00:00"))
        except ValueError:
            raise ValueError(f"start_date: expected an ISO 8601 date and time such as "
                             f"'2021-09-19T14:10:00', got {start_date!r}") from None
    elif isinstance(when, _dt.date) and not isinstance(when, _dt.datetime):
        when = _dt.datetime(when.year, when.month, when.day)
    if not isinstance(when, _dt.datetime):
        raise ValueError(f"start_date: expected a date, got {start_date!r}")
    if when.tzinfo is not None:
        when = when.astimezone(_dt.timezone.utc).replace(tzinfo=None)
    return f"seconds since {when:%Y-%m-%d %H:%M:%S}"


def _time_attrs(units, start_date):
    origin = ("the start of the run" if start_date is not None
              else "the start of the run (the date is nominal: none was given)")
    return {"units": units, "standard_name": "time", "axis": "T", "calendar": "standard",
            "long_name": f"simulated time since {origin}"}


def _cf_units(units):
    return CF_UNITS.get(units, units)


def _grid_mapping(grid):
    """CF grid-mapping attributes of the grid's CRS, or None without one."""
    from .georef import get_georef

    georef = get_georef(grid)
    if georef is None or georef.crs is None:
        return None
    crs = georef.pyproj_crs
    attrs = {k: v for k, v in crs.to_cf().items() if v is not None}
    attrs.setdefault("crs_wkt", crs.to_wkt())
    attrs["spatial_ref"] = attrs["crs_wkt"]  # the name GDAL reads
    attrs["long_name"] = f"coordinate reference system: {georef.crs_name}"
    return attrs


def _landlab_attrs():
    """long_name of the variables of Landlab's raster description."""
    return {"shape": "number of node rows and columns of the raster grid",
            "xy_spacing": "node spacing along x and y (m)",
            "xy_of_lower_left": "x and y of the lower-left node (m)"}


class NetCDFWriter:
    """Append the lava fields to a netCDF time series, one slice per call.

    See the module's documentation for the files and their layout. The
    files are created at the first :meth:`write` (a file already at
    ``path`` is replaced then), so the fields need only exist by then.

    Parameters
    ----------
    path : str or os.PathLike
        The time-series file (``.nc``); its folder must exist.
    grid : landlab.RasterModelGrid
        The grid whose node fields are written.
    fields : iterable of str, optional
        Node fields to write; by default those of the component's ``_info``
        with ``mapping == "node"`` that are on the grid at the first write.
    particles : bool, optional
        Also write the particle snapshots to ``<stem>_particles.nc``.
    attrs : dict, optional
        Extra global attributes of the files (strings or numbers).
    final : bool, optional
        Keep ``<stem>_final.nc``, the latest slice in Landlab's layout,
        for ``landlab.io.netcdf.from_netcdf`` (default True).
    start_date : str or datetime.datetime, optional
        The date and time of time 0 (ISO 8601, UTC unless it says); the
        time coordinate is ``seconds since`` it (:func:`time_units`).

    Attributes
    ----------
    path, final_path, particles_path : pathlib.Path
        The files (``particles_path``/``final_path`` are None if not
        written).
    n_slices : int
        Slices written so far.
    fields : list of str or None
        The fields written (None until the first write, if not given).

    Examples
    --------
    >>> import os, tempfile
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava import LavaFlow
    >>> from landlab_lava.io.netcdf import NetCDFWriter, open_output
    >>> grid = RasterModelGrid((6, 7), xy_spacing=2.0)
    >>> z = grid.add_zeros("topographic__elevation", at="node")
    >>> lava = LavaFlow(grid, particle_spacing=1.0)
    >>> folder = tempfile.mkdtemp()
    >>> with NetCDFWriter(os.path.join(folder, "run.nc"), grid) as writer:
    ...     writer.write(lava)
    ...     lava.run_one_step(0.01)
    ...     writer.write(lava)
    >>> with open_output(os.path.join(folder, "run.nc")) as ds:
    ...     print(dict(ds["lava__thickness"].sizes), ds["time"].values)
    {'time': 2, 'y': 6, 'x': 7} [0.   0.01]
    """

    def __init__(self, path, grid, fields=None, particles=False, attrs=None, final=True,
                 start_date=None):
        shape = getattr(grid, "shape", None)
        if shape is None or len(shape) != 2:
            raise ValueError("grid: expected a landlab RasterModelGrid")
        paths = sibling_paths(path)
        self.path = paths["series"]
        if not self.path.parent.is_dir():
            raise ValueError(f"path: the folder {str(self.path.parent)!r} does not exist")
        if not isinstance(particles, bool):
            raise ValueError(f"particles: expected True or False, got {particles!r}")
        if not isinstance(final, bool):
            raise ValueError(f"final: expected True or False, got {final!r}")
        if fields is not None:
            fields = [fields] if isinstance(fields, str) else list(dict.fromkeys(fields))
            if not fields:
                raise ValueError("fields: expected at least one field name")
            for name in fields:
                if not isinstance(name, str):
                    raise ValueError(f"fields: expected names of node fields, got {name!r}")
        attrs = dict(attrs or {})
        for key, value in attrs.items():
            if not isinstance(key, str) or not isinstance(value, (str, int, float)) or (
                    isinstance(value, bool)):
                raise ValueError(f"attrs: {key!r} must be a string or a number, got {value!r}")
        self.time_units = time_units(start_date)
        self._start_date = start_date
        self.grid = grid
        self.fields = fields
        self.attrs = attrs
        self.final_path = paths["final"] if final else None
        self.particles_path = paths["particles"] if particles else None
        self.n_slices = 0
        self._n_obs = 0
        self._series = None
        self._particles = None
        self._particle_vars = None
        self._info = {}
        self._last_time = None
        self._failure = None

    @classmethod
    def reopen(cls, path, grid, attrs=None, final=True):
        """A writer that appends to the files an earlier writer left at
        ``path`` (an interrupted run being resumed), after its last complete
        slice.

        Parameters
        ----------
        path : str or os.PathLike
            The time-series file; its particle file beside it is appended to
            as well if it exists.
        grid : landlab.RasterModelGrid
            The grid, of the series' shape.
        attrs, final
            As for the constructor.

        Raises
        ------
        ValueError
            If there is no series at ``path`` or it does not fit ``grid``.
        OutputError
            If a file cannot be opened for writing.
        """
        import netCDF4

        paths = sibling_paths(path)
        series_path = paths["series"]
        if not series_path.is_file():
            raise ValueError(f"path: no time series {str(series_path)!r} to append to")
        writer = cls(series_path, grid, fields=["topographic__elevation"],
                     particles=paths["particles"].is_file(), attrs=attrs, final=final)
        remove_stale_temporaries([p for p in paths.values()])
        try:
            handle = netCDF4.Dataset(series_path, "a")
        except OSError as error:
            raise OutputError(_describe_failure(series_path, error)) from None
        writer._series = handle
        fields = [name for name, v in handle.variables.items()
                  if v.dimensions == ("time", "y", "x")]
        shape = (handle.dimensions["y"].size, handle.dimensions["x"].size)
        if not fields or shape != tuple(grid.shape) or "complete_slices" not in handle.variables:
            writer._abandon()
            raise ValueError(f"path: {str(series_path)!r} is not a time series of a grid of "
                             f"shape {tuple(grid.shape)}")
        writer.fields = fields
        writer.n_slices = int(handle["complete_slices"].getValue())
        if writer.n_slices:
            writer._last_time = float(handle["time"][writer.n_slices - 1])
        if writer.particles_path is not None:
            try:
                particles = netCDF4.Dataset(writer.particles_path, "a")
            except OSError as error:
                writer._abandon()
                raise OutputError(_describe_failure(writer.particles_path, error)) from None
            writer._particles = particles
            complete = int(particles["complete_obs"].getValue())
            slices = np.asarray(particles["slice"][:complete])
            # observations of a slice the series does not vouch for are dropped
            writer._n_obs = int(np.searchsorted(slices, writer.n_slices))
            writer._particle_vars = {name: None for name, v in particles.variables.items()
                                     if v.dimensions == ("obs",)}
        return writer

    # ------------------------------------------------------------ context
    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:  # the error in flight is the one to report
            self._abandon()

    def close(self):
        """Close the files (a later :meth:`write` is an error).

        Raises
        ------
        OutputError
            If a file cannot be flushed to its disk (all are closed anyway).
        """
        failed = None
        for path, handle in ((self.path, self._series),
                             (self.particles_path, self._particles)):
            if handle is not None and handle.isopen():
                try:  # a flush that fails leaves the file as its last sync did
                    handle.sync()
                except RuntimeError as error:
                    _forget(handle)
                    if failed is None:
                        failed = (path, error)
                    continue
            error = _close_quietly(handle)
            if error is not None and failed is None:
                failed = (path, error)
        already = getattr(self, "_closed", False)
        self._closed = True
        if failed is not None and not already and self._failure is None:
            self._failure = _describe_failure(*failed)
            raise OutputError(self._failure) from None

    def _abandon(self):
        """Close every file without raising (after an error elsewhere); a
        file whose flush fails is left as its last sync wrote it."""
        for handle in (self._series, self._particles):
            if handle is not None and handle.isopen():
                try:
                    handle.sync()
                except RuntimeError:
                    _forget(handle)
                    continue
            _close_quietly(handle)
        self._closed = True

    def _guarded(self, path, function, *args):
        """Call ``function(*args)``; a failure to write ``path`` closes the
        files and becomes one :class:`OutputError` naming it."""
        try:
            return function(*args)
        except (OSError, RuntimeError) as error:
            if isinstance(error, OutputError):
                raise
            self._failure = _describe_failure(path, error) + (
                f"; {str(self.path)!r} keeps its {self.n_slices} complete slices"
                if self.n_slices else "")
            # the files hold what their last sync wrote; closing them could
            # crash netCDF-C on the failing disk (see _forget)
            _forget(self._series)
            _forget(self._particles)
            self._closed = True
            raise OutputError(self._failure) from None

    # ------------------------------------------------------------- writing
    def write(self, lava):
        """Append one time slice: the node fields now, at ``lava.time``.

        Parameters
        ----------
        lava : LavaFlow
            The component; read: ``time``, ``_info`` (units, long names,
            default fields) and, with ``particles=True``, ``particles``.

        Raises
        ------
        ValueError
            If ``lava.time`` is not after the last slice's time, or a field
            is not a node field of the grid.
        """
        if self._failure is not None:
            raise ValueError(f"write: the writer stopped at an earlier failure "
                             f"({self._failure}); write to a new writer elsewhere")
        if getattr(self, "_closed", False):
            raise ValueError("write: the writer is closed")
        time = float(lava.time)
        if not np.isfinite(time):
            raise ValueError(f"lava.time must be finite, got {time!r}")
        if self._last_time is not None and not time > self._last_time:
            raise ValueError(
                f"lava.time ({time} s) must be after the last slice's time "
                f"({self._last_time} s)")
        if self._series is None:
            self._guarded(self.path, self._create, lava)
        values = {}
        for name in self.fields:
            if name not in self.grid.at_node:
                raise ValueError(f"fields: {name!r} is no longer a node field of the grid")
            values[name] = np.asarray(self.grid.at_node[name]).reshape(self.grid.shape)
        snapshot = lava.particles if self._particles is not None else None

        # Particles first, so that a slice the series holds has its particles.
        if snapshot is not None:
            self._guarded(self.particles_path, self._write_particles, snapshot, time)
        self._guarded(self.path, self._write_slice, values, time)
        self.n_slices += 1
        self._last_time = time
        if self.final_path is not None:
            self._guarded(self.final_path, self._write_final, time)

    def _write_slice(self, values, time):
        k = self.n_slices
        series = self._series
        for name, array in values.items():
            series[name][k, :, :] = _classic_dtype(array, name)[0]
        series["time"][k] = time
        series.sync()
        series["complete_slices"].assignValue(k + 1)
        series.sync()

    def _create(self, lava):
        import netCDF4

        grid = self.grid
        info = dict(getattr(type(lava), "_info", None) or getattr(lava, "_info", {}) or {})
        self._info = info
        if self.fields is None:
            self.fields = [
                name for name, meta in info.items()
                if meta.get("mapping", "node") == "node" and name in grid.at_node
            ]
            if not self.fields:
                raise ValueError("fields: none of the component's node fields is on the grid")
        for name in self.fields:
            if name not in grid.at_node:
                raise ValueError(
                    f"fields: {name!r} is not a node field of the grid "
                    f"(it has {sorted(grid.at_node.keys())})")

        remove_stale_temporaries(
            [p for p in (self.path, self.final_path, self.particles_path) if p is not None])
        x, y = _coordinates(grid)
        global_attrs = {
            "Conventions": "CF-1.8",
            "title": "landlab-lava time series of node fields",
            "source": "landlab-lava",
            "history": "written by landlab_lava.io.netcdf.NetCDFWriter",
            "grid_type": "uniform_rectilinear",
            "layout": "node fields on (time, y, x); complete_slices counts the "
                      "slices fully written (read with landlab_lava.io.netcdf.open_output)",
            **self.attrs,
        }

        def build(handle):
            handle.setncatts(global_attrs)
            handle.createDimension("time", None)
            handle.createDimension("y", y.size)
            handle.createDimension("x", x.size)
            handle.createDimension("dim", 2)
            handle.createDimension("node", grid.number_of_nodes)
            t = handle.createVariable("time", "f8", ("time",))
            t.setncatts(_time_attrs(self.time_units, self._start_date))
            mapping = _grid_mapping(grid)
            if mapping is not None:
                crs = handle.createVariable(GRID_MAPPING, "i4", ())
                crs.setncatts(mapping)
                crs.assignValue(0)
            for name, values, axis in (("x", x, "X"), ("y", y, "Y")):
                v = handle.createVariable(name, "f8", (name,))
                v.setncatts({"units": "m", "axis": axis,
                             "standard_name": f"projection_{name}_coordinate",
                             "long_name": f"{name} of node"})
                v[:] = values
            for name in self.fields:
                sample = np.asarray(grid.at_node[name])
                code = _classic_dtype(sample[:1], name)[1]
                v = handle.createVariable(name, code, ("time", "y", "x"),
                                          fill_value=_fill_value(code))
                v.setncatts(self._field_attrs(name))
                if mapping is not None:
                    v.grid_mapping = GRID_MAPPING
            # Landlab's description of the raster (landlab.io.netcdf.from_netcdf).
            landlab = {
                "shape": ("i4", np.asarray(grid.shape, dtype=np.int32)),
                "xy_spacing": ("f8", np.asarray([grid.dx, grid.dy], dtype=float)),
                "xy_of_lower_left": ("f8", np.asarray(grid.xy_of_lower_left, dtype=float)),
            }
            for name, (code, values) in landlab.items():
                v = handle.createVariable(name, code, ("dim",))
                v.long_name = _landlab_attrs()[name]
                v[:] = values
            status = handle.createVariable("status_at_node", "i1", ("node",))
            status.long_name = "Landlab node status (0 core, 1 fixed value, 4 closed, ...)"
            status[:] = np.asarray(grid.status_at_node, dtype=np.int8)
            done = handle.createVariable("complete_slices", "i4", ())
            done.long_name = "number of time slices completely written"
            done.assignValue(0)

        self._series = _create_then_open(self.path, build, netCDF4)
        if self.particles_path is not None:
            self._particle_vars = self._particle_layout(lava.particles)

            def build_particles(handle):
                handle.setncatts({
                    "Conventions": "CF-1.8",
                    "title": "landlab-lava particle snapshots",
                    "source": "landlab-lava",
                    "history": "written by landlab_lava.io.netcdf.NetCDFWriter",
                    "layout": "contiguous list of observations on dim obs; slice is the "
                              "index of the time slice in the series file; complete_obs "
                              "counts the observations of complete slices (read with "
                              "landlab_lava.io.netcdf.open_particles)",
                    "series_file": self.path.name,
                    **self.attrs,
                })
                handle.createDimension("obs", None)
                for name, (code, attrs) in self._particle_vars.items():
                    v = handle.createVariable(name, code, ("obs",), fill_value=_fill_value(code))
                    v.setncatts(attrs)
                for name, text in (("complete_slices", "number of complete time slices"),
                                   ("complete_obs", "number of observations of the "
                                                    "complete time slices")):
                    v = handle.createVariable(name, "i4", ())
                    v.long_name = text
                    v.assignValue(0)

            self._particles = _create_then_open(self.particles_path, build_particles, netCDF4)

    def _field_attrs(self, name):
        attrs = _field_attrs(self.grid, name, self._info or FIELD_ATTRS)
        attrs["units"] = _cf_units(attrs["units"])
        if name in STANDARD_NAMES:
            attrs["standard_name"] = STANDARD_NAMES[name]
        return attrs

    def _particle_layout(self, snapshot):
        layout = {
            "slice": ("i4", {"long_name": "index of the time slice in the series file"}),
            "time": ("f8", _time_attrs(self.time_units, self._start_date)),
            "particle_id": ("i4", {"long_name": "lasting identity of the particle"}),
        }
        for name, var in snapshot.data_vars.items():
            if var.dims != ("particle",):
                continue
            code = _classic_dtype(var.values[:0], name)[1]
            attrs = {k: v for k, v in var.attrs.items() if isinstance(v, (str, int, float))}
            attrs.setdefault("long_name", f"{name.replace('_', ' ')} of the particle")
            if "units" in attrs:
                attrs["units"] = _cf_units(attrs["units"])
            if var.dtype == bool:
                attrs.update({"flag_values": np.array([0, 1], dtype=np.int8),
                              "flag_meanings": "false true"})
            layout[name] = (code, attrs)
        return layout

    def _write_particles(self, snapshot, time):
        handle = self._particles
        n = snapshot.sizes.get("particle", 0)
        start = self._n_obs
        if n:
            ids = np.asarray(snapshot["particle"].values)
            columns = {
                "slice": np.full(n, self.n_slices, dtype=np.int32),
                "time": np.full(n, time),
                "particle_id": _classic_dtype(ids, "particle_id")[0],
            }
            for name in self._particle_vars:
                if name in columns:
                    continue
                if name not in snapshot:
                    raise ValueError(f"particles: the snapshot lacks {name!r}")
                columns[name] = _classic_dtype(snapshot[name].values, name)[0]
            for name, values in columns.items():
                if name != "time":
                    handle[name][start:start + n] = values
            handle["time"][start:start + n] = columns["time"]
        handle.sync()
        handle["complete_obs"].assignValue(start + n)
        handle["complete_slices"].assignValue(self.n_slices + 1)
        handle.sync()
        self._n_obs = start + n

    def _write_final(self, time):
        dataset = _final_dataset(self.grid, self.fields, time, self.time_units,
                                 self._start_date, self._field_attrs,
                                 {**self._final_globals(), **self.attrs})
        encoding = {name: {"_FillValue": None} for name in dataset.variables}
        for name in self.fields:
            key = f"at_node:{name}"
            if dataset[key].dtype.kind == "f":
                encoding[key] = {"_FillValue": np.nan}
        _safe_write(self.final_path, lambda tmp: dataset.to_netcdf(
            tmp, format="NETCDF4", encoding=encoding), suffix=".nc")

    def _final_globals(self):
        return {"Conventions": "CF-1.8",
                "title": "landlab-lava final state of the node fields",
                "source": "landlab-lava",
                "history": "written by landlab_lava.io.netcdf.NetCDFWriter",
                "series_file": self.path.name}


def _final_dataset(grid, fields, time, units, start_date, field_attrs, global_attrs):
    """The latest slice in Landlab's layout (``from_netcdf`` reads it), CF-1.8."""
    import xarray as xr

    n = grid.number_of_nodes
    data = {
        "shape": (("dim",), np.asarray(grid.shape, dtype=np.int32)),
        "xy_spacing": (("dim",), np.asarray([grid.dx, grid.dy], dtype=float)),
        "xy_of_lower_left": (("dim",), np.asarray(grid.xy_of_lower_left, dtype=float)),
        "status_at_node": (("node",), np.asarray(grid.status_at_node, dtype=np.int8),
                           {"long_name": "Landlab node status (0 core, 1 fixed value, "
                                         "4 closed, ...)"}),
    }
    ds = xr.Dataset({name: value for name, value in data.items()},
                    attrs={**global_attrs, "grid_type": "uniform_rectilinear"})
    for name, text in _landlab_attrs().items():
        ds[name].attrs["long_name"] = text
    ds.coords["time"] = ("time", np.asarray([time], dtype=float),
                         _time_attrs(units, start_date))
    mapping = _grid_mapping(grid)
    for axis, values in (("x", grid.x_of_node), ("y", grid.y_of_node)):
        ds.coords[f"{axis}_of_node"] = ("node", np.asarray(values, dtype=float), {
            "units": "m", "standard_name": f"projection_{axis}_coordinate",
            "long_name": f"{axis} of node"})
    for name in fields:
        values, _ = _classic_dtype(np.asarray(grid.at_node[name]).reshape(1, n), name)
        attrs = dict(field_attrs(name))
        attrs["coordinates"] = "y_of_node x_of_node"
        if mapping is not None:
            attrs["grid_mapping"] = GRID_MAPPING
        ds[f"at_node:{name}"] = (("time", "node"), values, attrs)
    if mapping is not None:
        ds[GRID_MAPPING] = ((), np.int32(0), mapping)
    return ds


def _create_then_open(path, build, netCDF4):
    """Write the empty file under a temporary name, rename it, reopen it."""
    def create(tmp):
        with netCDF4.Dataset(tmp, "w", format=FORMAT) as handle:
            build(handle)

    _safe_write(path, create)
    return netCDF4.Dataset(path, "a")


def _complete(ds, name, dim):
    """``ds`` with dimension ``dim`` cut to the scalar ``name``'s count."""
    if name not in ds:
        return ds
    count = int(ds[name].values)
    if ds.sizes.get(dim, 0) > count:
        ds = ds.isel({dim: slice(0, count)})
    return ds


def open_output(path):
    """Open a time series written by :class:`NetCDFWriter`.

    Parameters
    ----------
    path : str or os.PathLike
        The series file (``<stem>.nc``).

    Returns
    -------
    xarray.Dataset
        Opened lazily (close it, or use it in a ``with`` block), with the
        ``time`` dimension cut to the slices completely written: a run
        killed while writing a slice leaves that slice out. Times are
        seconds since the start of the run (not decoded to dates; the
        ``units`` attribute gives the start's date).

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path``.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {str(path)!r}")
    ds = xr.open_dataset(path, decode_times=False)
    return _complete(ds, "complete_slices", "time")


def open_particles(path, slice=None):
    """Open the particle snapshots written by :class:`NetCDFWriter`.

    Parameters
    ----------
    path : str or os.PathLike
        The particle file (``<stem>_particles.nc``), or the series file
        (``<stem>.nc``), whose sibling is then opened.
    slice : int, optional
        The index of a time slice (negative counts from the end). By
        default all observations are returned.

    Returns
    -------
    xarray.Dataset
        With ``slice=None``: every complete observation on dim ``obs``.
        With a slice: that slice in the layout of
        :attr:`LavaFlow.particles` (dim ``particle``, coordinate the
        particle ids, booleans as booleans, attribute ``time``), loaded in
        memory.

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    IndexError
        If ``slice`` is out of range.
    """
    import xarray as xr

    path = Path(path)
    if not path.stem.endswith("_particles"):
        path = sibling_paths(path)["particles"]
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {str(path)!r}")
    ds = _complete(xr.open_dataset(path, decode_times=False), "complete_obs", "obs")
    if slice is None:
        return ds
    with ds:
        n_slices = int(ds["complete_slices"].values)
        k = int(slice)
        if k < 0:
            k += n_slices
        if not 0 <= k < n_slices:
            raise IndexError(f"slice {slice} is out of range: the file has {n_slices} slices")
        rows = np.flatnonzero(ds["slice"].values == k)
        part = ds.isel(obs=rows).load()
    times = part["time"].values
    ids = part["particle_id"].values.astype(np.int64)
    data = {}
    for name, var in part.data_vars.items():
        if var.dims != ("obs",) or name in ("slice", "time", "particle_id"):
            continue
        values = var.values
        attrs = dict(var.attrs)
        if attrs.pop("flag_meanings", None) == "false true":
            attrs.pop("flag_values", None)
            values = values.astype(bool)
        data[name] = ("particle", values, attrs)
    if times.size:
        time = float(times[0])
    else:  # no particle at this slice: the series file knows its time
        time = _series_time(path, k)
    return xr.Dataset(data, coords={"particle": ids}, attrs={"time": time, "slice": k})


def _series_time(particles_path, k):
    """Time (s) of slice ``k`` from the series beside a particle file, or NaN."""
    stem = particles_path.stem[: -len("_particles")]
    series = particles_path.with_name(f"{stem}{particles_path.suffix}")
    try:
        with open_output(series) as ds:
            return float(ds["time"].values[k])
    except (OSError, IndexError, KeyError, ValueError):
        return float("nan")


def write_fields_netcdf(grid, path, names, attrs=None, *, global_attrs=None):
    """Write node fields of a raster grid to a netCDF file through xarray.

    Each field becomes a variable on dims ``("y", "x")`` with coordinates
    ``x`` and ``y`` in metres (node positions) and the attributes ``units``
    and ``long_name``. The file is written under a temporary name in the
    same folder and renamed onto ``path``, so a reader never sees a partial
    file and a failed write leaves nothing behind.

    Parameters
    ----------
    grid : landlab.RasterModelGrid
        The grid whose node fields are written.
    path : str or os.PathLike
        The netCDF file to write (replaced if it exists); its folder must
        exist.
    names : iterable of str
        Names of the node fields to write.
    attrs : dict, optional
        By field name, a dict with ``units`` and ``long_name``; a Landlab
        component's ``_info`` works as is (its ``doc`` is the long name).
        Missing entries come from the units the grid records, then from
        :data:`FIELD_ATTRS`.
    global_attrs : dict, optional
        Extra global attributes of the file (e.g. ``{"time": 60.0}``).

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ValueError
        If the grid is not a raster, ``names`` is empty or a name is not a
        node field.

    Examples
    --------
    >>> import tempfile, os, xarray as xr
    >>> from landlab import RasterModelGrid
    >>> from landlab_lava.io.netcdf import write_fields_netcdf
    >>> grid = RasterModelGrid((3, 4), xy_spacing=5.0)
    >>> _ = grid.add_ones("lava__thickness", at="node")
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     out = write_fields_netcdf(grid, os.path.join(folder, "a.nc"),
    ...                               ["lava__thickness"])
    ...     with xr.open_dataset(out) as ds:
    ...         print(ds["lava__thickness"].dims, ds["lava__thickness"].attrs["units"])
    ('y', 'x') m
    """
    import xarray as xr

    _check_raster(grid)
    if isinstance(names, str):
        names = [names]
    names = list(dict.fromkeys(names))
    if not names:
        raise ValueError("names: expected at least one field name")

    x, y = _coordinates(grid)
    data_vars = {}
    for name in names:
        values = _node_array(grid, name)
        if values.dtype == bool:
            values = values.astype(np.int8)
        data_vars[name] = xr.Variable(("y", "x"), np.array(values), _field_attrs(grid, name, attrs))

    ds = xr.Dataset(
        data_vars,
        coords={
            "x": ("x", x, {"units": "m", "long_name": "x of node", "axis": "X"}),
            "y": ("y", y, {"units": "m", "long_name": "y of node", "axis": "Y"}),
        },
        attrs={"Conventions": "CF-1.8", "source": "landlab-lava", **(global_attrs or {})},
    )
    return _safe_write(path, lambda tmp: ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4"))
