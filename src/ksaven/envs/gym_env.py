"""``SemanticAudioNavGymEnv``: the navigation task as a gymnasium ``Env`` (one episode slot).

Registered as ``ksaven/SemanticAudioNav-v0`` when ``ksaven`` is imported::

    import gymnasium, ksaven
    env = gymnasium.make("ksaven/SemanticAudioNav-v0")          # training episodes
    env = gymnasium.make("ksaven/SemanticAudioNav-v0", episodes="UH/US")

Observations are a ``Dict`` of the sensors' fields (``bool`` fields as ``MultiBinary`` int8). The
``info`` of the step that ends an episode carries its metrics: ``success``, ``spl``, ``sna``,
``distance_to_goal`` and ``sws`` (plus ``path_length`` and ``num_actions``); every ``info`` carries
``episode_id``. ``reset(seed=s)`` restarts the episode stream from seed ``s``.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from ksaven import keys
from ksaven.envs.nav_env import episode_source
from ksaven.envs.task import NavTask
from ksaven.sensors import Sensor, default_sensors
from ksaven.sensors.base import Field
from ksaven.world.episodes import MAX_STEPS
from ksaven.world.navigation import NUM_ACTIONS
from ksaven.world.world import World

GYM_ID = "ksaven/SemanticAudioNav-v0"


def field_space(field: Field) -> spaces.Space:
    """The gymnasium space of a sensor field."""
    if field.categories is not None and field.shape == ():
        return spaces.Discrete(field.categories)
    if np.dtype(field.dtype) == np.bool_:
        return spaces.MultiBinary(list(field.shape))
    low = -np.inf if field.low is None else field.low
    high = np.inf if field.high is None else field.high
    return spaces.Box(low=low, high=high, shape=field.shape, dtype=field.dtype)


class SemanticAudioNavGymEnv(gymnasium.Env):
    """One slot of the navigation task behind gymnasium's API; arguments as for the TorchRL env."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        *,
        world: World | None = None,
        episodes=None,
        object_split: str = "default",
        seed: int = 0,
        sensors: list[Sensor] | None = None,
        max_steps: int = MAX_STEPS,
    ):
        self.world = World() if world is None else world
        source = episode_source(self.world, episodes, object_split=object_split, seed=seed)
        self.task = NavTask(1, self.world, source, default_sensors() if sensors is None else sensors, max_steps)
        self.observation_space = spaces.Dict({f.key: field_space(f) for f in self.task.fields})
        self.action_space = spaces.Discrete(NUM_ACTIONS)

    def _observation(self) -> dict:
        out = {}
        for f in self.task.fields:
            value = self.task.obs[f.key][0]
            if np.dtype(f.dtype) == np.bool_:
                value = value.astype(np.int8)
            elif f.shape == () and f.categories is not None:
                value = int(value)
            else:
                value = value.copy()
            out[f.key] = value
        return out

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.task.reseed(seed)
        self.task.reset()
        return self._observation(), {keys.EPISODE_ID: int(self.task.episode_ids[0])}

    def step(self, action):
        if not self.action_space.contains(np.int64(action) if np.isscalar(action) else action):
            raise ValueError(f"action {action!r} is not in {self.action_space}: expected an int in 0..{NUM_ACTIONS - 1}")
        result = self.task.step(np.array([int(action)]))
        info = {keys.EPISODE_ID: int(self.task.episode_ids[0])}
        if result.done[0]:
            info.update({name: float(value[0]) for name, value in result.metrics.items()})
        return self._observation(), float(result.reward[0]), bool(result.terminated[0]), bool(result.truncated[0]), info
