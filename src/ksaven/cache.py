"""Where ksaven keeps what it builds (houses, episode sets, later rendered views and checkpoints).

The cache root is, in order: the ``root`` argument, the ``KSAVEN_CACHE`` environment variable, then
``~/.cache/ksaven``. Everything under it is rebuilt on demand, so deleting it is always safe.
"""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "KSAVEN_CACHE"


def cache_root(root: str | os.PathLike | None = None) -> Path:
    """The cache root directory (not created here)."""
    if root is not None:
        return Path(root).expanduser()
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "ksaven"
