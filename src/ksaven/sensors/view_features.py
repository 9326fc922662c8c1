"""``ViewFeatureSensor``: a fixed function of the view, computed once for every view of a house and gathered.

An agent sees one of a house's node x heading views, so anything computed from the view alone — a frozen
classifier's scores, and in stage 2 the frozen GEN^v's embedding of those scores — is a table of
``[nodes, 4, K]`` per house. The sensor computes a house's table the first time an episode enters it, in
batches of ``batch_size`` views in node order (so the numbers do not depend on which episodes came first),
keeps it in memory and writes it beside the view cache, under
``<view cache root>/features/r<renderer version>/<digest>/<house id>-<house hash>.npy``, where ``digest``
names the function (for a classifier, its checkpoint's content hash): a new checkpoint, house or renderer
never reads another's table. Each step then costs a gather, where computing the function per step costs a
forward pass of the new views (``ksaven.transforms.ClassifierScores`` does that for images of any env).

A sensor with a ``source`` (another ViewFeatureSensor) computes its table from the source's table instead of
from the views: GEN^v's embedding is a function of the classifier's scores, so its table costs one GEN pass
over the scores table, and the classifier runs once per view for both. Its digest names both functions (the
source's digest and its own, hashed together), so a table of one classifier and GEN is never read for another.

The functions are given, not built here: sensors know no networks (``ksaven.train.env.agent_sensors`` pairs
these sensors with a ``ksaven.transforms.FrozenClassifier`` and stage 2's frozen GEN^v).
"""

from __future__ import annotations

import hashlib
import warnings
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from ksaven.files import atomic_write
from ksaven.sensors.base import Field, Sensor
from ksaven.sensors.vision import ViewCache
from ksaven.world.house import HouseWorld


class ViewFeatureSensor(Sensor):
    """``key``: float32 [size], ``feature`` of the current view, looked up in its house's table.

    Args:
        key: the observation key (from ``ksaven.keys``).
        feature: views uint8 [B, 3, 128, 128] (a tensor) -> float [B, size]; called without gradients. With a
            ``source``: the source's feature float32 [B, source.size] -> float [B, size].
        size: the feature's length.
        digest: a string naming ``feature`` exactly (a checkpoint's content hash): the tables' disk key. With a
            ``source`` the key is this digest and the source's hashed together (``self.digest``).
        source: a sensor whose table this one's is computed from, view by view (``feature`` of its rows).
        cache: where the views come from (and beside which the tables are written); the default ViewCache, or
            the source's.
        batch_size: views per call of ``feature`` when a table is computed.
        low, high: bounds of the feature's values (scores: 0 and 1), for its spec.
        max_houses: tables kept in memory (least recently used dropped first).
    """

    def __init__(
        self,
        key: str,
        feature: Callable[[torch.Tensor], torch.Tensor],
        size: int,
        digest: str,
        *,
        source: ViewFeatureSensor | None = None,
        cache: ViewCache | None = None,
        batch_size: int = 64,
        low: float | None = None,
        high: float | None = None,
        max_houses: int = 256,
    ):
        if batch_size < 1:
            raise ValueError(f"batch_size={batch_size}; it must be at least 1")
        if not digest:
            raise ValueError("digest is empty: name the feature (e.g. its checkpoint's content hash)")
        digest = str(digest)
        if source is not None:
            digest = hashlib.blake2b(f"{source.digest}/{digest}".encode(), digest_size=16).hexdigest()
            cache = source.cache if cache is None else cache
        self.feature, self.digest, self.size, self.source = feature, digest, int(size), source
        self.cache = ViewCache() if cache is None else cache
        self.batch_size, self.max_houses = int(batch_size), int(max_houses)
        self.fields = (Field(key, (self.size,), np.float32, low=low, high=high),)
        self._tables: OrderedDict[str, np.ndarray] = OrderedDict()

    def path(self, house: HouseWorld) -> Path:
        """Where ``house``'s table is kept on disk."""
        views = self.cache.directory(house)
        return self.cache.root / "features" / views.parent.name / self.digest[:32] / f"{views.name}.npy"

    def table(self, house: HouseWorld) -> np.ndarray:
        """float32 [nodes, 4, size]: the feature of every view of ``house`` (from memory, disk, or computed)."""
        key = house.content_hash
        if key in self._tables:
            self._tables.move_to_end(key)
            return self._tables[key]
        table = self._load(house)
        if table is None:
            table = self.compute(house)
            self._save(house, table)
        self._tables[key] = table
        while len(self._tables) > self.max_houses:
            self._tables.popitem(last=False)
        return table

    def compute(self, house: HouseWorld) -> np.ndarray:
        """The table of ``house``, computed from its views or its source's table (not cached)."""
        inputs = self.cache.views(house).rgb if self.source is None else self.source.table(house)
        flat = inputs.reshape(-1, *inputs.shape[2:])
        out = np.empty((len(flat), self.size), dtype=np.float32)
        with torch.no_grad():
            for start in range(0, len(flat), self.batch_size):
                batch = torch.from_numpy(np.array(flat[start : start + self.batch_size]))  # a writable copy
                values = self.feature(batch)
                if tuple(values.shape) != (len(batch), self.size):
                    raise ValueError(
                        f"the feature of {self.fields[0].key!r} returned shape {tuple(values.shape)} for "
                        f"{len(batch)} views; expected ({len(batch)}, {self.size})"
                    )
                out[start : start + len(batch)] = values.float().cpu().numpy()
        return out.reshape(*inputs.shape[:2], self.size)

    def _load(self, house: HouseWorld) -> np.ndarray | None:
        path = self.path(house)
        if not path.exists():
            return None
        try:
            table = np.load(path)
        except (OSError, ValueError, EOFError) as exc:
            warnings.warn(f"recomputing {path}: {type(exc).__name__}: {exc}", stacklevel=3)
            return None
        expected = (house.nav.num_nodes, 4, self.size)
        if table.shape != expected or table.dtype != np.float32:
            warnings.warn(f"recomputing {path}: {table.dtype} {table.shape}, expected float32 {expected}", stacklevel=3)
            return None
        return table

    def _save(self, house: HouseWorld, table: np.ndarray) -> None:
        try:
            atomic_write(self.path(house), lambda f: np.save(f, table))
        except OSError as exc:  # a read-only cache: the table lives in memory only
            warnings.warn(
                f"cannot write {self.path(house)} ({exc}); the {self.fields[0].key} table of {house.house_id} "
                "is kept in memory only — set KSAVEN_CACHE to a writable directory",
                stacklevel=3,
            )

    def observe(self, task, rows):
        rows = np.asarray(rows)
        out = np.empty((len(rows), self.size), dtype=np.float32)
        houses = task.house_index[rows]
        for house in np.unique(houses):  # one gather per house
            i = np.nonzero(houses == house)[0]
            table = self.table(task.house(int(rows[i[0]])))
            out[i] = table[task.node[rows[i]], task.heading[rows[i]]]
        return {self.fields[0].key: out}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.fields[0].key}, digest {self.digest[:12]})"
