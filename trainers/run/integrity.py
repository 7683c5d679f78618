"""Integrity of the files ``torch.save`` writes: the zip's CRCs and a digest of the payload.

``torch.load`` reads a zip archive without checking its members' CRC-32s, so a flipped bit in a
tensor's bytes loads as a wrong weight. :func:`check_archive` verifies every CRC before anything is
unpickled, and a file written with :func:`with_digest` carries a SHA-256 over everything in it (the
tensors' dtypes, shapes and bytes, and every plain value), which :func:`check_digest` recomputes
after loading. The digest is no signature: whoever can write the file can recompute it; it catches
what a disk, a copy or a careless edit does to a file, not a forger.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import zipfile
from typing import Any

import torch

DIGEST_KEY = "digest"
"""Where a payload keeps the SHA-256 (hex) of the rest of itself."""


class IntegrityError(ValueError):
    """A file whose bytes are not the ones written."""


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of a file's bytes, read in blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def payload_digest(payload: Any) -> str:
    """SHA-256 (hex) of a tree of dicts, lists, tensors and plain values.

    Dicts are fed in key order, lists and tuples alike (a round trip may turn one into the
    other), tensors as dtype, shape and raw bytes, other values as their type and ``repr``.
    """
    h = hashlib.sha256()
    _feed(h, payload)
    return h.hexdigest()


def _feed(h: Any, obj: Any) -> None:  # noqa: C901 - one branch per kind of value
    if isinstance(obj, torch.Tensor):
        t = obj.detach().cpu().contiguous().reshape(-1)
        h.update(f"T{t.dtype}{tuple(obj.shape)}:".encode())
        h.update(t.view(torch.uint8).numpy() if t.numel() else b"")
    elif isinstance(obj, dict):
        h.update(f"D{len(obj)}:".encode())
        for key in sorted(obj, key=lambda k: (type(k).__name__, repr(k))):
            _feed(h, key)
            _feed(h, obj[key])
    elif isinstance(obj, (list, tuple)):
        h.update(f"L{len(obj)}:".encode())
        for item in obj:
            _feed(h, item)
    elif isinstance(obj, str):
        data = obj.encode("utf-8", "surrogatepass")
        h.update(f"S{len(data)}:".encode())
        h.update(data)
    elif isinstance(obj, bytes):
        h.update(f"B{len(obj)}:".encode())
        h.update(obj)
    else:  # None, bool, int, float (repr round-trips floats exactly) and torch's own plain types
        text = f"{type(obj).__name__}={obj!r}".encode()
        h.update(f"V{len(text)}:".encode())
        h.update(text)


def with_digest(payload: dict[str, Any]) -> dict[str, Any]:
    """``payload`` plus its digest under :data:`DIGEST_KEY`."""
    body = {k: v for k, v in payload.items() if k != DIGEST_KEY}
    return {**body, DIGEST_KEY: payload_digest(body)}


def check_digest(payload: dict[str, Any]) -> bool:
    """Whether ``payload`` matches its digest; False when it has none (written before digests).

    Raises:
        IntegrityError: when the digest is there and the contents differ from it.
    """
    if DIGEST_KEY not in payload:
        return False
    body = {k: v for k, v in payload.items() if k != DIGEST_KEY}
    if payload[DIGEST_KEY] != payload_digest(body):
        raise IntegrityError("its contents do not match the digest written with them")
    return True


def check_archive(path: str | os.PathLike) -> None:
    """Verify the CRC-32 of every member of a zip archive (what ``torch.save`` writes).

    A file that is no zip at all is left to ``torch.load`` to refuse.

    Raises:
        IntegrityError: a member whose bytes fail its CRC, or an archive that cannot be read.
    """
    if not zipfile.is_zipfile(path):
        return
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:  # zlib errors are ValueErrors too
        raise IntegrityError(f"unreadable archive ({exc})") from exc
    if bad is not None:
        raise IntegrityError(f"{bad} fails its CRC check")


def save_verified(payload: dict[str, Any], path: str | os.PathLike) -> None:
    """``torch.save`` ``payload`` with its digest, atomically (temp file in the folder, then ``os.replace``).

    A save that fails or is interrupted part-way (a full disk, Ctrl-C) leaves the file that was
    there before untouched and takes its temp file away.
    """
    path = os.fspath(path)
    tmp = path + ".tmp"
    try:
        torch.save(with_digest(payload), tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
