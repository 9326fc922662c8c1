"""A scene's cached views, ``scene_observations/{scene}.pkl``, in ksaven's view format.

SoundSpaces' ``scripts/cache_observations.py`` pickles ``{(node, θ): obs}`` for every node and angle, ``obs``
holding ``"rgb"`` and ``"depth"``. Two writers exist, and both are read (through the restricted unpickler):

* before sound-spaces fb68e41, a plain dict of raw habitat-sim output: rgb uint8 (H, W, 4) RGBA and depth
  float32 (H, W) in metres, which the agent sees as ``clip(d, 0, 10) / 10``;
* since then, habitat's ``Observations`` (read as :class:`~ksaven.soundspaces.unpickle.CachedObservations`) after
  habitat-lab's sensors: rgb uint8 (H, W, 3), depth (H, W, 1) already in [0, 1].

ksaven's views are rgb uint8 [3, 128, 128] and depth [1, 128, 128] in [0, 1] per (node, heading), heading ``h``
being angle ``θ = 90 h``. Frames of another size are resized to 128 x 128 (bilinear), so networks trained on
ksaven's houses take them; SAVi's are 128 x 128 already.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from ksaven.cache import cache_root
from ksaven.files import FileFormatError
from ksaven.soundspaces.unpickle import CachedObservations, load_pickle
from ksaven.world.navigation import NUM_HEADINGS

FILE_RGB, FILE_DEPTH = "rgb", "depth"  # the observation file's field names (SoundSpaces', not ksaven keys)
RESOLUTION = 128  # ksaven's views are 128 x 128, as SAVi's
MAX_DEPTH = 10.0  # metres: habitat-lab's depth sensor clips there and divides by it


@dataclasses.dataclass
class SceneViews:
    """Views of every node at every heading: ``rgb`` uint8 [N, 4, 3, 128, 128], ``depth`` float16 [N, 4, 1, 128, 128]
    in [0, 1] (what :class:`~ksaven.sensors.vision.VisionSensor` gathers from)."""

    rgb: np.ndarray
    depth: np.ndarray


class SceneViewCache:
    """A :class:`~ksaven.sensors.vision.VisionSensor` cache over SoundSpaces scenes: ``views(scene)`` is
    ``scene.views()``, the scene's observation file read once. ``directory(scene)`` names a folder under the cache
    root for what is computed from a scene's views (the vision classifier's per-view scores,
    :class:`~ksaven.sensors.view_features.ViewFeatureSensor`), keyed by the scene's ``content_hash``.

    Args:
        root: the cache root's ``views`` folder by default.
    """

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = cache_root() / "views" if root is None else Path(root)

    def directory(self, scene) -> Path:
        return self.root / "soundspaces" / f"{scene.house_id}-{scene.content_hash[:16]}"

    def views(self, scene) -> SceneViews:
        return scene.views()


def _resized(image: np.ndarray, mode: str) -> np.ndarray:
    """float32 [C, 128, 128] of ``image`` [C, H, W]."""
    if image.shape[1:] == (RESOLUTION, RESOLUTION):
        return image.astype(np.float32, copy=False)
    t = torch.from_numpy(np.ascontiguousarray(image, dtype=np.float32))[None]
    return F.interpolate(t, size=(RESOLUTION, RESOLUTION), mode=mode, align_corners=False)[0].numpy()


def convert_observation(obs, where: str) -> tuple[np.ndarray, np.ndarray]:
    """(rgb uint8 [3, 128, 128], depth float32 [1, 128, 128] in [0, 1]) of one cached observation (either writer)."""
    if not isinstance(obs, dict) or FILE_RGB not in obs or FILE_DEPTH not in obs:
        found = sorted(obs) if isinstance(obs, dict) else type(obs).__name__
        raise FileFormatError(f"{where} is not an observation with rgb and depth (found {found})")
    rgb = np.asarray(obs[FILE_RGB])
    depth = np.asarray(obs[FILE_DEPTH], dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] not in (3, 4):
        raise FileFormatError(f"{where}: rgb of shape {rgb.shape}; expected (H, W, 3) or (H, W, 4)")
    depth = depth.reshape(depth.shape[:2]) if depth.size == rgb.shape[0] * rgb.shape[1] else None
    if depth is None:
        raise FileFormatError(f"{where}: depth of shape {np.shape(obs[FILE_DEPTH])} does not match rgb's {rgb.shape}")
    if not isinstance(obs, CachedObservations):  # raw habitat-sim output: metres
        depth = np.clip(depth, 0.0, MAX_DEPTH) / MAX_DEPTH
    rgb = rgb[:, :, :3].transpose(2, 0, 1)
    if rgb.shape[1:] != (RESOLUTION, RESOLUTION):
        rgb = np.clip(np.rint(_resized(rgb, "bilinear")), 0, 255)
    depth = np.clip(_resized(depth[None], "bilinear"), 0.0, 1.0)
    return rgb.astype(np.uint8), depth


def read_views(path: str | os.PathLike, node_ids: np.ndarray) -> SceneViews:
    """The :class:`SceneViews` of a scene's observation file for the nodes ``node_ids`` (SoundSpaces ids)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} is missing: vision on a SoundSpaces root reads each scene's cached observations "
            f"(scene_observations/, from SoundSpaces' download or its scripts/cache_observations.py)"
        )
    data = load_pickle(path)
    if not isinstance(data, dict):
        raise FileFormatError(f"{path} holds a {type(data).__name__}, not a dict of (node, angle) -> observation")
    n = len(node_ids)
    rgb = np.empty((n, NUM_HEADINGS, 3, RESOLUTION, RESOLUTION), dtype=np.uint8)
    depth = np.empty((n, NUM_HEADINGS, 1, RESOLUTION, RESOLUTION), dtype=np.float16)
    for i, node in enumerate(node_ids):
        for h in range(NUM_HEADINGS):
            key = (int(node), 90 * h)
            if key not in data:
                raise FileFormatError(
                    f"{path} has no observation of node {key[0]} at angle {key[1]}; it must hold every graph node "
                    f"at angles 0, 90, 180 and 270 (rewrite it with SoundSpaces' scripts/cache_observations.py)"
                )
            rgb[i, h], depth[i, h] = convert_observation(data[key], f"{path} [{key}]")
    return SceneViews(rgb=rgb, depth=depth)
