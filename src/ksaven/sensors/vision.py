"""What the agent sees: views rendered once per house, cached on disk, served by ``VisionSensor``.

A house's views — every node at every heading — are rendered by ``ksaven.sensors.scene`` (pybullet) the
first time the house is needed, and stored under ``<cache root>/views/r<renderer version>/<house id>-<hash>``
where the hash is that of the house file's content, so a changed house or renderer never serves stale
views. rgb (uint8) and depth (float16) are plain ``.npy`` files, memory-mapped when read: serving a view is
a copy of bytes the operating system keeps in its page cache. The label maps (object category, region
category and object instance per pixel, int8/int16) are compressed into ``labels.npz`` and read only when
asked for. A house directory is written under a temporary name and renamed into place; a file lock stops
two processes rendering the same house; a directory that fails to load is rebuilt with a warning; when the
cache cannot be written (a read-only disk), the views are kept in memory with a warning. ``ksaven.sensors.scene``
is imported only when a :class:`ViewCache` first looks for a house (for its renderer version) or renders one,
not with this module, because pybullet prints its build line on stdout when imported, and the sensors package
is imported by code that never looks (``ksaven evaluate`` of the reference agents, the audio pretraining).

Examples:
    >>> from ksaven.world.house import generate_house
    >>> from ksaven.sensors.vision import ViewCache
    >>> import tempfile
    >>> views = ViewCache(tempfile.mkdtemp()).views(generate_house(11, "tiny", size_class="small"))
    >>> views.rgb.shape[1:], views.rgb.dtype, views.depth.dtype
    ((4, 3, 128, 128), dtype('uint8'), dtype('float16'))
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
import warnings
import zipfile
from collections import OrderedDict
from pathlib import Path

import numpy as np
from filelock import FileLock

from ksaven import keys
from ksaven.cache import cache_root
from ksaven.files import FileFormatError, check_digests, file_digest, umask
from ksaven.sensors.base import Field, Sensor
from ksaven.world import camera
from ksaven.world.house import HouseWorld

VIEW_FORMAT = 1  # layout of a view directory; part of the meta check
VIEW_FILES = ("rgb.npy", "depth.npy", "labels.npz")  # hashed into meta.json, checked on load
LABELS = ("objects", "regions", "instances")
_RES = camera.RESOLUTION


@dataclasses.dataclass
class HouseViews:
    """All views of one house. ``rgb`` uint8 [N, 4, 3, 128, 128], ``depth`` float16 [N, 4, 1, 128, 128] in
    [0, 1] (metres / DEPTH_MAX); label maps, when loaded, [N, 4, 128, 128] (-1 where nothing)."""

    rgb: np.ndarray
    depth: np.ndarray
    directory: Path | None = None
    _labels: dict | None = None

    @property
    def num_nodes(self) -> int:
        return self.rgb.shape[0]

    def labels(self) -> dict[str, np.ndarray]:
        """``{"objects", "regions", "instances"}`` label maps (read from disk on first call)."""
        if self._labels is None:
            path = self.directory / "labels.npz"
            try:
                with np.load(path) as f:
                    self._labels = {name: f[name] for name in LABELS}
            except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
                raise FileFormatError(
                    f"view labels {path} are corrupt ({type(exc).__name__}: {exc}); delete "
                    f"{self.directory} and the views are rendered again"
                ) from exc
        return self._labels


def _renderer_version() -> int:
    from ksaven.sensors.scene import RENDERER_VERSION

    return RENDERER_VERSION


class ViewCache:
    """Rendered views of houses, on disk under ``root`` (default ``<cache root>/views``), loaded lazily.

    Args:
        root: the directory; ``None`` for the default under the cache root.
        max_houses: houses whose memory maps are kept open (least recently used closed first).
    """

    def __init__(self, root: str | os.PathLike | None = None, max_houses: int = 64):
        self.root = (cache_root() / "views") if root is None else Path(root)
        self.max_houses = int(max_houses)
        self._open: OrderedDict[str, HouseViews] = OrderedDict()

    def directory(self, house: HouseWorld) -> Path:
        return self.root / f"r{_renderer_version()}" / f"{house.house_id}-{house.content_hash[:16]}"

    def views(self, house: HouseWorld, progress: bool = False) -> HouseViews:
        """The views of ``house``: from memory, else from disk, else rendered (and written)."""
        key = house.content_hash
        if key in self._open:
            self._open.move_to_end(key)
            return self._open[key]
        views = self._load_or_render(house, progress)
        self._open[key] = views
        while len(self._open) > self.max_houses:
            self._open.popitem(last=False)
        return views

    def _load_or_render(self, house: HouseWorld, progress: bool) -> HouseViews:
        directory = self.directory(house)
        if directory.exists():
            views = self._try_load(directory, house)
            if views is not None:
                return views
        try:
            directory.parent.mkdir(parents=True, exist_ok=True)
            lock = FileLock(str(directory) + ".lock")
            lock.acquire()
        except OSError as exc:  # a read-only cache: render, keep in memory, say so
            warnings.warn(
                f"cannot write the view cache under {self.root} ({exc}); views of {house.house_id} "
                f"are kept in memory only — set KSAVEN_CACHE to a writable directory",
                stacklevel=3,
            )
            return self._in_memory(self._render(house, progress))
        try:
            if directory.exists():  # another process rendered it while we waited
                views = self._try_load(directory, house)
                if views is not None:
                    return views
                shutil.rmtree(directory, ignore_errors=True)
            rendered = self._render(house, progress)
            self._write(directory, house, rendered)
            return self._try_load(directory, house) or self._in_memory(rendered)
        finally:
            lock.release()

    @staticmethod
    def _render(house: HouseWorld, progress: bool) -> dict[str, np.ndarray]:
        from ksaven.sensors.scene import HouseScene

        with HouseScene(house) as scene:
            return scene.render_all(progress=progress)

    @staticmethod
    def _in_memory(rendered: dict) -> HouseViews:
        views = HouseViews(rgb=rendered[keys.RGB], depth=rendered[keys.DEPTH].astype(np.float16))
        views._labels = {name: rendered[name] for name in LABELS}
        return views

    def _write(self, directory: Path, house: HouseWorld, rendered: dict) -> None:
        tmp = Path(tempfile.mkdtemp(dir=directory.parent, prefix=f".{directory.name}."))
        try:
            np.save(tmp / "rgb.npy", np.ascontiguousarray(rendered[keys.RGB], dtype=np.uint8))
            np.save(tmp / "depth.npy", np.ascontiguousarray(rendered[keys.DEPTH], dtype=np.float16))
            np.savez_compressed(
                tmp / "labels.npz",
                objects=rendered["objects"].astype(np.int8),
                regions=rendered["regions"].astype(np.int8),
                instances=rendered["instances"].astype(np.int16),
            )
            meta = {
                "format": VIEW_FORMAT,
                "renderer": _renderer_version(),
                "house": house.house_id,
                "hash": house.content_hash,
                "nodes": int(rendered[keys.RGB].shape[0]),
                "digests": {name: file_digest(tmp / name) for name in VIEW_FILES},
            }
            (tmp / "meta.json").write_text(json.dumps(meta))
            os.chmod(tmp, 0o777 & ~umask())  # mkdtemp makes it private; a shared cache must be readable
            os.replace(tmp, directory)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _try_load(self, directory: Path, house: HouseWorld) -> HouseViews | None:
        try:
            meta = json.loads((directory / "meta.json").read_text())
            expected = {"format": VIEW_FORMAT, "renderer": _renderer_version(), "hash": house.content_hash}
            if any(meta.get(k) != v for k, v in expected.items()):
                raise ValueError(f"written for {meta}, expected {expected}")
            rgb = np.load(directory / "rgb.npy", mmap_mode="r")
            depth = np.load(directory / "depth.npy", mmap_mode="r")
            n = house.nav.num_nodes
            if rgb.shape != (n, 4, 3, _RES, _RES) or depth.shape != (n, 4, 1, _RES, _RES):
                raise ValueError(f"arrays of shape {rgb.shape} and {depth.shape} for a house of {n} nodes")
            if not (directory / "labels.npz").exists():
                raise ValueError("labels.npz is missing")
            check_digests(directory, meta.get("digests", {}))  # a cache written before digests is trusted
            return HouseViews(rgb=rgb, depth=depth, directory=directory)
        except (OSError, ValueError, json.JSONDecodeError) as exc:
            warnings.warn(f"rebuilding the views in {directory}: {exc}", stacklevel=4)
            shutil.rmtree(directory, ignore_errors=True)
            return None


class VisionSensor(Sensor):
    """``rgb`` uint8 [3, 128, 128] and ``depth`` float32 [1, 128, 128] (metres / 10, in [0, 1]) of the
    current node and heading; with ``labels=True`` also the privileged per-pixel object and region
    categories (int64 [128, 128], -1 where none).

    Args:
        cache: where views come from; a :class:`ViewCache` at the default root if None.
        labels: also observe the label maps.
    """

    def __init__(self, cache: ViewCache | None = None, labels: bool = False):
        self.cache = ViewCache() if cache is None else cache
        self.labels = labels
        self.fields = (
            Field(keys.RGB, (3, _RES, _RES), np.uint8, low=0, high=255),
            Field(keys.DEPTH, (1, _RES, _RES), np.float32, low=0.0, high=1.0),
        ) + (
            (
                Field(keys.OBJECT_LABELS, (_RES, _RES), np.int64, low=-1, high=20, privileged=True),
                Field(keys.REGION_LABELS, (_RES, _RES), np.int64, low=-1, high=23, privileged=True),
            )
            if labels
            else ()
        )

    def observe(self, task, rows):
        rows = np.asarray(rows)
        rgb = np.empty((len(rows), 3, _RES, _RES), dtype=np.uint8)
        depth = np.empty((len(rows), 1, _RES, _RES), dtype=np.float32)
        out = {keys.RGB: rgb, keys.DEPTH: depth}
        if self.labels:
            out[keys.OBJECT_LABELS] = np.empty((len(rows), _RES, _RES), dtype=np.int64)
            out[keys.REGION_LABELS] = np.empty((len(rows), _RES, _RES), dtype=np.int64)
        houses = task.house_index[rows]
        for house in np.unique(houses):  # one gather per house, not one copy per row
            i = np.nonzero(houses == house)[0]
            views = self.cache.views(task.house(int(rows[i[0]])))
            node, heading = task.node[rows[i]], task.heading[rows[i]]
            rgb[i] = views.rgb[node, heading]
            depth[i] = views.depth[node, heading]
            if self.labels:
                labels = views.labels()
                out[keys.OBJECT_LABELS][i] = labels["objects"][node, heading]
                out[keys.REGION_LABELS][i] = labels["regions"][node, heading]
        return out
