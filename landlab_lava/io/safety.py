"""Keeping a run's output folder safe: one run at a time, a clean stop on
SIGINT/SIGTERM with a checkpoint to resume from, and no strays after a kill.

Functions and classes
---------------------
OutputLock
    ``<folder>/.landlab-lava.lock`` holds the owner's process id, host,
    start time and command; a second run into the folder is refused while
    the owner runs, and a lock left by a dead process (killed, crashed) is
    detected and replaced with a warning.
StopRequest
    The first SIGINT or SIGTERM only asks the run to stop: it finishes the
    step it is in; a second one stops at once (``KeyboardInterrupt``).
ResumePoint
    The checkpoint ``<stem>.checkpoint`` beside the time series and its
    record ``<stem>.checkpoint.json`` (the scene file and its SHA-256, the
    time and the slices written), written in that order, each under a
    temporary name and renamed: a run killed at any moment leaves either
    the previous resume point or the new one, never half of one.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import sys
import time
from pathlib import Path

from .maps import _process_alive, _safe_write

__all__ = ["LOCK_NAME", "LockError", "OutputLock", "StopRequest", "ResumePoint",
           "stray_checkpoint_files"]

#: The lock file inside an output folder.
LOCK_NAME = ".landlab-lava.lock"
#: Seconds a lock file may stay empty (its owner between creating and
#: writing it) before it counts as stale.
EMPTY_LOCK_GRACE = 10.0


class LockError(OSError):
    """The output folder is in use by another run."""


def _start_time(pid):
    """The start time of process ``pid`` in clock ticks since boot (Linux),
    or None where it cannot be read: it tells a reused process id."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as stream:
            text = stream.read().decode("ascii", "replace")
    except OSError:
        return None
    try:
        return int(text[text.rindex(")") + 2:].split()[19])
    except (ValueError, IndexError):
        return None


class OutputLock:
    """An exclusive claim on an output folder (a context manager).

    Parameters
    ----------
    folder : path
        The output folder (it must exist).
    overwrite : bool, optional
        Take the folder over even from a run that is still going.
    warn : callable, optional
        Called with a one-line message for each warning (a stale lock
        replaced, a live one taken over); default: print to stderr.
    command : str, optional
        The command recorded in the lock, shown to a run that is refused.

    Raises
    ------
    LockError
        From :meth:`acquire` when another live run holds the folder and
        ``overwrite`` is false; the message names the folder and the owner.
    """

    def __init__(self, folder, overwrite=False, warn=None, command=None):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.overwrite = bool(overwrite)
        self.warn = warn or (lambda message: print(message, file=sys.stderr))
        self.command = command if command is not None else " ".join(sys.argv)
        self.held = False

    def __enter__(self):
        self.acquire()
        return self

    def __exit__(self, *exc):
        self.release()

    def _owner(self):
        """The lock's record (a dict), {} if empty or unreadable, None if gone."""
        try:
            text = self.path.read_text()
        except FileNotFoundError:
            return None
        except OSError:
            return {}
        try:
            owner = json.loads(text)
        except ValueError:
            return {}
        return owner if isinstance(owner, dict) else {}

    def _is_live(self, owner):
        if not owner:  # empty: its owner may be writing it this instant
            try:
                age = time.time() - self.path.stat().st_mtime
            except OSError:
                return False
            return age < EMPTY_LOCK_GRACE
        pid = owner.get("pid")
        if not isinstance(pid, int):
            return False
        if owner.get("host") not in (None, socket.gethostname()):
            return True  # another machine's process: cannot tell, assume it runs
        if pid == os.getpid():
            return False  # ours, left by an earlier run in this process
        if not _process_alive(pid):
            return False
        started = owner.get("start_time")
        now = _start_time(pid)
        return not (started is not None and now is not None and started != now)

    def acquire(self):
        """Create the lock; see the class for what is refused."""
        for _ in range(5):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is None:
                    continue  # released meanwhile
                if self._is_live(owner):
                    if not self.overwrite:
                        who = (f"pid {owner.get('pid')} on {owner.get('host')}, started "
                               f"{owner.get('started', '?')}: {owner.get('command', '?')}"
                               if owner else "its lock is being written")
                        raise LockError(
                            f"output folder {str(self.folder)!r} is in use by another run "
                            f"({who}); wait for it to end, write elsewhere (--output), "
                            f"or pass --overwrite to take it over")
                    self.warn(f"warning: --overwrite: taking {str(self.folder)!r} over from "
                              f"the run with pid {owner.get('pid')}, which is still running")
                else:
                    self.warn(f"warning: removed the stale lock {str(self.path)!r} of a run "
                              f"that is gone (pid {owner.get('pid', '?')})")
                if self._owner() == owner:
                    try:
                        self.path.unlink()
                    except FileNotFoundError:
                        pass
                continue
            record = {"pid": os.getpid(), "host": socket.gethostname(),
                      "start_time": _start_time(os.getpid()),
                      "started": time.strftime("%Y-%m-%d %H:%M:%S"),
                      "command": self.command}
            with os.fdopen(fd, "w") as stream:
                json.dump(record, stream)
                stream.flush()
                os.fsync(stream.fileno())
            self.held = True
            return self
        raise LockError(f"output folder {str(self.folder)!r}: could not take its lock "
                        f"{str(self.path)!r} (other runs keep taking it)")

    def release(self):
        """Remove the lock if this process still holds it."""
        if not self.held:
            return
        self.held = False
        owner = self._owner()
        if owner and owner.get("pid") == os.getpid():
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass


class StopRequest:
    """Turn SIGINT and SIGTERM into a request to stop after the step.

    Use as a context manager; :attr:`signal` is the number of the first
    signal received (None until then). A second signal raises
    ``KeyboardInterrupt`` at once.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, message=None):
        self.signal = None
        self.message = message
        self._previous = {}

    def __enter__(self):
        for number in self.SIGNALS:
            try:
                self._previous[number] = signal.signal(number, self._handle)
            except (ValueError, OSError):  # not the main thread
                pass
        return self

    def __exit__(self, *exc):
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        self._previous = {}

    def _handle(self, number, frame):
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = number
        if self.message:
            print(self.message, file=sys.stderr, flush=True)

    @property
    def requested(self):
        return self.signal is not None


def _sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class ResumePoint:
    """The checkpoint of an interrupted run and its record, beside ``output``.

    Parameters
    ----------
    output : path
        The run's time series (``<stem>.nc``).
    """

    def __init__(self, output):
        output = Path(output)
        self.checkpoint = output.with_name(f"{output.stem}.checkpoint")
        self.record = output.with_name(f"{output.stem}.checkpoint.json")

    @property
    def paths(self):
        return [self.checkpoint, self.record]

    def exists(self):
        return self.checkpoint.is_file() and self.record.is_file()

    def save(self, lava, scene, n_slices, extra=None):
        """Write the checkpoint, then its record (both atomic)."""
        lava.save_checkpoint(self.checkpoint)
        record = {"scene": str(Path(scene).resolve()), "scene_sha256": _sha256(scene),
                  "time": float(lava.time), "n_slices": int(n_slices),
                  "written": time.strftime("%Y-%m-%d %H:%M:%S"), **(extra or {})}
        _safe_write(self.record, lambda tmp: Path(tmp).write_text(json.dumps(record)),
                    suffix=".json")

    def load_record(self, scene):
        """The record, checked against the scene file; ValueError if it does
        not belong to it."""
        try:
            record = json.loads(self.record.read_text())
        except (OSError, ValueError) as error:
            raise ValueError(f"--resume: cannot read {str(self.record)!r} ({error})") from None
        if record.get("scene_sha256") != _sha256(scene):
            raise ValueError(
                f"--resume: {Path(scene).name} has changed since the checkpoint "
                f"{str(self.checkpoint)!r} was written; resume with the same scene file, "
                "or start again with --overwrite")
        return record

    def remove(self):
        for path in (self.record, self.checkpoint):
            try:
                path.unlink()
            except FileNotFoundError:
                pass


def stray_checkpoint_files(folder):
    """Temporary checkpoint files (``.checkpoint-*``) that
    :meth:`LavaFlow.save_checkpoint` leaves in ``folder`` when killed."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return [p for p in folder.iterdir() if p.name.startswith(".checkpoint-") and p.is_file()]
