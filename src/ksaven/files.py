"""Atomic, byte-reproducible gzip-JSON files (houses, episode sets) and the error for a bad one.

Files are written to a temporary name in the target folder and renamed into place, so a reader never
sees half a file. JSON is written with sorted keys and gzip with a fixed mtime and no file name, so the
same content always gives the same bytes.
"""

from __future__ import annotations

import gzip
import json
import os
import tempfile
from pathlib import Path


class FileFormatError(ValueError):
    """A file that is corrupt, of another kind, or of another format version."""


def write_json_gz(path: str | os.PathLike, data) -> Path:
    """Write ``data`` as gzip JSON to ``path`` through a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = json.dumps(data, separators=(",", ":"), sort_keys=True).encode()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as raw, gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as gz:
            gz.write(payload)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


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
