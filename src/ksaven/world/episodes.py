"""Episodes of the semantic audio-visual navigation task: the sampler, and episode-set files.

An episode is a house, a start node and heading, a goal object instance, the clip it plays with an
offset, and how long it sounds. The sampler follows the paper: a random house of the split, a random
goal category among those present (then a random instance of it), a random start node and heading; the
clip is drawn from the split's clips of that category, the offset uniformly, the duration from N(15, 9)
clipped to [5, 500] and rounded to whole steps. A draw is rejected unless geodesic / Euclidean > 1.1 and
geodesic > 4 m (both to the nearest viewpoint) and the start is not a viewpoint. A training curriculum may
also cap the geodesic distance (``max_geodesic``); the test and validation sets never do.

Episode ``k`` of a sampler is drawn from a generator seeded by ``(seed, split, k)`` alone, so it does
not depend on the order episodes are asked for.

Episode files are gzip JSON with SoundSpaces' semantic-audionav field names where they fit
(``episode_id``, ``scene_id``, ``start_position``, ``start_rotation``, ``goals`` with ``view_points``,
``object_category``, ``sound_id``, ``offset``, ``duration``, ``info.geodesic_distance``,
``info.num_action``). Positions are ``[x, y, z]`` metres with z up; ``start_rotation`` is the heading in
degrees (0 faces +x, 90 faces +y). ksaven adds ``start_node``, ``start_heading`` and node ids of the
viewpoints, which is what the simulator runs on.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
import zlib
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from tqdm.auto import tqdm

from ksaven import ontology
from ksaven.files import FileFormatError, read_json_gz, write_json_gz
from ksaven.world.navigation import NUM_HEADINGS, plan_counts
from ksaven.world.world import World

EPISODE_FORMAT_VERSION = 1
EPISODE_FILE_KIND = "ksaven-episodes"
MAX_STEPS = 500
DURATION_MEAN, DURATION_STD, DURATION_MIN, DURATION_MAX = 15.0, 9.0, 5, 500
MIN_GEODESIC = 4.0  # metres: the start is farther than this from the nearest viewpoint
MIN_GEODESIC_RATIO = 1.1  # geodesic over Euclidean distance, both to the nearest viewpoint
#: Offsets (whole seconds into the clip) are drawn from [0, MAX_OFFSET); the sound library wraps them
#: around the clip's length, since clips loop.
MAX_OFFSET = 60
DEFAULT_NUM_EPISODES = 1000


@dataclasses.dataclass(frozen=True)
class Episode:
    """One episode (see the module docstring); distances in metres, ``duration`` in steps (seconds)."""

    episode_id: int
    house: int
    scene_id: str
    start_node: int
    start_heading: int
    goal_object: int
    object_category: str
    clip: int
    offset: int
    duration: int
    geodesic_distance: float
    euclidean_distance: float
    num_action: int
    view_points: tuple[int, ...]

    @property
    def sound_id(self) -> str:
        """The clip's name in the sound library: ``<category>/<clip index>``."""
        return f"{self.object_category}/{self.clip:02d}"


def sound_duration(rng: np.random.Generator) -> int:
    """A sound duration in steps: N(15, 9) clipped to [5, 500], rounded to a whole step."""
    return int(round(float(np.clip(rng.normal(DURATION_MEAN, DURATION_STD), DURATION_MIN, DURATION_MAX))))


SAMPLING, PLAYING = 0, 1  # what an episode's generator is for: drawing the episode, or playing it


def episode_rng(seed: int, split: str, episode_id: int, purpose: int) -> np.random.Generator:
    """A generator that depends only on (seed, split, episode id, purpose)."""
    return np.random.default_rng(
        np.random.SeedSequence([int(seed), zlib.crc32(split.encode()), int(episode_id), purpose])
    )


class EpisodeSampler:
    """Draws episodes of one split from a world.

    Args:
        world: the houses.
        split: ``train``, ``val``, ``SH/HS``, ``SH/US``, ``UH/HS`` or ``UH/US`` (see ``ontology``).
        object_split: which objects are heard (``default``, ``seeded-1``, ...).
        seed: episode ``k`` comes from ``(seed, split, k)``.
        houses: restrict to these house indices (default: the split's houses).
        max_geodesic: also reject starts farther than this from the nearest viewpoint, in metres (None: no
            limit, the paper's sampler). For a curriculum of start distances in training
            (``ksaven.train.curriculum``); the same ``(seed, split, k, max_geodesic)`` gives the same episode.

    Examples:
        >>> from ksaven.world import World, EpisodeSampler
        >>> sampler = EpisodeSampler(World(num_houses=6, cache_dir=None), "train", seed=0)
        >>> ep = sampler.episode(3)
        >>> ep.episode_id, ep.geodesic_distance > 4, ep == sampler.episode(3)
        (3, True, True)
    """

    def __init__(
        self,
        world: World,
        split: str = "train",
        object_split: str = "default",
        seed: int = 0,
        houses=None,
        max_geodesic: float | None = None,
    ):
        if max_geodesic is not None and not max_geodesic > MIN_GEODESIC:
            raise ValueError(
                f"max_geodesic={max_geodesic} m leaves no valid start: episodes start more than "
                f"{MIN_GEODESIC} m from the goal; give a larger limit, or None for none"
            )
        self.max_geodesic = None if max_geodesic is None else float(max_geodesic)
        self.world = world
        self.split = ontology.episode_split(split)
        self.object_split = ontology.object_split(object_split)
        self.categories = ontology.split_objects(self.split, self.object_split)
        self.clips = ontology.clip_indices(self.split.clips)
        self.seed = int(seed)
        self.houses = tuple(world.house_indices(self.split.houses) if houses is None else houses)
        if not self.houses:
            raise ValueError(f"split {split!r} has no houses in {world}")
        self._goals: dict[int, dict[str, list[int]]] = {}
        self._fields: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def limited(self, max_geodesic: float | None) -> EpisodeSampler:
        """This sampler with starts capped at ``max_geodesic`` metres (None: no cap), sharing what it has
        computed of the houses' goals and distances."""
        out = EpisodeSampler(
            self.world,
            self.split.name,
            self.object_split.name,
            seed=self.seed,
            houses=self.houses,
            max_geodesic=max_geodesic,
        )
        out._goals, out._fields = self._goals, self._fields
        return out

    def _goal_objects(self, house_index: int) -> dict[str, list[int]]:
        if house_index not in self._goals:
            house = self.world.house(house_index)
            by_category: dict[str, list[int]] = {}
            for i in house.goal_objects(self.categories):
                by_category.setdefault(house.objects[i].category, []).append(i)
            self._goals[house_index] = by_category
        return self._goals[house_index]

    def goal_fields(self, house_index: int, obj: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distance to the nearest viewpoint [N], that viewpoint [N], and the plan cost-to-go [N, 4]."""
        key = (house_index, obj)
        if key not in self._fields:
            house = self.world.house(house_index)
            vps = house.viewpoints(obj)
            dist = house.nav.geodesic[:, vps]
            self._fields[key] = (dist.min(axis=1), vps[dist.argmin(axis=1)], house.nav.cost_to_go(vps))
        return self._fields[key]

    def episode(self, episode_id: int, max_tries: int = 1000) -> Episode:
        """Episode ``episode_id`` of this sampler (the same id always gives the same episode)."""
        rng = episode_rng(self.seed, self.split.name, episode_id, SAMPLING)
        cap = np.inf if self.max_geodesic is None else self.max_geodesic
        for _ in range(max_tries):
            house_index = self.houses[int(rng.integers(len(self.houses)))]
            goals = self._goal_objects(house_index)
            if not goals:
                continue
            category = sorted(goals)[int(rng.integers(len(goals)))]
            obj = goals[category][int(rng.integers(len(goals[category])))]
            house = self.world.house(house_index)
            dist, nearest, cost = self.goal_fields(house_index, obj)
            for _ in range(20):
                start = int(rng.integers(house.nav.num_nodes))
                heading = int(rng.integers(NUM_HEADINGS))
                d0 = float(dist[start])
                euclid = float(np.linalg.norm(house.nav.positions[start] - house.nav.positions[nearest[start]]))
                if np.isfinite(d0) and MIN_GEODESIC < d0 <= cap and d0 > MIN_GEODESIC_RATIO * euclid:
                    break
            else:
                continue
            moves, turns = plan_counts(cost[start, heading])
            return Episode(
                episode_id=int(episode_id),
                house=house_index,
                scene_id=house.house_id,
                start_node=start,
                start_heading=heading,
                goal_object=obj,
                object_category=category,
                clip=int(self.clips[int(rng.integers(len(self.clips)))]),
                offset=int(rng.integers(MAX_OFFSET)),
                duration=sound_duration(rng),
                geodesic_distance=d0,
                euclidean_distance=round(euclid, 4),
                num_action=moves + turns + 1,
                view_points=tuple(int(v) for v in house.viewpoints(obj)),
            )
        raise RuntimeError(
            f"no valid episode after {max_tries} draws in split {self.split.name!r} "
            f"(houses {self.houses[:5]}..., categories {self.categories}"
            f"{'' if self.max_geodesic is None else f', starts within {self.max_geodesic} m'}); the houses may lack "
            f"these objects{'' if self.max_geodesic is None else ', or starts that near them'}"
        )

    def episodes(self, count: int, start: int = 0, progress: bool = False) -> list[Episode]:
        ids = range(start, start + count)
        return [self.episode(k) for k in tqdm(ids, desc=self.split.name, unit="ep", disable=not progress, leave=False)]


# --------------------------------------------------------------------------------------------------
# Episode sets and their files
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class EpisodeSet:
    """A fixed list of episodes of one split, with what they were drawn from."""

    split: str
    episodes: list[Episode]
    object_split: str = "default"
    seed: int = 0
    world: dict = dataclasses.field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.episodes)

    def __getitem__(self, i: int) -> Episode:
        return self.episodes[i]

    def __iter__(self):
        return iter(self.episodes)


def _episode_to_json(ep: Episode, world: World) -> dict:
    house = world.house(ep.house)
    pos = house.nav.positions
    obj = house.objects[ep.goal_object]
    room = house.rooms[obj.room]
    return {
        "episode_id": ep.episode_id,
        "scene_id": ep.scene_id,
        "house": ep.house,
        "start_position": [float(pos[ep.start_node, 0]), float(pos[ep.start_node, 1]), 0.0],
        "start_rotation": 90 * ep.start_heading,
        "start_node": ep.start_node,
        "start_heading": ep.start_heading,
        "goals": [
            {
                "object_id": ep.goal_object,
                "object_category": ep.object_category,
                "position": [round(c, 4) for c in obj.center],
                "bbox": list(obj.box),
                "room_id": obj.room,
                "room_name": room.region,
                "view_points": [
                    {"node": v, "position": [float(pos[v, 0]), float(pos[v, 1]), 0.0]} for v in ep.view_points
                ],
            }
        ],
        "object_category": ep.object_category,
        "sound_id": ep.sound_id,
        "clip": ep.clip,
        "offset": ep.offset,
        "duration": ep.duration,
        "info": {
            "geodesic_distance": ep.geodesic_distance,
            "euclidean_distance": ep.euclidean_distance,
            "num_action": ep.num_action,
        },
    }


def _episode_from_json(d: dict) -> Episode:
    goal = d["goals"][0]
    return Episode(
        episode_id=int(d["episode_id"]),
        house=int(d["house"]),
        scene_id=str(d["scene_id"]),
        start_node=int(d["start_node"]),
        start_heading=int(d["start_heading"]),
        goal_object=int(goal["object_id"]),
        object_category=ontology.check_object(d["object_category"]),
        clip=int(d["clip"]),
        offset=int(d["offset"]),
        duration=int(d["duration"]),
        geodesic_distance=float(d["info"]["geodesic_distance"]),
        euclidean_distance=float(d["info"]["euclidean_distance"]),
        num_action=int(d["info"]["num_action"]),
        view_points=tuple(int(v["node"]) for v in goal["view_points"]),
    )


def save_episodes(path: str | os.PathLike, episodes: EpisodeSet, world: World) -> Path:
    """Write an episode set (atomically, byte-reproducibly)."""
    data = {
        "kind": EPISODE_FILE_KIND,
        "format_version": EPISODE_FORMAT_VERSION,
        "split": episodes.split,
        "object_split": episodes.object_split,
        "seed": episodes.seed,
        "world": world.describe(),
        "episodes": [_episode_to_json(ep, world) for ep in episodes],
    }
    return write_json_gz(path, data)


def load_episodes(path: str | os.PathLike) -> EpisodeSet:
    """Read an episode set written by :func:`save_episodes`, refusing other kinds and format versions."""
    data = read_json_gz(path, what="episode file")
    if not isinstance(data, dict) or data.get("kind") != EPISODE_FILE_KIND:
        raise FileFormatError(f"{path} is not a ksaven episode file (no kind={EPISODE_FILE_KIND!r} field)")
    if data.get("format_version") != EPISODE_FORMAT_VERSION:
        raise FileFormatError(
            f"{path} is an episode file of format version {data.get('format_version')}, this ksaven reads "
            f"version {EPISODE_FORMAT_VERSION}; rebuild it with `ksaven episodes build --force`"
        )
    try:
        episodes = [_episode_from_json(d) for d in data["episodes"]]
        return EpisodeSet(
            split=ontology.episode_split(data["split"]).name,
            episodes=episodes,
            object_split=str(data["object_split"]),
            seed=int(data["seed"]),
            world=dict(data["world"]),
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise FileFormatError(f"{path} is a corrupt episode file: {exc}") from exc


def episode_set_path(world: World, split: str, object_split: str = "default", seed: int = 0) -> Path:
    """Where the episode set of ``split`` lives in the world's cache directory."""
    if world.directory is None:
        raise ValueError("this world has no cache directory (cache_dir=None); pass a path to save episodes")
    name = ontology.split_file_name(split)
    tag = f"{ontology.object_split(object_split).name}-seed{seed}-n{world.num_houses}"
    return world.directory / "episodes" / tag / f"{name}.json.gz"


def build_episode_set(
    world: World,
    split: str,
    *,
    num_episodes: int = DEFAULT_NUM_EPISODES,
    object_split: str = "default",
    seed: int = 0,
    progress: bool = False,
) -> EpisodeSet:
    """Draw ``num_episodes`` episodes (ids 0 .. n-1) of ``split``; an :class:`EpisodeFiles` world's first
    ``num_episodes`` are read from its files instead."""
    if num_episodes < 1:
        raise ValueError(f"num_episodes must be at least 1, got {num_episodes}")
    if isinstance(world, EpisodeFiles):
        return world.episode_set(split, num_episodes=num_episodes)
    sampler = EpisodeSampler(world, split, object_split=object_split, seed=seed)
    episodes = sampler.episodes(num_episodes, progress=progress)
    return EpisodeSet(
        split=sampler.split.name, episodes=episodes, object_split=object_split, seed=seed, world=world.describe()
    )


@runtime_checkable
class EpisodeFiles(Protocol):
    """A world whose episodes come as files with it (a SoundSpaces root, ``ksaven.soundspaces``), not from ksaven's
    sampler: it names its splits, checks a split name, and reads a split's episode set."""

    @property
    def splits(self) -> tuple[str, ...]: ...

    def check_split(self, split: str) -> str: ...

    def episode_set(self, split: str, *, num_episodes: int | None = None) -> EpisodeSet: ...


def check_split(world, split: str) -> str:
    """``split`` if ``world`` has it (a split of :mod:`ksaven.ontology`, or of an :class:`EpisodeFiles` world's
    files), else a ValueError naming the splits it has."""
    return world.check_split(split) if isinstance(world, EpisodeFiles) else ontology.episode_split(split).name


def default_splits(world) -> tuple[str, ...]:
    """The splits evaluated when none is named: the four test splits, or every split of an :class:`EpisodeFiles`
    world."""
    return tuple(world.splits) if isinstance(world, EpisodeFiles) else ontology.TEST_SPLITS


def load_or_build_episode_set(
    world: World,
    split: str,
    *,
    num_episodes: int = DEFAULT_NUM_EPISODES,
    object_split: str = "default",
    seed: int = 0,
    force: bool = False,
    progress: bool = False,
) -> EpisodeSet:
    """The episode set of ``split`` from the world's cache, built and written first if missing or stale; an
    :class:`EpisodeFiles` world's own episodes (its first ``num_episodes``) as they are."""
    if isinstance(world, EpisodeFiles):
        return world.episode_set(split, num_episodes=num_episodes)
    if world.directory is None:
        return build_episode_set(world, split, num_episodes=num_episodes, object_split=object_split, seed=seed)
    path = episode_set_path(world, split, object_split, seed)
    if path.exists() and not force:
        try:
            episodes = load_episodes(path)
            if len(episodes) >= num_episodes and episodes.world == world.describe():
                episodes.episodes = episodes.episodes[:num_episodes]
                return episodes
        except FileFormatError as exc:
            warnings.warn(f"rebuilding {path}: {exc}", stacklevel=2)
    episodes = build_episode_set(
        world, split, num_episodes=num_episodes, object_split=object_split, seed=seed, progress=progress
    )
    save_episodes(path, episodes, world)
    return episodes
