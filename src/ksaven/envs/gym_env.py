"""``SemanticAudioNavGymEnv``: the navigation task as a gymnasium ``Env`` (one episode slot).

Registered as ``ksaven/SemanticAudioNav-v0`` (``max_episode_steps=500``) when ``ksaven`` is imported::

    import gymnasium, ksaven
    env = gymnasium.make("ksaven/SemanticAudioNav-v0")                   # training episodes
    env = gymnasium.make("ksaven/SemanticAudioNav-v0", episodes="UH/US")  # a test split
    env = gymnasium.make("ksaven/SemanticAudioNav-v0", privileged=True)   # oracle and diagnostic agents
    env = gymnasium.make("ksaven/SemanticAudioNav-v0", data="soundspaces:/path/to/sound-spaces/data")

**Observation**: a ``Dict`` of what an agent may read: ``rgb`` uint8 [3, 128, 128], ``depth`` float32
[1, 128, 128] in [0, 1], ``audio`` float32 [2, 16000] in [-1, 1], ``pose`` float32 [4] (x, y in metres and
t in steps, each within ``max_steps`` of 0; heading in [-pi, pi]), and the non-privileged fields of any
sensors you add. The goal's one-hot ``category`` float32 [21] is left out, as the semantic task gives no
category; ``category=True`` adds it (the AudioObjectGoal baseline's input).

**Ground truth is in ``info``**, not in the observation: the privileged fields (``keys.PRIVILEGED``:
``goal_rel``, ``sound_on``, ``drr``, and ``at_viewpoint``, ``oracle_action``, ``oracle_optimal`` or the label
maps where their sensors are added) and ``episode_id``. Every ``info`` carries them, as numpy arrays of the
sensors' dtypes (``episode_id`` as an int), with the category when it is not observed. ``privileged=True``
puts the privileged fields and ``episode_id`` back into the observation, as earlier versions had them (bool fields
as ``MultiBinary(n)``, int8). The ``info`` of the step that ends an episode also carries its metrics:
``success``, ``spl``, ``sna``, ``distance_to_goal`` and ``sws`` (plus ``path_length`` and ``num_actions``).

**Seeding** follows gymnasium: ``reset(seed=s)`` restarts the episode stream from seed ``s``, reproducibly;
``reset()`` goes on with the stream. When neither the constructor nor a reset has had a seed, the first
``reset()`` draws the stream's seed from the env's ``np_random`` (fresh entropy), so unseeded copies
(``gymnasium.make_vec``) run different episodes; ``seed=s`` in the constructor fixes the stream as
``reset(seed=s)`` does (``seed=0`` gives the stream every unseeded env ran in earlier versions). An
``EpisodeSource`` passed as ``episodes`` is reseeded the same way. A fixed episode set (a test split) is
played in order from its first episode whatever the seed.

**Rendering**: with ``render_mode="rgb_array"``, ``render()`` returns the egocentric view, uint8
[128, 128, 3], so ``gymnasium.wrappers.RecordVideo`` records what the agent sees.

**Processes**: ``gymnasium.make`` leaves the multiprocessing start method as the user had it (this module's
package imports torchrl, whose import sets ``spawn`` when none was set; the registered entry point puts it
back). An env built in a process forked after this module was imported (``AsyncVectorEnv`` workers under
``fork``) runs torch on one thread, as torch's thread pool does not survive a fork.

``max_steps`` truncates episodes in the task, which reports their metrics; ``max_episode_steps`` is
gymnasium's ``TimeLimit`` on top (500 by default): to run longer episodes, raise both.
"""

from __future__ import annotations

import os

import gymnasium
import numpy as np
import torch
from gymnasium import spaces

from ksaven import keys
from ksaven.envs.nav_env import episode_source
from ksaven.envs.task import NavTask
from ksaven.sensors import Sensor, default_sensors
from ksaven.sensors.base import Field
from ksaven.soundspaces.world import open_data
from ksaven.world.episodes import MAX_STEPS
from ksaven.world.navigation import NUM_ACTIONS
from ksaven.world.world import World

GYM_ID = "ksaven/SemanticAudioNav-v0"

_STREAM_SEEDS = 2**31  # the range unseeded envs draw their episode stream's seed from
_IMPORTED_IN = os.getpid()  # another pid later: this process was forked after the import


def _one_thread_if_forked() -> None:
    """One torch thread in a process forked after this module was imported (``AsyncVectorEnv`` workers under
    the ``fork`` start method): torch's OpenMP thread pool does not survive a fork, and the audio sensor's
    first multi-threaded FFT in the child would wait for the parent's threads forever."""
    if os.getpid() != _IMPORTED_IN:
        torch.set_num_threads(1)


def field_space(field: Field) -> spaces.Space:
    """The gymnasium space of a sensor field: ``Discrete`` for a categorical scalar, ``MultiBinary(n)`` for
    a bool vector (int8 values), ``Box`` otherwise."""
    if field.categories is not None and field.shape == ():
        return spaces.Discrete(field.categories)
    if np.dtype(field.dtype) == np.bool_:
        if len(field.shape) == 1:
            return spaces.MultiBinary(field.shape[0])
        if field.shape == ():
            return spaces.Discrete(2)
        return spaces.Box(low=0, high=1, shape=field.shape, dtype=np.int8)
    low = -np.inf if field.low is None else field.low
    high = np.inf if field.high is None else field.high
    return spaces.Box(low=low, high=high, shape=field.shape, dtype=field.dtype)


def pose_space(max_steps: int) -> spaces.Box:
    """``pose`` (x, y, heading, t): one step moves the agent at most 1 m, so |x|, |y| and t stay within
    ``max_steps``; the heading is in [-pi, pi]."""
    m = float(max_steps)
    low, high = np.array([-m, -m, -np.pi, 0.0], np.float32), np.array([m, m, np.pi, m], np.float32)
    return spaces.Box(low=low, high=high, dtype=np.float32)


class SemanticAudioNavGymEnv(gymnasium.Env):
    """One slot of the navigation task behind gymnasium's API (see the module docstring).

    Args:
        world: the houses (the default world of 85 if None).
        num_houses, world_seed: the world to build when ``world`` is None (85 houses, seed 0 by default); the
            same spelling as the configs and the ``ksaven`` command line.
        data: ``soundspaces:ROOT`` (or ``soundspaces/mp3d:ROOT``, ``soundspaces/replica:ROOT``): a SoundSpaces data
            root as the world (``ksaven.soundspaces``; its ``train`` episodes unless ``episodes`` names a split).
        episodes: ``None``/``"train"`` (sampled training episodes), a split name, an ``EpisodeSet`` or an
            ``EpisodeSource`` (then reseeded like the sampled stream, see ``seed``).
        object_split: which objects are heard.
        seed: fixes the episode stream (as ``reset(seed=seed)``); None: drawn from ``np_random`` on the first
            unseeded reset.
        sensors: observation providers (``default_sensors()`` if None).
        max_steps: actions before the task truncates an episode.
        privileged: also observe the privileged fields and ``episode_id`` (otherwise only in ``info``).
        category: also observe the goal's one-hot ``category``.
        render_mode: None or ``"rgb_array"`` (the egocentric view, uint8 [128, 128, 3]).

    Examples:
        >>> import gymnasium, ksaven
        >>> from ksaven.world import World
        >>> env = gymnasium.make("ksaven/SemanticAudioNav-v0", world=World(num_houses=6, cache_dir=None))
        >>> sorted(env.observation_space)
        ['audio', 'depth', 'pose', 'rgb']
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        *,
        world: World | None = None,
        num_houses: int | None = None,
        world_seed: int | None = None,
        data: str | None = None,
        episodes=None,
        object_split: str = "default",
        seed: int | None = None,
        sensors: list[Sensor] | None = None,
        max_steps: int = MAX_STEPS,
        privileged: bool = False,
        category: bool = False,
        render_mode: str | None = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is not supported; expected None or 'rgb_array'")
        _one_thread_if_forked()
        if sum((world is not None, num_houses is not None or world_seed is not None, data is not None)) > 1:
            raise ValueError("pass one of world=, num_houses= / world_seed= and data=")
        if data is not None:
            world = open_data(data)
        if world is None:
            world = World(seed=world_seed or 0, **({} if num_houses is None else {"num_houses": num_houses}))
        self.world = world
        source = episode_source(self.world, episodes, object_split=object_split)
        sensors = default_sensors(world=self.world) if sensors is None else sensors
        self.task = NavTask(1, self.world, source, sensors, max_steps)
        self._stream_seeded = seed is not None
        if seed is not None:
            self.task.reseed(seed)
        hidden = set() if category else {keys.CATEGORY}
        if not privileged:
            hidden |= {keys.EPISODE_ID, *(f.key for f in self.task.fields if f.privileged)}
        self._observed = tuple(f for f in self.task.fields if f.key not in hidden)
        self._hidden = tuple(f for f in self.task.fields if f.key in hidden and f.key != keys.EPISODE_ID)
        self.observation_space = spaces.Dict(
            {f.key: pose_space(self.task.max_steps) if f.key == keys.POSE else field_space(f) for f in self._observed}
        )
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        if render_mode is not None and keys.RGB not in self.task.obs:
            raise ValueError(
                f"render_mode={render_mode!r} renders the rgb view, and no sensor provides {keys.RGB!r}; "
                f"add a VisionSensor or leave render_mode None"
            )
        self.render_mode = render_mode

    def _observation(self) -> dict:
        out = {}
        for f in self._observed:
            value = self.task.obs[f.key][0]
            if np.dtype(f.dtype) == np.bool_:
                value = int(value) if f.shape == () else value.astype(np.int8)
            elif f.shape == () and f.categories is not None:
                value = int(value)
            else:
                value = value.copy()
            out[f.key] = value
        return out

    def _info(self) -> dict:
        info = {keys.EPISODE_ID: int(self.task.episode_ids[0])}
        info.update({f.key: self.task.obs[f.key][0].copy() for f in self._hidden})
        return info

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.task.reseed(seed)
        elif not self._stream_seeded:
            self.task.reseed(int(self.np_random.integers(_STREAM_SEEDS)))
        self._stream_seeded = True
        self.task.reset()
        return self._observation(), self._info()

    def step(self, action):
        value = np.asarray(action)
        integral = value.shape == () and (
            np.issubdtype(value.dtype, np.integer)
            or (np.issubdtype(value.dtype, np.floating) and np.isfinite(value) and value == np.round(value))
        )
        if not integral or value.dtype == np.bool_ or not self.action_space.contains(np.int64(value)):
            raise ValueError(
                f"action {action!r} is not in {self.action_space}: expected an int in 0..{NUM_ACTIONS - 1}"
            )
        result = self.task.step(np.array([int(action)]))
        info = self._info()
        if result.done[0]:
            info.update({name: float(value[0]) for name, value in result.metrics.items()})
        return self._observation(), float(result.reward[0]), bool(result.terminated[0]), bool(result.truncated[0]), info

    def render(self) -> np.ndarray | None:
        """The egocentric view, uint8 [128, 128, 3] (height, width, channel), when ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            return None
        return np.ascontiguousarray(self.task.obs[keys.RGB][0].transpose(1, 2, 0))
