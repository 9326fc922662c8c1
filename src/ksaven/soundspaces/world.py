"""``SoundSpacesWorld``: a SoundSpaces 1 data root (Matterport3D or Replica) as a ksaven world, without habitat-sim.

House ``i`` is the root's ``i``-th scene (in name order), a :class:`~ksaven.soundspaces.scene.SoundSpacesScene`
read when first used; its episodes are the root's files (:mod:`ksaven.soundspaces.episodes`), so the world answers
``episode_set(split)`` instead of sampling; its sensors (``default_sensors``) are ksaven's pose, category, episode
id and goal sensors, ksaven's vision sensor over the scenes' cached observations, and
:class:`~ksaven.soundspaces.audio.SoundSpacesAudioSensor`. The TorchRL env, its transforms, the evaluator and its
tables take it where they take a :class:`~ksaven.world.World`.

Examples:
    >>> import tempfile
    >>> from ksaven.soundspaces import SoundSpacesWorld, write_fixture
    >>> world = SoundSpacesWorld(write_fixture(tempfile.mkdtemp()))
    >>> len(world), world.splits, world.house(0).nav.num_nodes
    (2, ('test', 'train', 'val'), 12)
"""

from __future__ import annotations

import os

from tqdm.auto import tqdm

from ksaven.sensors import CategorySensor, EpisodeIdSensor, GoalSensor, PoseSensor, Sensor, VisionSensor
from ksaven.soundspaces.audio import SoundSpacesAudioSensor
from ksaven.soundspaces.episodes import read_episode_set
from ksaven.soundspaces.layout import DATASETS, Layout
from ksaven.soundspaces.observations import SceneViewCache
from ksaven.soundspaces.scene import SoundSpacesScene
from ksaven.world import World
from ksaven.world.episodes import EpisodeSet

DATA_PREFIX = "soundspaces"


class SoundSpacesWorld:
    """The scenes and episodes of a SoundSpaces data root (see the module docstring).

    Args:
        root: SoundSpaces' ``data`` folder, or the folder holding it.
        dataset: ``mp3d`` or ``replica``; None: the one the root holds.
    """

    directory = None  # nothing is cached on disk: the root is read as it is

    def __init__(self, root: str | os.PathLike, dataset: str | None = None):
        self.layout = Layout(root, dataset)
        self.scene_names = self.layout.scenes()
        self.layout.check(scenes=self.scene_names)
        self.num_houses = len(self.scene_names)
        self.scene_index = {name: i for i, name in enumerate(self.scene_names)}
        self._scenes: dict[int, SoundSpacesScene] = {}
        self._sets: dict[tuple[str, int | None], EpisodeSet] = {}

    def __len__(self) -> int:
        return self.num_houses

    def __repr__(self) -> str:
        return f"SoundSpacesWorld({str(self.layout.data)!r}, dataset={self.layout.dataset!r}, {self.num_houses} scenes)"

    def describe(self) -> dict:
        """What identifies this world, as stored beside evaluation results."""
        return {
            "soundspaces": str(self.layout.data.resolve()),
            "dataset": self.layout.dataset,
            "scenes": self.num_houses,
        }

    def house_id(self, index: int) -> str:
        return self.scene_names[index]

    def house_indices(self, split: str = "all") -> tuple[int, ...]:
        """Every scene: a SoundSpaces root splits scenes by its episode files, not by house index."""
        return tuple(range(self.num_houses))

    def house(self, index: int) -> SoundSpacesScene:
        """Scene ``index``, its metadata read on first use."""
        index = int(index)
        if not 0 <= index < self.num_houses:
            raise IndexError(f"scene index {index} is out of range for a root of {self.num_houses} scenes")
        if index not in self._scenes:
            self._scenes[index] = SoundSpacesScene(self.layout, self.scene_names[index])
        return self._scenes[index]

    def build(self, indices=None, *, force: bool = False, progress: bool = True) -> list[SoundSpacesScene]:
        """Read the given scenes' metadata (all by default); ``force`` is accepted for ``World``'s signature."""
        indices = range(self.num_houses) if indices is None else indices
        return [self.house(i) for i in tqdm(indices, desc="scenes", disable=not progress, leave=False)]

    # ------------------------------------------------------------------ episodes (world.episodes.EpisodeFiles)
    @property
    def splits(self) -> tuple[str, ...]:
        """The episode splits the root holds."""
        return self.layout.splits()

    def check_split(self, split: str) -> str:
        if split not in self.splits:
            raise ValueError(
                f"unknown split {split!r} for the SoundSpaces root {self.layout.data}; it holds "
                f"{', '.join(self.splits) or 'no splits'} (folders of {self.layout.episodes_dir()})"
            )
        return split

    def episode_set(self, split: str, *, num_episodes: int | None = None) -> EpisodeSet:
        """The first ``num_episodes`` episodes of ``split`` (all by default), read once."""
        self.check_split(split)
        key = (split, num_episodes)
        if key not in self._sets:
            self._sets[key] = read_episode_set(self.layout, split, self.scene_index, self.house, num_episodes)
        episodes = self._sets[key]
        return EpisodeSet(split, list(episodes.episodes), episodes.object_split, episodes.seed, self.describe())

    def split_scenes(self, split: str) -> tuple[int, ...]:
        """The indices of the scenes that ``split``'s episodes use, in order."""
        return tuple(sorted({int(e.house) for e in self.episode_set(split).episodes}))

    # ------------------------------------------------------------------ sensors (sensors.base.SensorWorld)
    def default_sensors(self, families: str = "default") -> list[Sensor]:
        """Pose, category, episode id, vision (the cached observations), SoundSpaces' audio and the privileged goal.
        ``families`` must be ``"default"``: the sound-family control needs ksaven's procedural sound library."""
        if families != "default":
            raise ValueError(
                f"families={families!r}: a SoundSpaces root plays its own clips; the sound-family control "
                f"(shuffled families) runs only on ksaven's houses"
            )
        vision = VisionSensor(SceneViewCache())
        return [PoseSensor(), CategorySensor(), EpisodeIdSensor(), vision, SoundSpacesAudioSensor(), GoalSensor()]


def parse_data(spec: str) -> tuple[str, str | None] | None:
    """``(root, dataset)`` of a data option ``soundspaces:ROOT`` or ``soundspaces/mp3d:ROOT``
    (``soundspaces/replica:ROOT``); None for anything else (ksaven's own houses).

    Examples:
        >>> parse_data("soundspaces/replica:/data/ss"), parse_data("soundspaces:data"), parse_data("ksaven")
        (('/data/ss', 'replica'), ('data', None), None)
    """
    head, sep, root = str(spec).partition(":")
    if not sep:
        return None
    name, _, dataset = head.partition("/")
    if name != DATA_PREFIX:
        return None
    if dataset and dataset not in DATASETS:
        raise ValueError(f"data {spec!r}: unknown SoundSpaces dataset {dataset!r}; expected one of {DATASETS}")
    if not root:
        raise ValueError(f"data {spec!r} names no folder: give soundspaces:ROOT, ROOT the SoundSpaces data folder")
    return root, dataset or None


def open_data(spec: str) -> SoundSpacesWorld:
    """The world of a data option ``soundspaces:ROOT`` (see :func:`parse_data`)."""
    parsed = parse_data(spec)
    if parsed is None:
        raise ValueError(
            f"data {spec!r} is not a SoundSpaces root; expected soundspaces:ROOT, soundspaces/mp3d:ROOT or "
            f"soundspaces/replica:ROOT"
        )
    return SoundSpacesWorld(*parsed)


def make_world(data: str, world_seed: int = 0, num_houses: int | None = None) -> World | SoundSpacesWorld:
    """The world a recipe's ``data`` option names: ``""`` (or ``"ksaven"``) ksaven's houses of ``world_seed`` and
    ``num_houses``, ``soundspaces:ROOT`` a SoundSpaces root (see :func:`parse_data`)."""
    if data in ("", "ksaven", None):
        return World(world_seed, **({} if num_houses is None else {"num_houses": num_houses}))
    return open_data(data)
