"""The audio classifier's samples drawn on a SoundSpaces root (``ksaven pretrain audio data.world=soundspaces:ROOT``).

As SAVi's pretraining (``ss_baselines/savi/pretraining/audiogoal_dataset.py``) draws them from the root's own
sounds and RIRs: sample ``i`` of a set comes from ``SeedSequence([seed, set code, i])`` alone: a category uniformly
among the set's categories that the split's episodes sound, one of those episodes (its scene, source node and
``sound_id``), a receiver node of that scene and a heading, and a second of the clip. What the receiver hears is
:class:`~ksaven.soundspaces.audio.SoundSpacesAudioSensor`'s audio at that step (the clip's second with the tail of
the earlier ones, through the RIR file of receiver, source and azimuth), and the targets are the source's offset
in the receiver's frame and the RIR's DRR, as :mod:`ksaven.pretrain.audio` stores them for ksaven's houses.
"""

from __future__ import annotations

import numpy as np

from ksaven import ontology
from ksaven.sensors.state import to_frame
from ksaven.soundspaces.audio import SAMPLE_RATE, SoundSpacesAudioSensor
from ksaven.soundspaces.world import open_data


class SoundSpacesAudioSamples:
    """Draws and renders one set's samples on a SoundSpaces root.

    Args:
        world: ``soundspaces:ROOT`` (see :func:`~ksaven.soundspaces.world.parse_data`).
        split: the root's episode split the set draws from (its sounds are ``sounds/semantic_splits/{split}``).
        categories: the categories the set may hold (the protocol's heard or unheard objects).
        seed, set_code: sample ``i`` comes from ``SeedSequence([seed, set_code, i])``.
    """

    def __init__(self, world: str, split: str, categories, seed: int, set_code: int):
        self.world = open_data(world)
        self.seed, self.set_code = int(seed), int(set_code)
        self.episodes = self.world.episode_set(split).episodes
        self.by_category: dict[str, list[int]] = {}
        for k, e in enumerate(self.episodes):
            if e.object_category in categories:
                self.by_category.setdefault(e.object_category, []).append(k)
        self.categories = tuple(c for c in categories if c in self.by_category)
        if not self.categories:
            raise ValueError(f"no episode of the split {split!r} of {self.world} sounds any of {tuple(categories)}")
        self.sensor = SoundSpacesAudioSensor()

    def begin_shard(self) -> None:
        """A fresh sensor for each shard of samples, so its caches stay bounded by the shard."""
        self.sensor = SoundSpacesAudioSensor()

    def _seconds(self, k: int) -> int:
        episode = self.episodes[k]
        clip = self.sensor.clip(self.world.house(episode.house).layout.sound_file(episode.sound_id))
        return len(clip) // SAMPLE_RATE

    def draw(self, index: int) -> tuple[int, ...]:
        """``(scene, source node, receiver node, heading, episode, second, label)`` of sample ``index``."""
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, self.set_code, index]))
        category = self.categories[rng.integers(len(self.categories))]
        options = self.by_category[category]
        k = options[rng.integers(len(options))]
        episode = self.episodes[k]
        node = int(rng.integers(self.world.house(episode.house).nav.num_nodes))
        heading = int(rng.integers(4))
        second = int(rng.integers(self._seconds(k)))
        return episode.house, episode.goal_object, node, heading, k, second, ontology.OBJECTS.index(category)

    def render(self, info: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(audio float32 [n, 2, 16000], targets float32 [n, 3]: the source's (ahead, left) offset and the DRR) of
        the samples ``info`` [n, 7] (rows of :meth:`draw`)."""
        requests, offsets = [], np.zeros((len(info), 2))
        for row, (house, source, node, heading, k, second, _) in enumerate(info.tolist()):
            scene, episode = self.world.house(house), self.episodes[k]
            clip = scene.layout.sound_file(episode.sound_id)
            requests.append((scene, node, heading, [(clip, int(scene.node_ids[source]))], second))
            offsets[row] = scene.nav.positions[source] - scene.nav.positions[node]
        audio, ratio = self.sensor.render_many(requests)
        targets = np.concatenate([to_frame(offsets, info[:, 3].astype(np.int64)), ratio[:, None]], axis=1)
        return audio, targets.astype(np.float32)
