"""Checkpoint files: written atomically, read with ``weights_only=True``, refusing other kinds clearly.

A checkpoint is a dict of tensors and plain data (numbers, strings, lists, dicts): weights, optimiser
state, the epoch, the resolved config that produced it, what is needed to rebuild its model
(``model_config``) and to resume exactly (random-generator states as tensors or plain lists). Nothing in it
runs code when loaded.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path

import numpy as np
import torch

from ksaven.files import atomic_write

CHECKPOINT_FORMAT = "ksaven-checkpoint"
CHECKPOINT_VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable, of another kind, or for another model shape."""


def save_checkpoint(path: str | os.PathLike, payload: dict, kind: str) -> Path:
    """Write ``payload`` (plus format, version and ``kind``) to ``path`` atomically (``ksaven.files.atomic_write``:
    a temporary file, fsync, rename)."""
    data = {**payload, "format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "kind": kind}
    return atomic_write(path, lambda f: torch.save(data, f))


def _check_integrity(path: Path) -> None:
    """torch.save writes a zip whose members carry CRC-32s that torch.load does not check; check them here."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise CheckpointError(
            f"{path} is not a readable checkpoint ({type(exc).__name__}: {exc}); it is truncated "
            f"or not a ksaven checkpoint"
        ) from exc
    except Exception as exc:  # zlib errors and the like, from a damaged member
        raise CheckpointError(
            f"{path} is corrupt ({type(exc).__name__}: {exc}); delete it, or restore it from a copy"
        ) from exc
    if bad is not None:
        raise CheckpointError(
            f"{path} is corrupt: its member {bad} fails its CRC check; delete it, or restore it from a copy"
        )


def load_checkpoint(path: str | os.PathLike, kind: str | None = None) -> dict:
    """Read a checkpoint (``weights_only=True``); ``kind`` checks what it holds."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    _check_integrity(path)
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for corrupt or foreign files
        raise CheckpointError(f"{path} is not a readable checkpoint ({type(exc).__name__}: {exc})") from exc
    if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path} is not a ksaven checkpoint")
    if data.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{path} is checkpoint version {data.get('version')}; this ksaven reads {CHECKPOINT_VERSION}"
        )
    if kind is not None and data.get("kind") != kind:
        raise CheckpointError(f"{path} holds a {data.get('kind')!r} checkpoint, expected {kind!r}")
    return data


def to_checkpoint_data(obj):
    """``obj`` with numpy arrays and scalars as tensors and Python numbers, so ``weights_only`` loading reads it
    (dicts, lists and tuples are walked); :func:`from_checkpoint_data` turns the tensors back into arrays."""
    if isinstance(obj, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(obj).copy())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_checkpoint_data(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_checkpoint_data(v) for v in obj)
    return obj


def from_checkpoint_data(obj):
    """The inverse of :func:`to_checkpoint_data`: tensors become numpy arrays."""
    if isinstance(obj, torch.Tensor):
        return obj.numpy().copy()
    if isinstance(obj, dict):
        return {k: from_checkpoint_data(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(from_checkpoint_data(v) for v in obj)
    return obj


def weights_digest(module: torch.nn.Module) -> str:
    """The BLAKE2b-128 hex digest of ``module``'s state (every ``state_dict`` entry's name, dtype, shape and
    bytes): what a function of those weights may be cached under, as a checkpoint's content hash is for a file.

    Examples:
        >>> a, b = torch.nn.Linear(2, 2), torch.nn.Linear(2, 2)
        >>> b.load_state_dict(a.state_dict())
        <All keys matched successfully>
        >>> weights_digest(a) == weights_digest(b), len(weights_digest(a))
        (True, 32)
    """
    digest = hashlib.blake2b(digest_size=16)
    for name, tensor in module.state_dict().items():
        tensor = tensor.detach().cpu().contiguous()
        digest.update(f"{name}:{tensor.dtype}:{tuple(tensor.shape)};".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy().tobytes())
    return digest.hexdigest()
