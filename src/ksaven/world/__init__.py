"""Procedural houses, their navigation grids and cameras, and the episodes of the navigation task.

Nothing here knows about any RL framework: it is plain numpy/scipy data that the sensors and envs read.
"""

from ksaven.world.episodes import (
    Episode,
    EpisodeFiles,
    EpisodeSampler,
    EpisodeSet,
    build_episode_set,
    episode_set_path,
    load_episodes,
    load_or_build_episode_set,
    save_episodes,
)
from ksaven.world.house import HouseWorld, generate_house
from ksaven.world.world import World

__all__ = [
    "Episode",
    "EpisodeFiles",
    "EpisodeSampler",
    "EpisodeSet",
    "HouseWorld",
    "World",
    "build_episode_set",
    "episode_set_path",
    "generate_house",
    "load_episodes",
    "load_or_build_episode_set",
    "save_episodes",
]
