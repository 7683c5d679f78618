"""The ``--out`` folders of ``qweb train``, ``train-inet``, ``record`` and ``demo``: claimed, marked, locked.

A folder is a *qweb folder* when it holds the marker ``.qweb-run.json`` (written when qweb first
claims it: the kind of folder and the files qweb writes there), or, for a run written before
markers existed, a ``checkpoint.pt`` that loads as a qweb checkpoint. :func:`claim_out_folder`
holds it for the life of the command:

- a new or empty folder is marked and used;
- a folder holding anything else that is no qweb folder is refused before anything is written
  there, unless ``overwrite``, which then only adds qweb's files beside the others, and refuses
  when one of the names qweb writes is already taken (a file qweb did not write is never
  replaced or deleted);
- a qweb folder of another kind is refused;
- a qweb folder that already holds output of its kind needs ``resume`` (continue it; the kind's
  checkpoint must be there) or ``overwrite`` (delete the files qweb writes in such a folder, by
  this code's own list of names, never the marker's, then start again);
- the lock ``.qweb-run.lock`` is taken with ``fcntl.flock`` and holds the PID of its holder: a
  second writer is refused naming that PID. The kernel drops the lock when its process dies,
  so a lock file left by a killed run is stale by construction and is taken over.
"""

from __future__ import annotations

import fcntl
import fnmatch
import json
import logging
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO

logger = logging.getLogger(__name__)

MARKER_NAME = ".qweb-run.json"
LOCK_NAME = ".qweb-run.lock"
MARKER_FORMAT = "qweb-run"
_TRAIN_FILES = ("metrics.jsonl", "metrics.jsonl.tmp", "checkpoint.pt", "checkpoint.pt.tmp", "replay.pt",
                "replay.pt.tmp", "replay.next.pt", "replay.next.pt.tmp", "best.pt", "best.pt.tmp",
                "learning_curve.png", "learning_curve.tmp.png", "summary.json",
                "tb/events.out.tfevents.*",  # tb/: trainers.run.metrics.TENSORBOARD_DIR
                "init/*")  # init/NAME/: the run of the preset this one starts from (run.init_from = "preset:NAME")
_EPISODE = "episode_[0-9][0-9][0-9]*"


@dataclass(frozen=True)
class FolderKind:
    """What qweb writes in one kind of ``--out`` folder."""

    files: tuple[str, ...]
    """Glob patterns (relative to the folder) of every file qweb writes there."""
    resume_file: str | None
    """The file a ``resume`` needs (None: a resume may also start afresh)."""
    what: str
    """How a refusal names such a folder's content."""
    overwrite_flag: bool = True
    """Whether the command has ``--overwrite`` (a refusal only suggests what can be typed)."""


_RECORD_FILES = ("index.html", *(f"{_EPISODE}/{name}" for name in (
    "step_*.png", "final.png", "trace.jsonl", "report.html", "report.html.tmp")))
KINDS: dict[str, FolderKind] = {
    "train": FolderKind(_TRAIN_FILES, "checkpoint.pt", "a qweb train run"),
    "train-inet": FolderKind((*_TRAIN_FILES, "pool.json", "eval_pool.json"), "checkpoint.pt", "a qweb train-inet run"),
    "record": FolderKind(_RECORD_FILES, None, "a qweb recording"),
    "fill": FolderKind(("fill.json", *_RECORD_FILES), None, "a qweb fill"),
    # A demo's train/ and record/ are folders of their own (kinds train and record).
    "demo": FolderKind(("eval.json",), None, "a qweb demo", overwrite_flag=False),
}


def _ours(name: str) -> bool:
    """The marker, the lock and their leftovers: what an empty qweb folder holds."""
    return name.startswith((MARKER_NAME, LOCK_NAME, ".qweb-write-test-"))


OVERWRITE_HELP = ("replace the qweb run already in --out: the files qweb wrote there are deleted first, any other "
                  "file is left alone (a folder that is no qweb run only gets qweb's files added, never replaced)")
"""Help of ``--overwrite`` (train, train-inet)."""


class OutFolderError(ValueError):
    """An ``--out`` folder that cannot be used as asked."""


def check_writable(out: Path, need_bytes: int = 50 * 2**20) -> None:
    """Fail before training when the run folder cannot be written or the disk is nearly full.

    The probe is a fresh temporary file, so no file already in the folder is touched.

    Raises:
        ValueError: saying what is wrong with the folder.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out, prefix=".qweb-write-test-"):
            pass
    except OSError as exc:
        raise ValueError(f"--out {out} is not a writable folder: {exc.strerror or exc}") from exc
    free = shutil.disk_usage(out).free
    if free < need_bytes:
        raise ValueError(
            f"--out {out}: only {free // 2**20} MiB free on its disk; checkpoints need at least {need_bytes // 2**20} MiB"
        )


def folder_kind(out: Path, strict: bool = False) -> str | None:
    """The kind of qweb folder ``out`` is, by its marker or as a folder written before markers, or None.

    Before markers: a train (or train-inet) run holds a ``checkpoint.pt`` that loads as a qweb
    checkpoint; a demo only ``train/`` (with its checkpoint), ``record/`` and ``eval.json``; a
    recording only ``index.html`` and episode folders.

    Args:
        out: an existing folder.
        strict: let the ``CheckpointError`` of a ``checkpoint.pt`` that does not load through
            (a ``--resume`` says why it cannot continue) instead of calling the folder no qweb one.
    """
    if (out / MARKER_NAME).exists() or (out / MARKER_NAME).is_symlink():
        return _marked_kind(out)
    ckpt = out / "checkpoint.pt"
    if ckpt.is_file() and not ckpt.is_symlink():
        from trainers.run.checkpoint import CheckpointError, load_checkpoint

        try:
            extra = load_checkpoint(ckpt).extra
        except CheckpointError:
            if strict:
                raise
            return None
        return "train-inet" if extra.get("kind") == "inet" else "train"
    names = {p.name for p in out.iterdir() if not _ours(p.name)}
    if names and names <= {"train", "record", "eval.json"} and (out / "train" / "checkpoint.pt").is_file():
        return "demo"
    if "index.html" in names and all(n == "index.html" or fnmatch.fnmatch(n, _EPISODE) for n in names):
        return "record"
    return None


def _marked_kind(out: Path) -> str | None:
    """The kind its marker gives ``out``; None for no marker, or one that is no qweb marker."""
    marker = out / MARKER_NAME
    if not marker.is_file() or marker.is_symlink():
        return None
    try:
        data = json.loads(marker.read_text())
    except (OSError, ValueError):
        return None
    kind = data.get("kind") if isinstance(data, dict) and data.get("format") == MARKER_FORMAT else None
    return kind if kind in KINDS else None


def qweb_files(out: Path, kind: str) -> list[Path]:
    """The files in ``out`` that qweb writes in a folder of ``kind`` (by this code's names, not the marker's)."""
    found = {p for pattern in KINDS[kind].files for p in out.glob(pattern) if p.is_file() or p.is_symlink()}
    return sorted(found)


def _taken(out: Path, kind: str) -> list[Path]:
    """Whatever holds a name qweb writes in a folder of ``kind`` (files, links, folders)."""
    return sorted({p for pattern in KINDS[kind].files for p in out.glob(pattern)})


def _check(out: Path, kind: str, resume: bool, overwrite: bool, locked: bool = True) -> list[Path]:
    """Refuse ``out`` for this use, or return the files an ``overwrite`` deletes (read-only).

    ``locked=False`` (before the lock is taken) judges only what needs no lock: a folder that is
    no qweb folder, which must not even get a lock file; a qweb folder's run may be going on, so
    its own checks wait for its lock, whose refusal then names the process writing there.
    """
    spec = KINDS[kind]
    if resume and spec.resume_file and not (out / spec.resume_file).is_file():
        raise OutFolderError(f"--resume: {out} holds no {spec.resume_file} to continue; drop --resume to start a run "
                             "(with --overwrite where an earlier run left files)")
    if not out.is_dir():
        return []  # absent (created later) or not a folder at all (check_writable says so)
    entries = [p for p in out.iterdir() if not _ours(p.name)]
    found = folder_kind(out, strict=resume)
    if found is None:
        if not entries:
            return []
        clash = _taken(out, kind)
        if overwrite and not clash:
            return []
        if overwrite:
            raise OutFolderError(f"--out {out} is no qweb folder and {clash[0].relative_to(out)} there is not qweb's: "
                                 "--overwrite never replaces a file qweb did not write; choose another --out")
        hint = ", or pass --overwrite to add qweb's files beside the ones there" if spec.overwrite_flag else ""
        raise OutFolderError(f"--out {out} is not empty and is no qweb folder (no {MARKER_NAME}); choose a new or "
                             f"empty folder{hint}")
    if not locked:
        return []
    if found != kind:
        raise OutFolderError(f"--out {out} holds {KINDS[found].what}, not {spec.what}; choose another --out")
    output = [p for p in qweb_files(out, kind) if p.is_symlink() or p.stat().st_size > 0]
    if overwrite:
        return qweb_files(out, kind)
    if resume or not output:
        return []
    if spec.resume_file and (out / spec.resume_file).is_file():
        raise OutFolderError(f"{out} already holds a run; pass --resume to continue it, --overwrite to replace it, "
                             "or choose another --out")
    raise OutFolderError(f"{out} already holds {spec.what} ({output[0].relative_to(out)}, ...); pass --overwrite to "
                         "replace it or choose another --out")


class FolderLock:
    """An exclusive ``flock`` on ``folder/.qweb-run.lock``, which holds the holder's PID."""

    def __init__(self, folder: Path) -> None:
        """Name the lock of ``folder`` (nothing is taken yet)."""
        self.path = Path(folder) / LOCK_NAME
        self._fh: IO[str] | None = None

    def acquire(self) -> None:
        """Take the lock, or refuse naming the process that holds it.

        Raises:
            OutFolderError: another process holds it.
        """
        # O_NOFOLLOW: a link planted under the lock's name must not let the PID overwrite its target.
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise OutFolderError(f"--out {self.path.parent}: cannot take the lock {self.path} "
                                 f"({exc.strerror or exc})") from exc
        fh = os.fdopen(fd, "r+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = _holder(fh.read())
            fh.close()
            who = "another process" if holder is None else f"qweb process {holder}" + (
                "" if _alive(holder) else " (not running on this machine)")
            raise OutFolderError(f"--out {self.path.parent} is in use by {who}, which holds {self.path}; wait for "
                                 "it to end or choose another --out") from None
        fh.seek(0)
        previous = _holder(fh.read())
        if previous is not None and previous != os.getpid():
            logger.info("%s: taking over the stale lock of PID %d (%s)", self.path, previous,
                        "running, not holding it" if _alive(previous) else "no longer running")
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self._fh = fh

    def release(self) -> None:
        """Drop the lock (the file stays: deleting it would race with the next holder)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _holder(text: str) -> int | None:
    try:
        return int(text.split()[0])
    except (IndexError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _write_marker(out: Path, kind: str) -> None:
    if _marked_kind(out) == kind:
        return
    body = {"format": MARKER_FORMAT, "version": 1, "kind": kind, "files": list(KINDS[kind].files),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    fd, tmp = tempfile.mkstemp(dir=out, prefix=MARKER_NAME + ".")  # a fresh name: no planted link followed
    os.fchmod(fd, 0o644)
    with os.fdopen(fd, "w") as fh:
        fh.write(json.dumps(body, indent=1) + "\n")
    os.replace(tmp, out / MARKER_NAME)


def _remove(out: Path, files: list[Path]) -> None:
    """Delete qweb's own files, then the episode folders they leave empty."""
    for path in files:
        path.unlink(missing_ok=True)
    for parent in sorted({p.parent for p in files if p.parent != out}, reverse=True):
        try:
            parent.rmdir()
        except OSError:  # something else is in it: leave it
            pass
    if files:
        logger.info("--overwrite: removed %d files qweb wrote in %s", len(files), out)


@contextmanager
def claim_out_folder(out: str | os.PathLike, kind: str, *, resume: bool = False,
                     overwrite: bool = False) -> Iterator[Path]:
    """Check, mark and lock an ``--out`` folder for the ``with`` block (see the module docstring).

    Args:
        out: the folder (created when absent).
        kind: a key of :data:`KINDS`.
        resume: continue the qweb folder there.
        overwrite: replace the qweb output there (qweb's own files only).

    Yields:
        The folder, locked, with its marker.

    Raises:
        OutFolderError: the folder cannot be used so (one line); ValueError: it cannot be written.
    """
    out = Path(out)
    if resume and overwrite:
        raise OutFolderError("--resume continues the run in --out and --overwrite replaces it: pass one of them")
    _check(out, kind, resume, overwrite, locked=False)  # before anything is written: a foreign folder stays untouched
    check_writable(out)
    lock = FolderLock(out)
    lock.acquire()
    try:
        stale = _check(out, kind, resume, overwrite)  # again under the lock: another writer may have been first
        _remove(out, stale)
        _write_marker(out, kind)
        yield out
    finally:
        lock.release()
