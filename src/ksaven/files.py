"""Atomic, byte-reproducible gzip-JSON files (houses, episode sets) and the error for a bad one.

Files are written to a temporary name in the target folder, flushed to disk (``fsync``) and renamed into
place, so a reader never sees half a file, even after a power cut; they get the permissions the umask gives
(``mkstemp`` alone would make them private). Temporaries a killed writer left behind are removed once they
are an hour old (younger ones may belong to a live writer of a shared cache). JSON is written with sorted keys
and gzip with a fixed mtime and no file name, so the same content always gives the same bytes.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

STALE_SECONDS = 3600  # a temporary older than this was left by a killed writer


class FileFormatError(ValueError):
    """A file that is corrupt, of another kind, or of another format version."""


def umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def remove_stale_temporaries(path: Path) -> int:
    """Remove the ``.{name}.*.tmp`` files next to ``path`` older than :data:`STALE_SECONDS`; returns how many."""
    removed, now = 0, time.time()
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            if now - tmp.stat().st_mtime > STALE_SECONDS:
                tmp.unlink()
                removed += 1
        except FileNotFoundError:  # another process removed or renamed it
            pass
    return removed


def atomic_write(path: str | os.PathLike, write: Callable[[object], None]) -> Path:
    """``write(f)`` into a temporary file beside ``path`` (a binary file object), then fsync, chmod to what the
    umask allows and rename it into place; on any failure the temporary is removed and ``path`` is untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_directory(path.parent)
    return path


def _fsync_directory(directory: Path) -> None:
    # the rename itself reaches the disk only when the folder's entry does
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def file_digest(path: str | os.PathLike) -> str:
    """The BLAKE2b-128 hex digest of a file's bytes, read in 4 MiB blocks."""
    digest = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as f:
        while block := f.read(1 << 22):
            digest.update(block)
    return digest.hexdigest()


_VERIFIED: set[tuple[str, int, int]] = set()


def check_digests(directory: Path, digests: dict[str, str]) -> None:
    """Raise a ValueError naming the first file of ``directory`` whose bytes do not match ``digests`` (file name
    -> :func:`file_digest`). A file is hashed once per process while its size and mtime stay the same."""
    for name, expected in digests.items():
        path = directory / name
        stat = path.stat()
        key = (str(path), stat.st_size, stat.st_mtime_ns)
        if key in _VERIFIED:
            continue
        if file_digest(path) != expected:
            raise ValueError(f"{path} does not match the digest written with it (damaged or replaced)")
        _VERIFIED.add(key)


def write_json_gz(path: str | os.PathLike, data) -> Path:
    """Write ``data`` as gzip JSON to ``path`` atomically (:func:`atomic_write`)."""
    payload = json.dumps(data, separators=(",", ":"), sort_keys=True).encode()

    def write(raw) -> None:
        with gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as gz:
            gz.write(payload)

    return atomic_write(path, write)


def read_json_gz(path: str | os.PathLike, what: str = "file"):
    """Read a gzip JSON file; a missing or unreadable one raises an error naming it and the fix."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist")
    try:
        with gzip.open(path, "rb") as f:
            return json.loads(f.read())
    except (OSError, EOFError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{what} {path} is corrupt or not gzip JSON ({exc}); delete it and rebuild") from exc
