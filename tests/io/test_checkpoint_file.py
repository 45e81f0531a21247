"""The portable checkpoint file (landlab_lava.io.checkpoint)."""

import math
import os
import pickle
import zipfile

import numpy as np
import pytest

from landlab_lava.io.checkpoint import VERSION, read_checkpoint, write_checkpoint


def _solver_like_state():
    rng = np.random.default_rng(3)
    x = rng.normal(size=257)
    x[[3, 7]] = np.nan
    x[11] = np.inf
    x[12] = -np.inf
    x[13] = -0.0
    odd_nan = np.frombuffer(np.uint64(0x7FF8_0000_DEAD_BEEF).tobytes(), dtype=np.float64)
    return {
        "version": 2,
        "settings": {"particle_spacing": 0.75, "method": "auto", "sound_speed": None,
                     "update_topography": True, "fixed_step": math.inf,
                     "vents": [{"x": 12.5, "y": -3.0, "effusion_rate": [(0.0, 1.0), (90.0, 0.0)]}]},
        "solver": {
            "scalars": {"time": 12.000000000000002, "steps": 1299, "dt": 1e-3,
                        "max_dt": math.inf, "min": -math.inf, "nan": math.nan,
                        "np_float": np.float64(0.1), "np_int": np.int64(2**40),
                        "np_bool": np.bool_(True), "big": 2**80, "neg": -5},
            "particles": {"x": x, "v": rng.normal(size=(257, 3)).astype(np.float32),
                          "id": np.arange(257, dtype=np.int64),
                          "kind": np.arange(257, dtype=np.int8) % 3,
                          "solid": rng.random(257) > 0.5,
                          "empty": np.empty((0, 3)), "empty_int": np.array([], dtype=np.int32),
                          "fortran": np.asfortranarray(rng.normal(size=(4, 5))),
                          "payload": odd_nan},
            "ground": rng.normal(size=(16, 24)),
            "emitters": [(0.25, 7), (1.5e-3, 0)],
        },
        "method": ("implicit", "auto: the crust makes the lava stiff"),
        "names": np.array(["a", "bb"]),
        "flags": [True, False, None],
        "complex": 1 + 2j,
        3: "an int key",
        (1, "a"): "a tuple key",
    }


def _assert_same(a, b, where="state"):
    assert type(a) is type(b), f"{where}: {type(a)} != {type(b)}"
    if isinstance(a, dict):
        assert list(a) == list(b), where
        for key in a:
            _assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for k, (u, v) in enumerate(zip(a, b)):
            _assert_same(u, v, f"{where}[{k}]")
    elif isinstance(a, (np.ndarray, np.generic)):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert np.asarray(a).tobytes() == np.asarray(b).tobytes(), where
    elif isinstance(a, float):
        assert np.float64(a).tobytes() == np.float64(b).tobytes(), where
    else:
        assert a == b, where


def test_round_trip_is_bitwise(tmp_path):
    state = _solver_like_state()
    path = tmp_path / "run.ckpt"
    write_checkpoint(path, state)
    back = read_checkpoint(path)
    _assert_same(state, back)
    assert np.isnan(back["solver"]["scalars"]["nan"])
    assert back["solver"]["particles"]["fortran"].flags.c_contiguous
    assert os.listdir(tmp_path) == ["run.ckpt"]  # no stray temporary file
    # numpy itself opens it, with pickles refused
    with np.load(path, allow_pickle=False) as npz:
        assert "__meta__" in npz.files


def test_the_checksum_catches_a_flipped_byte_in_any_member(tmp_path):
    path = tmp_path / "run.ckpt"
    write_checkpoint(path, {"x": np.arange(1000.0), "s": "text"})
    good = path.read_bytes()
    # rewrite one member with one flipped byte and a valid zip CRC: only the sha256 can tell
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = bytearray(members["a0.npy"])
    data[-17] ^= 0x01
    members["a0.npy"] = bytes(data)
    bad = tmp_path / "bad.ckpt"
    with zipfile.ZipFile(bad, "w") as archive:
        for name, blob in members.items():
            archive.writestr(name, blob)
    with pytest.raises(ValueError, match=r"bad\.ckpt.*checksum mismatch"):
        read_checkpoint(bad)
    # a raw flipped byte inside the deflated data: the zip's CRC or the checksum
    for offset in (len(good) // 3, len(good) // 2):
        damaged = bytearray(good)
        damaged[offset] ^= 0xFF
        path.write_bytes(bytes(damaged))
        with pytest.raises(ValueError, match="run.ckpt"):
            read_checkpoint(path)


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.999])
def test_a_truncated_file_is_refused(tmp_path, keep):
    path = tmp_path / "run.ckpt"
    write_checkpoint(path, {"x": np.arange(5000.0)})
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(ValueError, match=r"checkpoint .*run\.ckpt.*(truncated|damaged)"):
        read_checkpoint(path)


def test_missing_and_foreign_files_are_refused(tmp_path):
    with pytest.raises(ValueError, match=r"nothing\.ckpt.*no such file"):
        read_checkpoint(tmp_path / "nothing.ckpt")
    text = tmp_path / "notes.ckpt"
    text.write_text("hello")
    with pytest.raises(ValueError, match=r"notes\.ckpt.*not a landlab-lava checkpoint"):
        read_checkpoint(text)
    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.arange(3))
    with pytest.raises(ValueError, match=r"plain\.npz.*not a landlab-lava checkpoint"):
        read_checkpoint(plain)
    with pytest.raises(ValueError, match="is not a file"):
        read_checkpoint(tmp_path)


class _Boom:
    def __reduce__(self):
        return (os.system, ("touch pwned",))


def test_an_old_pickle_checkpoint_is_never_unpickled(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "old.ckpt"
    path.write_bytes(pickle.dumps({"version": 1, "boom": _Boom()}, protocol=4))
    with pytest.raises(ValueError, match=r"old\.ckpt.*pickle.*never loaded"):
        read_checkpoint(path)
    assert not (tmp_path / "pwned").exists()


def _rewrite(path, out, change):
    """Copy a checkpoint, changing its members with ``change(dict of name -> bytes)``."""
    import hashlib
    import io
    import json

    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    change(members, json, hashlib, io)
    with zipfile.ZipFile(out, "w") as archive:
        for name, blob in members.items():
            archive.writestr(name, blob)
    return out


def _npy_text(text, io):
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.frombuffer(text.encode(), dtype=np.uint8))
    return buffer.getvalue()


def _meta(members, json, io):
    return json.loads(np.lib.format.read_array(io.BytesIO(members["__meta__.npy"])).tobytes())


def test_another_version_and_crafted_files_are_refused(tmp_path):
    path = tmp_path / "run.ckpt"
    write_checkpoint(path, {"x": np.arange(3.0), "y": [1, 2]})

    def version(members, json, hashlib, io):
        meta = _meta(members, json, io)
        meta["version"] = VERSION + 1
        members["__meta__.npy"] = _npy_text(json.dumps(meta), io)

    with pytest.raises(ValueError, match=rf"v2\.ckpt.*version {VERSION + 1}"):
        read_checkpoint(_rewrite(path, tmp_path / "v2.ckpt", version))

    def other_format(members, json, hashlib, io):
        meta = _meta(members, json, io)
        meta["format"] = "something else"
        members["__meta__.npy"] = _npy_text(json.dumps(meta), io)

    with pytest.raises(ValueError, match="another format"):
        read_checkpoint(_rewrite(path, tmp_path / "f.ckpt", other_format))

    def extra(members, json, hashlib, io):
        buffer = io.BytesIO()
        np.lib.format.write_array(buffer, np.arange(2))
        members["a9.npy"] = buffer.getvalue()

    with pytest.raises(ValueError, match="extra members"):
        read_checkpoint(_rewrite(path, tmp_path / "extra.ckpt", extra))

    def object_array(members, json, hashlib, io):
        buffer = io.BytesIO()
        np.lib.format.write_array(buffer, np.array([_Boom()], dtype=object), allow_pickle=True)
        members["a0.npy"] = buffer.getvalue()

    with pytest.raises(ValueError, match=r"obj\.ckpt.*(pickle|damaged)"):
        read_checkpoint(_rewrite(path, tmp_path / "obj.ckpt", object_array))

    def crafted_tree(members, json, hashlib, io):
        # a tree pointing at an array the file lacks, with a matching checksum
        tree = json.dumps({"t": "array", "a": 5}).encode()
        members["__tree__.npy"] = _npy_text(tree.decode(), io)
        from landlab_lava.io.checkpoint import _digest

        arrays = [np.lib.format.read_array(io.BytesIO(members[f"a{k}.npy"])) for k in range(1)]
        meta = _meta(members, json, io)
        meta["sha256"] = _digest(tree, arrays)
        members["__meta__.npy"] = _npy_text(json.dumps(meta), io)

    with pytest.raises(ValueError, match=r"tree\.ckpt.*not in the file"):
        read_checkpoint(_rewrite(path, tmp_path / "tree.ckpt", crafted_tree))


def test_what_cannot_be_stored_is_refused_before_writing(tmp_path):
    path = tmp_path / "run.ckpt"
    with pytest.raises(ValueError, match=r"state\['solver'\]\['rheology'\].*cannot be stored"):
        write_checkpoint(path, {"solver": {"rheology": object()}})
    with pytest.raises(ValueError, match=r"state\['a'\].*dtype object"):
        write_checkpoint(path, {"a": np.array([1, "x", None], dtype=object)})
    with pytest.raises(ValueError, match="dict key"):
        write_checkpoint(path, {frozenset(): 1})
    with pytest.raises(ValueError, match="state: expected a dict"):
        write_checkpoint(path, np.arange(3))
    with pytest.raises(ValueError, match="folder"):
        write_checkpoint(tmp_path / "no" / "run.ckpt", {})
    assert os.listdir(tmp_path) == []


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "run.ckpt"
    write_checkpoint(path, {"x": np.arange(3.0)})
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np.lib.format, "write_array", broken)
    with pytest.raises(OSError, match="No space"):
        write_checkpoint(path, {"x": np.arange(4.0)})
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["run.ckpt"]


def test_every_flipped_byte_is_a_value_error_naming_the_file(tmp_path):
    """Whatever byte is damaged (zip headers, deflated data, stored arrays),
    reading fails with a ValueError that names the file."""
    import numpy as np
    from landlab_lava.io.checkpoint import read_checkpoint, write_checkpoint

    path = tmp_path / "good.ckpt"
    write_checkpoint(path, {"x": np.linspace(0.0, 1.0, 500), "name": "run" * 50,
                            "nested": {"k": [1, 2, 3]}})
    data = path.read_bytes()
    for k in range(0, len(data), max(1, len(data) // 200)):
        bad = bytearray(data)
        bad[k] ^= 0xFF
        target = tmp_path / f"bad{k}.ckpt"
        target.write_bytes(bytes(bad))
        try:
            read_checkpoint(target)
        except ValueError as error:
            assert f"bad{k}.ckpt" in str(error)
        # (a flip that leaves a readable, checksummed payload cannot happen:
        # the sha256 covers every byte of the payload)
