"""``NavTask``: the batched semantic audio-visual navigation task in plain numpy.

It holds N episode slots and applies the task's rules to all of them at once; the TorchRL env and the
gymnasium env are thin front-ends over it.

Rules (``ksaven.metrics`` and DESIGN.md): actions 0 Stop, 1 MoveForward, 2 TurnLeft, 3 TurnRight;
MoveForward goes to the faced neighbour when the edge exists and otherwise leaves the agent in place
(a collision); Stop ends the episode, and it is a success when the agent stands on a viewpoint of the goal
object; after ``max_steps`` actions without Stop the episode is truncated. The reward is +10 on success,
plus the decrease of the geodesic distance to the nearest viewpoint (+1 a metre closer, -1 farther), minus
0.01 a step. On the step that ends an episode the task reports its metrics.

Each slot runs episodes from an :class:`EpisodeSource`; a slot that resets takes the source's next
episode id, and everything random within an episode comes from ``rng[row]``, a generator seeded by
``(source seed, split, episode id)``, so an episode plays the same in any slot.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ksaven import keys, metrics
from ksaven.envs.sources import EpisodeSource
from ksaven.sensors.base import Field, Sensor
from ksaven.world.episodes import MAX_STEPS, PLAYING, Episode, episode_rng
from ksaven.world.house import HouseWorld
from ksaven.world.navigation import NUM_ACTIONS, NUM_HEADINGS, STOP, take_actions
from ksaven.world.world import World

SUCCESS_REWARD = 10.0
SLACK_REWARD = -0.01
DISTANCE_REWARD = 1.0  # per metre of geodesic progress

METRIC_FIELDS = tuple(Field(name, (1,), np.float32) for name in keys.METRIC_NAMES)


@dataclasses.dataclass
class StepResult:
    """What one step returns for the whole batch (arrays [N])."""

    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    metrics: dict[str, np.ndarray]

    @property
    def done(self) -> np.ndarray:
        return self.terminated | self.truncated


class NavTask:
    """N slots of the navigation task.

    Args:
        num_envs: batch size N.
        world: the houses episodes refer to.
        source: where episodes come from (a sampler stream or a fixed set).
        sensors: observation providers, in order; their field keys must be distinct.
        max_steps: actions before an episode is truncated.
    """

    def __init__(
        self, num_envs: int, world: World, source: EpisodeSource, sensors: list[Sensor], max_steps: int = MAX_STEPS
    ):
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        if int(max_steps) < 1:
            raise ValueError(f"max_steps must be at least 1, got {max_steps}")
        self.num_envs, self.world, self.source, self.max_steps = int(num_envs), world, source, int(max_steps)
        self.sensors = list(sensors)
        seen: dict[str, Sensor] = {}
        for sensor in self.sensors:
            for f in sensor.fields:
                if f.key in seen:
                    raise ValueError(f"sensors {seen[f.key]} and {sensor} both provide the key {f.key!r}")
                seen[f.key] = sensor
        self.fields: tuple[Field, ...] = tuple(f for s in self.sensors for f in s.fields)
        n = self.num_envs
        self.next_episode = 0
        self.episodes: list[Episode | None] = [None] * n
        self.rng: list[np.random.Generator | None] = [None] * n
        self.house_index = np.zeros(n, dtype=np.int64)
        self.node = np.zeros(n, dtype=np.int64)
        self.heading = np.zeros(n, dtype=np.int64)
        self.t = np.zeros(n, dtype=np.int64)  # actions taken so far in the episode
        self.walked = np.zeros(n, dtype=np.float64)
        self.distance = np.zeros(n, dtype=np.float64)  # to the nearest viewpoint, now
        self.running = np.zeros(n, dtype=bool)
        self.episode_ids = np.zeros(n, dtype=np.int64)
        self.duration = np.zeros(n, dtype=np.int64)
        self.d0 = np.zeros(n, dtype=np.float64)
        self.n_star = np.zeros(n, dtype=np.int64)
        self.start_node = np.zeros(n, dtype=np.int64)
        self.start_heading = np.zeros(n, dtype=np.int64)
        # per-slot copies of the episode's house tables, padded to the largest house seen so far
        self._capacity = 0
        self.neighbors = np.zeros((n, 0, NUM_HEADINGS), dtype=np.int64)
        self.goal_distance = np.zeros((n, 0), dtype=np.float64)
        self.is_viewpoint = np.zeros((n, 0), dtype=bool)
        self.positions = np.zeros((n, 0, 2), dtype=np.float64)
        self.obs = {f.key: f.zeros(n) for f in self.fields}

    # ------------------------------------------------------------------ state
    def house(self, row: int) -> HouseWorld:
        return self.world.house(int(self.house_index[row]))

    def sound_on(self, rows=slice(None)) -> np.ndarray:
        """Whether the goal sounds during the current observation (observation t sounds iff t < duration)."""
        return self.t[rows] < self.duration[rows]

    def _grow(self, capacity: int) -> None:
        if capacity <= self._capacity:
            return
        pad = capacity - self._capacity
        n = self.num_envs
        self.neighbors = np.concatenate([self.neighbors, np.full((n, pad, NUM_HEADINGS), -1, np.int64)], axis=1)
        self.goal_distance = np.concatenate([self.goal_distance, np.full((n, pad), np.inf)], axis=1)
        self.is_viewpoint = np.concatenate([self.is_viewpoint, np.zeros((n, pad), bool)], axis=1)
        self.positions = np.concatenate([self.positions, np.zeros((n, pad, 2))], axis=1)
        self._capacity = capacity

    def _load_episode(self, row: int, episode: Episode) -> None:
        house = self.world.house(episode.house)
        nav = house.nav
        if episode.start_node >= nav.num_nodes or max(episode.view_points, default=-1) >= nav.num_nodes:
            raise ValueError(
                f"episode {episode.episode_id} does not fit {house.house_id} ({nav.num_nodes} nodes): the episode "
                f"file was built for another world; rebuild it with `ksaven episodes build --force`"
            )
        self._grow(nav.num_nodes)
        vps = np.asarray(episode.view_points, dtype=np.int64)
        m = nav.num_nodes
        self.neighbors[row] = -1
        self.neighbors[row, :m] = nav.neighbors
        self.goal_distance[row] = np.inf
        self.goal_distance[row, :m] = nav.distance_to(vps)
        self.is_viewpoint[row] = False
        self.is_viewpoint[row, vps] = True
        self.positions[row, :m] = nav.positions
        self.episodes[row] = episode
        self.rng[row] = episode_rng(self.source.seed, self.source.split, episode.episode_id, PLAYING)
        self.house_index[row] = episode.house
        self.node[row] = self.start_node[row] = episode.start_node
        self.heading[row] = self.start_heading[row] = episode.start_heading
        self.t[row] = 0
        self.walked[row] = 0.0
        self.distance[row] = self.goal_distance[row, episode.start_node]
        self.episode_ids[row] = episode.episode_id
        self.duration[row] = episode.duration
        self.d0[row] = episode.geodesic_distance
        self.n_star[row] = episode.num_action
        self.running[row] = True

    def reseed(self, seed: int) -> None:
        """Restart the episode stream, drawn from ``seed`` (a fixed set restarts from its first episode)."""
        self.source = self.source.with_seed(int(seed))
        self.next_episode = 0

    def reset(self, rows: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Start the source's next episodes in ``rows`` (all rows when None); returns the observation buffers."""
        rows = np.arange(self.num_envs) if rows is None else np.asarray(rows, dtype=np.int64).reshape(-1)
        for row in rows:
            self._load_episode(int(row), self.source.episode(self.next_episode))
            self.next_episode += 1
        self._observe(rows, reset=True)
        return self.obs

    def _observe(self, rows: np.ndarray, reset: bool = False) -> None:
        """Refresh the observations of ``rows``. Arrays in ``obs`` are never written once replaced: a full
        update adopts the sensors' fresh arrays, a partial one copies before writing, so front-ends may
        hand ``obs`` arrays out without copying them."""
        full = len(rows) == self.num_envs
        for sensor in self.sensors:
            if reset:
                sensor.on_reset(self, rows)
            values = sensor.observe(self, rows)
            for f in sensor.fields:
                if full:
                    self.obs[f.key] = np.asarray(values[f.key], dtype=f.dtype).reshape(self.num_envs, *f.shape)
                else:
                    updated = self.obs[f.key].copy()
                    updated[rows] = values[f.key]
                    self.obs[f.key] = updated

    # ------------------------------------------------------------------ step
    def check_actions(self, actions) -> np.ndarray:
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"expected one action per env, shape ({self.num_envs},), got shape {actions.shape}")
        if not np.issubdtype(actions.dtype, np.integer):
            if not np.all(np.mod(actions, 1) == 0):
                raise ValueError(f"actions must be integers in 0..{NUM_ACTIONS - 1}, got {actions}")
            actions = actions.astype(np.int64)
        bad = (actions < 0) | (actions >= NUM_ACTIONS)
        if bad.any():
            raise ValueError(
                f"action {actions[bad][0]} is out of range; expected 0 (Stop), 1 (MoveForward), 2 (TurnLeft) "
                f"or 3 (TurnRight)"
            )
        return actions.astype(np.int64, copy=False)

    def step(self, actions) -> StepResult:
        """Apply one action per slot. Returns rewards, ends and (on ended rows) metrics; updates observations."""
        actions = self.check_actions(actions)
        if not self.running.all():
            idle = np.nonzero(~self.running)[0].tolist()
            raise RuntimeError(f"slots {idle} finished their episodes; reset them before stepping again")
        rows = np.arange(self.num_envs)
        self.node, self.heading, moves = take_actions(self.neighbors, self.node, self.heading, actions)
        self.t += 1
        self.walked += moves
        distance = self.goal_distance[rows, self.node]
        stop = actions == STOP
        success = stop & self.is_viewpoint[rows, self.node]
        reward = DISTANCE_REWARD * (self.distance - distance) + SLACK_REWARD + SUCCESS_REWARD * success
        self.distance = distance
        terminated = stop
        truncated = ~stop & (self.t >= self.max_steps)
        done = terminated | truncated
        values = {
            keys.SUCCESS: success.astype(np.float64),
            keys.SPL: metrics.spl(success, self.d0, self.walked),
            keys.SNA: metrics.sna(success, self.n_star, self.t),
            keys.DISTANCE_TO_GOAL: distance,
            keys.SWS: metrics.sws(success, self.t, self.duration),
            keys.PATH_LENGTH: self.walked.copy(),
            keys.NUM_ACTIONS: self.t.astype(np.float64),
        }
        self.running &= ~done
        self._observe(rows)
        return StepResult(
            reward=reward.astype(np.float32),
            terminated=terminated,
            truncated=truncated,
            metrics={k: np.where(done, v, 0.0).astype(np.float32) for k, v in values.items()},
        )

    # ------------------------------------------------------------------ exact resume
    _ARRAYS = (
        "house_index",
        "node",
        "heading",
        "t",
        "walked",
        "distance",
        "running",
        "episode_ids",
        "duration",
        "d0",
        "n_star",
        "start_node",
        "start_heading",
    )

    def snapshot(self) -> dict:
        """The whole state as plain data: episodes, positions, counters, generators, sensors."""
        return {
            "next_episode": self.next_episode,
            "episodes": [None if e is None else dataclasses.asdict(e) for e in self.episodes],
            "rng": [None if g is None else g.bit_generator.state for g in self.rng],
            "arrays": {name: getattr(self, name).copy() for name in self._ARRAYS},
            "obs": {k: v.copy() for k, v in self.obs.items()},
            "sensors": [s.state_dict() for s in self.sensors],
        }

    def restore(self, state: dict) -> dict[str, np.ndarray]:
        """Return to a :meth:`snapshot`; returns the observation buffers of that moment."""
        if len(state["episodes"]) != self.num_envs:
            raise ValueError(f"snapshot is of {len(state['episodes'])} envs, this task has {self.num_envs}")
        for row, e in enumerate(state["episodes"]):
            if e is not None:
                self._load_episode(row, self.source.episode_type(**{**e, "view_points": tuple(e["view_points"])}))
        for name, value in state["arrays"].items():
            setattr(self, name, np.array(value, copy=True))
        for row, g in enumerate(state["rng"]):
            if g is not None:
                self.rng[row].bit_generator.state = g
        self.next_episode = int(state["next_episode"])
        for key, value in state["obs"].items():
            self.obs[key] = np.array(value, copy=True)
        for sensor, s in zip(self.sensors, state["sensors"]):
            sensor.load_state_dict(s)
        return self.obs
