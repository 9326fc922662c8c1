"""SoundSpaces' semantic-audionav episodes as ksaven episodes.

``datasets/semantic_audionav/{dataset}/v1/{split}/{split}.json.gz`` is the index (``{"episodes": [...]}``, usually
empty) and ``content/*.json.gz`` hold the episodes, one file a scene; all are read (SoundSpaces'
``CONTENT_SCENES: ["*"]``), the index's episodes first, then the content files in name order. For each episode:

* ``scene_id`` ``"{scene}/{scene}.glb"`` names the scene (the ``.glb``'s folder);
* ``start_position``, ``goals[0].position`` (the sound source) and every goal's ``view_points`` are matched to graph
  nodes by SoundSpaces' position key (:func:`~ksaven.soundspaces.metadata.position_key`); one that matches no node
  raises naming the file, the episode and the position, as SoundSpaces' simulator raises;
* ``start_rotation`` ``[x, y, z, w]`` gives the heading (:func:`~ksaven.soundspaces.metadata.heading_from_rotation`);
* the goal is reached on any goal's view point (SoundSpaces' DISTANCE_TO_GOAL over VIEW_POINTS); ``d0`` for SPL is
  the graph distance at reset (habitat-lab's SPL), so ``info.geodesic_distance`` is not needed;
* ``n*`` for SNA is ``info.num_action``, or the fewest actions (turns, moves and Stop) of a shortest-path plan where
  that is larger (files whose count leaves out Stop), so the oracle scores SNA = 1 on either reading;
* ``duration`` in steps as in the file (the audio is silent once the step count exceeds it; SWS counts successes
  whose step count exceeds it, as SoundSpaces' does); ``offset`` is kept and, as in SoundSpaces, unused;
* ``distractor_sound_id`` and ``distractor_position_index`` are read where present.

ksaven's episode ids are integers: the file's ``episode_id`` where every episode of the split has a distinct integer
one, else the episode's position in the reading order (the file's id is kept in ``source_episode_id``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.files import FileFormatError, read_json_gz
from ksaven.soundspaces.layout import Layout
from ksaven.soundspaces.metadata import heading_from_rotation
from ksaven.world.episodes import Episode, EpisodeSet
from ksaven.world.navigation import plan_counts


@dataclasses.dataclass(frozen=True)
class SoundSpacesEpisode(Episode):
    """A SoundSpaces episode: ksaven's fields (``goal_object`` is the source node) and SoundSpaces' own."""

    sound: str = ""  # the file's sound_id, "{split}/{category}.wav"
    source_episode_id: str = ""
    distractor_sound_id: str | None = None
    distractor_node_id: int | None = None  # distractor_position_index: a SoundSpaces node id (points.txt row)

    @property
    def sound_id(self) -> str:
        return self.sound


def _episodes_of(path: Path) -> list[dict]:
    data = read_json_gz(path, what="SoundSpaces episode file")
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise FileFormatError(f"{path} is not a SoundSpaces episode file (no 'episodes' list)")
    return data["episodes"]


def read_raw_episodes(layout: Layout, split: str) -> list[tuple[Path, dict]]:
    """(file, episode dict) of every episode of ``split``, in reading order (see the module docstring)."""
    index = layout.split_index(split)
    if not index.is_file():
        found = ", ".join(layout.splits()) or "none"
        raise FileNotFoundError(f"{index} is missing: no episode split {split!r} in this root (splits found: {found})")
    out = [(index, e) for e in _episodes_of(index)]
    content = layout.split_content(split)
    for path in sorted(content.glob("*.json.gz")) if content.is_dir() else ():
        out += [(path, e) for e in _episodes_of(path)]
    return out


def scene_name(scene_id: str) -> str:
    """The scene of a ``scene_id`` such as ``"17DRP5sb8fy/17DRP5sb8fy.glb"``: the ``.glb``'s folder (its stem when
    it has none)."""
    path = Path(str(scene_id))
    return path.parent.name or path.stem


def _position(value) -> list[float] | None:
    """A view point or position as [x, y, z]: a list, or habitat's ``{"position": ...}`` / ``{"agent_state": ...}``."""
    if isinstance(value, dict):
        value = value.get("agent_state", value)
        value = value.get("position") if isinstance(value, dict) else None
    if isinstance(value, (list, tuple)) and len(value) == 3:
        return [float(v) for v in value]
    return None


class EpisodeReader:
    """Turns SoundSpaces episode dicts into :class:`SoundSpacesEpisode` s.

    Args:
        split: the split's name.
        scene_index: ``{scene name: house index}`` of the world.
        scene: ``house index -> scene`` (loaded on demand).
    """

    def __init__(self, split: str, scene_index: dict[str, int], scene: Callable[[int], object]):
        self.split, self.scene_index, self.scene = split, scene_index, scene
        self._plans: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, np.ndarray]] = {}

    def _fields(self, house: int, view_points: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(distance [N] to the nearest view point, plan cost-to-go [N, 4]), shared by a goal's episodes."""
        key = (house, view_points)
        if key not in self._plans:
            nav = self.scene(house).nav
            self._plans[key] = (nav.distance_to(np.asarray(view_points)), nav.cost_to_go(np.asarray(view_points)))
        return self._plans[key]

    def episode(self, path: Path, raw: dict, episode_id: int) -> SoundSpacesEpisode:
        name = raw.get("episode_id", episode_id)
        where = f"{path}: episode {name}"
        try:
            scene = scene_name(raw["scene_id"])
            if scene not in self.scene_index:
                raise FileFormatError(
                    f"{where} is in scene {scene!r}, which has no metadata folder in this root "
                    f"(scenes: {', '.join(sorted(self.scene_index))})"
                )
            house = self.scene_index[scene]
            graph = self.scene(house).graph
            where_graph = f"scene {scene}'s graph ({self.scene(house).layout.graph_file(scene)})"

            def node(position, what: str) -> int:
                p = _position(position)
                found = None if p is None else graph.node_of(p)
                if found is None:
                    raise FileFormatError(
                        f"{where}: {what} {position} matches no node of {where_graph} "
                        f"(positions match by the key '%.2f_%.2f_%.2f', as in SoundSpaces)"
                    )
                return found

            start = node(raw["start_position"], "start_position")
            heading = _heading(raw.get("start_rotation"), where)
            goals = raw["goals"]
            if not goals:
                raise FileFormatError(f"{where} has no goals")
            source = node(goals[0]["position"], "goals[0].position")
            view_points = tuple(
                sorted({node(v, f"a view point of goal {k}") for k, g in enumerate(goals) for v in g["view_points"]})
            )
            if not view_points:
                raise FileFormatError(f"{where}: its goals have no view points")
            distance, cost = self._fields(house, view_points)
            d0 = float(distance[start])
            if not math.isfinite(d0):
                raise FileFormatError(f"{where}: no view point can be reached from start_position in {where_graph}")
            moves, turns = plan_counts(cost[start, heading]) if cost[start, heading] >= 0 else (0, 0)
            info = raw.get("info") or {}
            num_action = max(int(info.get("num_action", 0)), moves + turns + 1)
            positions = self.scene(house).nav.positions
            nearest = np.asarray(view_points)[
                np.argmin(np.linalg.norm(positions[list(view_points)] - positions[start], axis=1))
            ]
            distractor = raw.get("distractor_position_index")
            return SoundSpacesEpisode(
                episode_id=int(episode_id),
                house=house,
                scene_id=scene,
                start_node=start,
                start_heading=heading,
                goal_object=source,
                object_category=ontology.check_object(raw["object_category"]),
                clip=0,
                offset=int(raw.get("offset", 0)),
                duration=int(raw["duration"]),
                geodesic_distance=d0,
                euclidean_distance=round(float(np.linalg.norm(positions[nearest] - positions[start])), 4),
                num_action=num_action,
                view_points=view_points,
                sound=str(raw["sound_id"]),
                source_episode_id=str(name),
                distractor_sound_id=raw.get("distractor_sound_id") or None,
                distractor_node_id=None if distractor is None else int(distractor),
            )
        except KeyError as exc:
            raise FileFormatError(f"{where} lacks the field {exc}") from exc
        except (TypeError, ValueError) as exc:
            if isinstance(exc, FileFormatError):
                raise
            raise FileFormatError(f"{where} is malformed: {exc}") from exc


def _heading(rotation, where: str) -> int:
    heading = heading_from_rotation(rotation) if rotation is not None else None
    if heading is None:
        raise FileFormatError(
            f"{where}: start_rotation {rotation} is not a quaternion [x, y, z, w] turning a multiple of 90 degrees "
            f"about the vertical axis"
        )
    return heading


def integer_ids(raw: list[tuple[Path, dict]]) -> list[int]:
    """ksaven's episode ids of a split's episodes (see the module docstring)."""
    try:
        ids = [int(str(e["episode_id"])) for _, e in raw]
    except (KeyError, ValueError):
        return list(range(len(raw)))
    return ids if len(set(ids)) == len(ids) and min(ids, default=0) >= 0 else list(range(len(raw)))


def read_episode_set(
    layout: Layout, split: str, scene_index: dict[str, int], scene, num_episodes: int | None = None
) -> EpisodeSet:
    """The first ``num_episodes`` (all by default) episodes of ``split`` as an :class:`EpisodeSet`."""
    raw = read_raw_episodes(layout, split)
    if not raw:
        raise FileFormatError(f"the split {split!r} of {layout.episodes_dir()} holds no episodes")
    ids = integer_ids(raw)
    count = len(raw) if num_episodes is None else min(int(num_episodes), len(raw))
    reader = EpisodeReader(split, scene_index, scene)
    episodes = [reader.episode(path, e, k) for (path, e), k in zip(raw[:count], ids[:count])]
    return EpisodeSet(split=split, episodes=episodes, object_split="soundspaces", seed=0)
