"""Where a task's episodes come from: an endless seeded stream, or a fixed episode set.

Both answer ``episode(k)`` for the k-th episode a task starts, deterministically, and carry the ``seed``
and ``split`` that, with the episode id, seed each episode's own generator.
"""

from __future__ import annotations

from typing import Protocol

from ksaven.world.episodes import Episode, EpisodeSampler, EpisodeSet


class EpisodeSource(Protocol):
    seed: int
    split: str

    def episode(self, k: int) -> Episode: ...

    @property
    def episode_type(self) -> type[Episode]:
        """The class of its episodes (an :class:`Episode` subclass may carry more fields), for exact resume."""
        ...

    def with_seed(self, seed: int) -> EpisodeSource:
        """The same source drawing from ``seed`` (a fixed set ignores it)."""
        ...


class SampledEpisodes:
    """Episodes drawn on the fly: the k-th episode is ``sampler.episode(k)`` (training; the paper drew 367,155)."""

    def __init__(self, sampler: EpisodeSampler):
        self.sampler = sampler

    @property
    def seed(self) -> int:
        return self.sampler.seed

    @property
    def split(self) -> str:
        return self.sampler.split.name

    @property
    def max_geodesic(self) -> float | None:
        """The cap on the start's distance to the goal in metres (None: the paper's sampler)."""
        return self.sampler.max_geodesic

    def episode(self, k: int) -> Episode:
        return self.sampler.episode(k)

    @property
    def episode_type(self) -> type[Episode]:
        return Episode

    def with_seed(self, seed: int) -> SampledEpisodes:
        s = self.sampler
        return SampledEpisodes(
            EpisodeSampler(
                s.world, s.split.name, s.object_split.name, seed=seed, houses=s.houses, max_geodesic=s.max_geodesic
            )
        )

    def limit_start_distance(self, max_geodesic: float | None) -> None:
        """Episodes started from now on start at most ``max_geodesic`` m from the goal (None: no cap)."""
        if max_geodesic != self.max_geodesic:
            self.sampler = self.sampler.limited(max_geodesic)

    def __repr__(self) -> str:
        cap = "" if self.max_geodesic is None else f", max_geodesic={self.max_geodesic}"
        return f"SampledEpisodes(split={self.sampler.split.name!r}, seed={self.seed}{cap})"


class FixedEpisodes:
    """A fixed episode set, played in order and then from the start again."""

    def __init__(self, episodes: EpisodeSet):
        if len(episodes) == 0:
            raise ValueError(f"episode set of split {episodes.split!r} is empty")
        self.episodes = episodes

    @property
    def seed(self) -> int:
        return self.episodes.seed

    @property
    def split(self) -> str:
        return self.episodes.split

    def episode(self, k: int) -> Episode:
        return self.episodes[k % len(self.episodes)]

    @property
    def episode_type(self) -> type[Episode]:
        """The class of the set's episodes (``SoundSpacesEpisode`` on a SoundSpaces root)."""
        return type(self.episodes[0])

    def with_seed(self, seed: int) -> FixedEpisodes:
        return self

    def __len__(self) -> int:
        return len(self.episodes)

    def __repr__(self) -> str:
        return f"FixedEpisodes(split={self.episodes.split!r}, n={len(self.episodes)})"
