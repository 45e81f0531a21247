"""A portable checkpoint file: nested plain data and numpy arrays, checked.

:func:`write_checkpoint` stores a *state*: a tree of dicts, lists and
tuples whose leaves are numpy arrays (any shape, empty included, numeric,
boolean, string or datetime dtypes), numpy scalars, Python ``int``,
``float`` (``inf`` and NaN included), ``complex``, ``bool``, ``str`` and
``None``; dict keys may be strings, numbers, booleans, None or tuples of
those. :func:`read_checkpoint` gives it back bit for bit: the same types,
dtypes, shapes and bytes (floats are stored by their 8 bytes, so NaN
payloads and the sign of zero survive).

The file
--------
A zip archive in numpy's ``.npz`` layout (``numpy.load`` opens it with
``allow_pickle=False``), holding:

``__meta__``
    UTF-8 JSON ``{"format": "landlab-lava checkpoint", "version": 1,
    "sha256": ...}``.
``__tree__``
    UTF-8 JSON describing the tree; an array leaf names its member.
``a0``, ``a1``, ...
    The arrays, as ``.npy`` members (never object arrays).

``sha256`` is the hash of the payload: the tree's bytes, then for each
array its name, dtype, shape and bytes, so a flipped byte anywhere is
detected (the zip's CRC-32 catches most first). Loading parses JSON and
``.npy`` headers only: it executes nothing, whatever the file holds.

Every failure to read (missing file, not a checkpoint, an old pickle
checkpoint, another version, checksum mismatch, truncated or crafted
file) is a :class:`ValueError` whose message names the file.

The file is written under a temporary name in the destination folder,
flushed to disk and renamed into place (atomic on POSIX and Windows): a
crash leaves the old checkpoint or the new one, never half of one, and no
temporary file is left behind by a failed write.

Examples
--------
>>> import math, os, tempfile
>>> import numpy as np
>>> from landlab_lava.io.checkpoint import read_checkpoint, write_checkpoint
>>> state = {"time": 1.5, "steps": 3, "x": np.array([0.0, np.nan, np.inf]),
...          "emitters": [(0.25, 7)], "method": ("wcsph", "asked for"), "cap": math.inf,
...          "dt": None}
>>> path = os.path.join(tempfile.mkdtemp(), "run.ckpt")
>>> write_checkpoint(path, state)
>>> back = read_checkpoint(path)
>>> back["emitters"], back["method"], back["cap"], back["x"].tolist()
([(0.25, 7)], ('wcsph', 'asked for'), inf, [0.0, nan, inf])
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import struct
import tempfile
import zipfile
import zlib
from pathlib import Path

import numpy as np

__all__ = ["write_checkpoint", "read_checkpoint", "FORMAT", "VERSION"]

#: The ``format`` of the file's ``__meta__``.
FORMAT = "landlab-lava checkpoint"
#: The schema version written (and the only one read).
VERSION = 1

_META = "__meta__"
_TREE = "__tree__"
#: numpy dtype kinds an array leaf may have (no objects, no structured types).
_KINDS = "biufcUSmM"
#: Deepest nesting accepted (a crafted file cannot exhaust the stack).
_MAX_DEPTH = 200
_PICKLE_STARTS = (b"\x80",)


class _Encoder:
    """Turn a state into a JSON tree and a list of arrays."""

    def __init__(self):
        self.arrays = []

    def array(self, value, where):
        value = np.asarray(value)
        if value.dtype.kind not in _KINDS or value.dtype.fields is not None:
            raise ValueError(f"state{where}: an array of dtype {value.dtype} cannot be "
                             "stored (numeric, boolean, string or datetime only)")
        self.arrays.append(np.ascontiguousarray(value) if value.ndim else value.copy())
        return len(self.arrays) - 1

    def key(self, key, where):
        if isinstance(key, (bool, type(None), str, tuple)) or (
                isinstance(key, (int, float, complex)) and not isinstance(key, np.generic)):
            return self.encode(key, where, depth=0, keys_only=True)
        raise ValueError(f"state{where}: a dict key must be a str, number, bool, None or "
                         f"tuple of those, got {type(key).__name__}")

    def encode(self, value, where="", depth=0, keys_only=False):
        if depth > _MAX_DEPTH:
            raise ValueError(f"state{where}: nested deeper than {_MAX_DEPTH} levels")
        if value is None:
            return {"t": "none"}
        if isinstance(value, bool):
            return {"t": "bool", "v": value}
        if isinstance(value, np.generic):
            if keys_only:
                raise ValueError(f"state{where}: a dict key cannot be a numpy scalar")
            return {"t": "scalar", "a": self.array(value, where)}
        if isinstance(value, int):
            return {"t": "int", "v": str(int(value))}
        if isinstance(value, float):
            return {"t": "float", "v": struct.pack("<d", value).hex()}
        if isinstance(value, complex):
            return {"t": "complex", "v": struct.pack("<dd", value.real, value.imag).hex()}
        if isinstance(value, str):
            return {"t": "str", "v": value}
        if isinstance(value, tuple):
            return {"t": "tuple", "v": [self.encode(v, f"{where}[{k}]", depth + 1, keys_only)
                                        for k, v in enumerate(value)]}
        if keys_only:
            raise ValueError(f"state{where}: a dict key cannot be a {type(value).__name__}")
        if isinstance(value, np.ndarray):
            return {"t": "array", "a": self.array(value, where)}
        if isinstance(value, list):
            return {"t": "list", "v": [self.encode(v, f"{where}[{k}]", depth + 1)
                                       for k, v in enumerate(value)]}
        if isinstance(value, dict):
            keys, values = [], []
            for key, item in value.items():
                keys.append(self.key(key, f"{where}[{key!r}]"))
                values.append(self.encode(item, f"{where}[{key!r}]", depth + 1))
            return {"t": "dict", "k": keys, "v": values}
        raise ValueError(
            f"state{where}: a {type(value).__name__} cannot be stored; a checkpoint holds "
            "dicts, lists, tuples, numpy arrays and scalars, int, float, complex, bool, "
            "str and None (turn objects into dicts of those first)")


def _digest(tree_bytes, arrays):
    """sha256 of the payload: the tree, then each array's name, dtype, shape, bytes."""
    h = hashlib.sha256()
    h.update(tree_bytes)
    for k, a in enumerate(arrays):
        h.update(f"\0a{k}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _text_array(text):
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


def write_checkpoint(path, state):
    """Write ``state`` to the checkpoint file ``path``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its folder must exist. An existing file is replaced only
        once the new one is complete.
    state : dict, list or tuple
        The tree to store (see the module's documentation).

    Raises
    ------
    ValueError
        If ``state`` holds something that cannot be stored (the message
        gives where, e.g. ``state['solver']['particles'][2]``), or the folder
        does not exist. Nothing is written then.
    OSError
        If the disk refuses the write; no temporary file is left.
    """
    path = Path(os.fspath(path))
    if not isinstance(state, (dict, list, tuple)):
        raise ValueError(f"state: expected a dict, list or tuple, got {type(state).__name__}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"path: the folder {str(folder)!r} of checkpoint {str(path)!r} "
                         "does not exist")
    encoder = _Encoder()
    tree = encoder.encode(state)
    tree_bytes = json.dumps(tree, separators=(",", ":"), allow_nan=False).encode("utf-8")
    arrays = encoder.arrays
    meta = {"format": FORMAT, "version": VERSION, "sha256": _digest(tree_bytes, arrays),
            "arrays": len(arrays)}
    members = {_META: _text_array(json.dumps(meta)),
               _TREE: np.frombuffer(tree_bytes, dtype=np.uint8)}
    members.update({f"a{k}": a for k, a in enumerate(arrays)})
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as stream:
            with zipfile.ZipFile(stream, "w", compression=zipfile.ZIP_DEFLATED,
                                 allowZip64=True) as archive:
                for name, array in members.items():
                    buffer = io.BytesIO()
                    np.lib.format.write_array(buffer, array, allow_pickle=False)
                    archive.writestr(f"{name}.npy", buffer.getvalue())
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


class _Decoder:
    def __init__(self, arrays, fail):
        self.arrays = arrays
        self.fail = fail
        self.used = set()

    def array(self, node):
        k = node.get("a")
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < len(self.arrays):
            self.fail(f"the tree names array {k!r}, which is not in the file")
        self.used.add(k)
        return self.arrays[k]

    def decode(self, node, depth=0):
        if depth > _MAX_DEPTH or not isinstance(node, dict):
            self.fail("the tree is malformed")
        t = node.get("t")
        v = node.get("v")
        if t == "none":
            return None
        if t == "bool" and isinstance(v, bool):
            return v
        if t == "int" and isinstance(v, str) and v.lstrip("-").isdigit() and len(v) < 5000:
            return int(v)
        if t == "float" and isinstance(v, str) and len(v) == 16:
            return struct.unpack("<d", bytes.fromhex(v))[0]
        if t == "complex" and isinstance(v, str) and len(v) == 32:
            re, im = struct.unpack("<dd", bytes.fromhex(v))
            return complex(re, im)
        if t == "str" and isinstance(v, str):
            return v
        if t in ("list", "tuple") and isinstance(v, list):
            items = [self.decode(item, depth + 1) for item in v]
            return items if t == "list" else tuple(items)
        if t == "dict" and isinstance(v, list) and isinstance(node.get("k"), list) and (
                len(node["k"]) == len(v)):
            keys = [self.decode(key, depth + 1) for key in node["k"]]
            try:
                return dict(zip(keys, (self.decode(item, depth + 1) for item in v)))
            except TypeError:
                self.fail("the tree has an unhashable dict key")
        if t == "array":
            return self.array(node).copy()
        if t == "scalar":
            a = self.array(node)
            if a.ndim != 0:
                self.fail("a scalar in the tree is not a 0-d array")
            return a[()]
        self.fail(f"the tree has an unknown or malformed node of type {t!r}")


def read_checkpoint(path):
    """Read a checkpoint written by :func:`write_checkpoint`.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict, list or tuple
        The state, as written.

    Raises
    ------
    ValueError
        If the file is missing, is not a landlab-lava checkpoint (an old
        pickle checkpoint included: it is never unpickled), is of another
        version, is truncated or damaged, or its checksum does not match.
        The message names the file.
    """
    path = Path(os.fspath(path))
    label = f"checkpoint {str(path)!r}"

    def fail(why):
        raise ValueError(f"{label}: {why}")

    if not path.is_file():
        fail("no such file" if not path.exists() else "is not a file")
    with open(path, "rb") as stream:
        head = stream.read(4)
    if head[:1] in _PICKLE_STARTS:
        fail("is a Python pickle (a LavaFlow.save_checkpoint file of landlab-lava 0.1?); "
             "pickles are never loaded, since loading one can run any code. Re-run to that "
             "point with this version and save a new checkpoint")
    if head != b"PK\x03\x04":
        fail("is not a landlab-lava checkpoint (not a zip/npz file)")
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
            if len(names) != len(set(names)):
                fail("has duplicate members")
            members = {}
            for name in names:
                if not name.endswith(".npy"):
                    fail(f"has an unexpected member {name!r}")
                with archive.open(name) as member:
                    data = member.read()  # the zip's CRC-32 is checked here
                members[name[:-4]] = np.lib.format.read_array(io.BytesIO(data),
                                                              allow_pickle=False)
    except ValueError as error:
        if str(error).startswith(label):
            raise
        fail(f"is damaged or not a checkpoint ({error})")
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, KeyError,
            NotImplementedError, RuntimeError, zlib.error) as error:
        # (zlib.error: a damaged byte inside a deflated member)
        fail(f"is truncated or damaged ({type(error).__name__}: {error})")
    if _META not in members or _TREE not in members:
        fail("is not a landlab-lava checkpoint (no __meta__ or __tree__)")
    try:
        meta = json.loads(members[_META].tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        fail(f"has an unreadable header ({error})")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fail("is not a landlab-lava checkpoint (its header names another format)")
    if meta.get("version") != VERSION:
        fail(f"is of checkpoint version {meta.get('version')!r}; this landlab-lava reads "
             f"version {VERSION}")
    n = meta.get("arrays")
    expected = {_META, _TREE} | {f"a{k}" for k in range(n if isinstance(n, int) else -1)}
    if not isinstance(n, int) or set(members) != expected:
        fail("has missing or extra members (truncated or crafted)")
    arrays = [members[f"a{k}"] for k in range(n)]
    tree_bytes = members[_TREE].tobytes()
    if members[_TREE].dtype != np.uint8 or members[_META].dtype != np.uint8:
        fail("is damaged (header members of the wrong type)")
    if _digest(tree_bytes, arrays) != meta.get("sha256"):
        fail("checksum mismatch: the file was changed or damaged after it was written")
    try:
        tree = json.loads(tree_bytes.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        fail(f"has an unreadable tree ({error})")
    decoder = _Decoder(arrays, fail)
    try:
        state = decoder.decode(tree)
    except RecursionError:
        fail("the tree is nested too deeply")
    if decoder.used != set(range(n)):
        fail("holds arrays the tree does not use (crafted)")
    return state

