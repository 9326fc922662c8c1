"""The navigation task as environments: a batched TorchRL ``EnvBase`` and a gymnasium front-end.

``import ksaven`` registers the gymnasium id ``ksaven/SemanticAudioNav-v0``.
"""

from ksaven.envs.nav_env import SemanticAudioVisualNavEnv, episode_source
from ksaven.envs.sources import EpisodeSource, FixedEpisodes, SampledEpisodes
from ksaven.envs.task import NavTask

__all__ = [
    "EpisodeSource",
    "FixedEpisodes",
    "NavTask",
    "SampledEpisodes",
    "SemanticAudioVisualNavEnv",
    "episode_source",
]
