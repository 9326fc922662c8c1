"""``SemanticAudioVisualNavEnv``: the navigation task as a natively batched TorchRL environment.

The env is a thin front-end over :class:`~ksaven.envs.task.NavTask`: specs come from the sensors'
fields, ``_reset`` honours the ``"_reset"`` mask (only flagged rows start new episodes), ``_step``
returns the next observations, the reward [N, 1], ``done``/``terminated``/``truncated`` [N, 1] and, on
the step that ends an episode, the episode's metrics under ``("metrics", name)`` (zeros otherwise).

Examples:
    >>> from ksaven.envs import SemanticAudioVisualNavEnv
    >>> from ksaven.world import World
    >>> env = SemanticAudioVisualNavEnv(num_envs=4, world=World(num_houses=6, cache_dir=None))
    >>> td = env.reset()
    >>> td["pose"].shape, td["category"].shape
    (torch.Size([4, 4]), torch.Size([4, 21]))
    >>> td = env.rand_step(td)
    >>> td["next", "reward"].shape, td["next", "metrics", "spl"].shape
    (torch.Size([4, 1]), torch.Size([4, 1]))
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from ksaven import keys
from ksaven.envs.sources import EpisodeSource, FixedEpisodes, SampledEpisodes
from ksaven.envs.task import METRIC_FIELDS, NavTask
from ksaven.sensors import Sensor, default_sensors
from ksaven.sensors.base import Field
from ksaven.world.episodes import MAX_STEPS, EpisodeFiles, EpisodeSampler, EpisodeSet, load_or_build_episode_set
from ksaven.world.navigation import NUM_ACTIONS
from ksaven.world.world import World


def episode_source(
    world: World,
    episodes: str | EpisodeSet | EpisodeSource | None = None,
    object_split: str = "default",
    seed: int = 0,
) -> EpisodeSource:
    """Resolve what episodes an env runs.

    ``None`` or ``"train"``: training episodes sampled on the fly from ``seed``; a split name (``val``,
    ``SH/HS``, ``SH/US``, ``UH/HS``, ``UH/US``): that episode set, loaded from the world's cache or built;
    an ``EpisodeSet`` or an ``EpisodeSource``: as given. A world whose episodes are files
    (:class:`~ksaven.world.episodes.EpisodeFiles`, a SoundSpaces root) plays its split's episodes in order, ``train``
    for None.
    """
    if isinstance(world, EpisodeFiles) and (episodes is None or isinstance(episodes, str)):
        return FixedEpisodes(world.episode_set(episodes or "train"))
    if episodes is None or episodes == "train":
        return SampledEpisodes(EpisodeSampler(world, "train", object_split=object_split, seed=seed))
    if isinstance(episodes, str):
        return FixedEpisodes(load_or_build_episode_set(world, episodes, object_split=object_split))
    if isinstance(episodes, EpisodeSet):
        return FixedEpisodes(episodes)
    if hasattr(episodes, "episode") and hasattr(episodes, "seed"):
        return episodes
    raise TypeError(f"episodes must be a split name, an EpisodeSet or an EpisodeSource, got {type(episodes).__name__}")


def field_spec(field: Field, batch: torch.Size, device) -> Bounded | Categorical | Unbounded:
    """The TorchRL spec of a sensor field, with the env's batch dimensions in front."""
    shape = torch.Size([*batch, *field.shape])
    dtype = torch.from_numpy(np.zeros((), dtype=field.dtype)).dtype
    if field.categories is not None:
        return Categorical(field.categories, shape=shape, dtype=dtype, device=device)
    if dtype is torch.bool:
        return Categorical(2, shape=shape, dtype=torch.bool, device=device)
    if field.low is not None and field.high is not None:
        return Bounded(field.low, field.high, shape=shape, dtype=dtype, device=device)
    return Unbounded(shape=shape, dtype=dtype, device=device)


class SemanticAudioVisualNavEnv(EnvBase):
    """The semantic audio-visual navigation task, batched over ``num_envs`` episode slots.

    Args:
        num_envs: batch size N (``batch_size == [N]``).
        world: the houses; the default world (85 houses, seed 0, built lazily and cached) if None.
        episodes: what to run (see :func:`episode_source`); training episodes if None.
        object_split: which objects are heard, when episodes are given by split name.
        seed: seed of sampled training episodes; :meth:`set_seed` changes it.
        sensors: observation providers; :func:`ksaven.sensors.default_sensors` (of the world) if None.
        max_steps: actions before an episode is truncated (500).
        device: where the tensors go (the simulation itself runs on the CPU).
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int = 1,
        *,
        world: World | None = None,
        episodes: str | EpisodeSet | EpisodeSource | None = None,
        object_split: str = "default",
        seed: int = 0,
        sensors: list[Sensor] | None = None,
        max_steps: int = MAX_STEPS,
        device: str | torch.device = "cpu",
    ):
        super().__init__(batch_size=torch.Size([int(num_envs)]), device=device)
        self.world = World() if world is None else world
        self._object_split = object_split
        source = episode_source(self.world, episodes, object_split=object_split, seed=seed)
        self.task = NavTask(
            int(num_envs),
            self.world,
            source,
            default_sensors(world=self.world) if sensors is None else sensors,
            max_steps,
        )
        self._make_specs()

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        batch, device = self.batch_size, self.device
        observations = {f.key: field_spec(f, batch, device) for f in self.task.fields}
        observations[keys.METRICS] = Composite(
            {f.key: field_spec(f, batch, device) for f in METRIC_FIELDS}, shape=batch, device=device
        )
        self.observation_spec = Composite(observations, shape=batch, device=device)
        self.action_spec = Categorical(NUM_ACTIONS, shape=batch, dtype=torch.int64, device=device)
        self.reward_spec = Unbounded(shape=(*batch, 1), dtype=torch.float32, device=device)
        done = Categorical(2, shape=(*batch, 1), dtype=torch.bool, device=device)
        self.done_spec = Composite(
            {keys.DONE: done, keys.TERMINATED: done.clone(), keys.TRUNCATED: done.clone()}, shape=batch, device=device
        )

    @property
    def privileged_keys(self) -> tuple[str, ...]:
        """Observation keys that carry ground truth (never a policy input)."""
        return tuple(f.key for f in self.task.fields if f.privileged)

    # ------------------------------------------------------------------ helpers
    def _tensor(self, array: np.ndarray, column: bool = False, copy: bool = True) -> torch.Tensor:
        """``array`` as a tensor on the env's device ([N, 1] when ``column``), copied unless ``copy=False``."""
        t = torch.from_numpy(np.array(array, copy=True) if copy else array)  # twice as fast as torch.tensor
        t = t.view(-1, 1) if column else t
        return t if self.device is None or self.device.type == "cpu" else t.to(self.device)

    def _observations(self) -> dict:
        # the task never writes an array of ``obs`` once it has replaced it, so sharing them is safe
        return {k: self._tensor(v, copy=False) for k, v in self.task.obs.items()}

    def _output(self, obs: dict, metrics: dict, reward=None, terminated=None, truncated=None) -> TensorDict:
        if terminated is None:
            terminated = truncated = np.zeros(self.batch_size[0], dtype=bool)
        metrics_td = TensorDict(
            {k: self._tensor(v, True) for k, v in metrics.items()}, self.batch_size, device=self.device
        )
        out = {
            **obs,
            keys.METRICS: metrics_td,
            keys.TERMINATED: self._tensor(terminated, True),
            keys.TRUNCATED: self._tensor(truncated, True),
            keys.DONE: self._tensor(terminated | truncated, True),
        }
        if reward is not None:
            out[keys.REWARD] = self._tensor(reward, True)
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    def _zero_metrics(self) -> dict:
        return {f.key: np.zeros(self.batch_size[0], dtype=np.float32) for f in METRIC_FIELDS}

    # ------------------------------------------------------------------ EnvBase
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        rows = None
        if tensordict is not None and keys.RESET in tensordict.keys():
            rows = tensordict.get(keys.RESET).reshape(-1).nonzero().reshape(-1).cpu().numpy()
        self.task.reset(rows)
        return self._output(self._observations(), self._zero_metrics())

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(keys.ACTION)
        if action.shape != self.batch_size:
            if action.shape == (*self.batch_size, NUM_ACTIONS):  # one-hot
                if not (((action == 0) | (action == 1)).all() and (action.sum(-1) == 1).all()):
                    raise ValueError(
                        f"a one-hot action must hold a single 1 and {NUM_ACTIONS - 1} zeros per env, "
                        f"got {action.tolist()}"
                    )
                action = action.long().argmax(-1)
            else:
                raise ValueError(
                    f"action has shape {tuple(action.shape)}; expected {tuple(self.batch_size)} (indices) or "
                    f"{(*self.batch_size, NUM_ACTIONS)} (one-hot)"
                )
        result = self.task.step(action.cpu().numpy())
        return self._output(self._observations(), result.metrics, result.reward, result.terminated, result.truncated)

    def _set_seed(self, seed: int | None) -> None:
        """Re-seed the training-episode stream (and restart it); fixed episode sets restart from their first."""
        self.task.reseed(self.task.source.seed if seed is None else seed)

    @property
    def max_start_distance(self) -> float | None:
        """The cap :meth:`limit_start_distance` set on the training episodes' start distance (None: none)."""
        return getattr(self.task.source, "max_geodesic", None)

    def limit_start_distance(self, max_geodesic: float | None) -> None:
        """Training episodes started from now on start at most ``max_geodesic`` metres (geodesic) from the goal's
        nearest viewpoint; None lifts the cap (the paper's sampler). For a curriculum
        (``ksaven.train.curriculum``); the episodes in progress are left as they are."""
        limit = getattr(self.task.source, "limit_start_distance", None)
        if limit is None:
            raise ValueError(
                f"this env runs {self.task.source!r}, a fixed episode set; only sampled training "
                "episodes (episodes=None or 'train') of ksaven's houses can have their start distance capped (on a "
                "world whose episodes are files, a SoundSpaces root, train without a curriculum: ppo.curriculum=[])"
            )
        limit(max_geodesic)

    # ------------------------------------------------------------------ exact resume
    def snapshot(self) -> dict:
        """The whole env state (episodes, positions, step counts, generators, sensor state) as plain data."""
        return {
            "task": self.task.snapshot(),
            "source_seed": self.task.source.seed,
            "max_geodesic": self.max_start_distance,
        }

    def restore(self, state: dict) -> TensorDictBase:
        """Return to a :meth:`snapshot`; returns the observation tensordict of that moment."""
        if state["source_seed"] != self.task.source.seed:
            self._set_seed(state["source_seed"])
        if state.get("max_geodesic") is not None or self.max_start_distance is not None:
            self.limit_start_distance(state.get("max_geodesic"))
        self.task.restore(state["task"])
        return self._output(self._observations(), self._zero_metrics())
