"""Where things are in a SoundSpaces 1 data root (``../shared/SOUNDSPACES_FORMAT.md``; docs/soundspaces.md).

``ROOT`` is SoundSpaces' ``data`` folder, or the folder that holds it::

    metadata/{dataset}/{scene}/points.txt, graph.pkl
    binaural_rirs/{dataset}/{scene}/{az}/{r}_{s}.wav           az in 0 90 180 270
    sounds/semantic_splits/{train,val,test}/{category}.wav
    sounds/1s_all_distractor/{sound}.wav                       distractor splits only
    scene_observations/{dataset}/{scene}.pkl                   vision only
    datasets/semantic_audionav/{dataset}/v1/{split}/{split}.json.gz, content/{scene}.json.gz
    scene_datasets/{dataset}/{scene}/{scene}.house              optional (semantics)

``dataset`` is ``mp3d`` or ``replica``. Nothing here reads a file: :class:`Layout` builds paths and checks that the
folders a world needs exist, naming the first one that does not.
"""

from __future__ import annotations

import os
from pathlib import Path

DATASETS = ("mp3d", "replica")
AZIMUTHS = (0, 90, 180, 270)
DOWNLOAD_HINT = "see https://github.com/facebookresearch/sound-spaces (SoundSpaces 1 data) and docs/soundspaces.md"


class Layout:
    """The paths of a SoundSpaces data root.

    Args:
        root: SoundSpaces' ``data`` folder, or the folder holding it.
        dataset: ``mp3d`` or ``replica``; None: the one dataset ``metadata/`` holds.

    Examples:
        >>> import tempfile
        >>> from ksaven.soundspaces.fixture import write_fixture
        >>> root = write_fixture(tempfile.mkdtemp())
        >>> layout = Layout(root)
        >>> layout.dataset, layout.scenes(), layout.rir_file("scene_a", 90, 3, 7).name
        ('mp3d', ('scene_a', 'scene_b'), '3_7.wav')
    """

    def __init__(self, root: str | os.PathLike, dataset: str | None = None):
        given = Path(root).expanduser()
        if not given.is_dir():
            raise FileNotFoundError(f"SoundSpaces data root {given} is not a folder; {DOWNLOAD_HINT}")
        self.data = given if (given / "metadata").is_dir() or not (given / "data").is_dir() else given / "data"
        metadata = self.data / "metadata"
        if not metadata.is_dir():
            raise FileNotFoundError(
                f"{metadata} is missing: {given} is not a SoundSpaces data root (it needs metadata/, binaural_rirs/, "
                f"sounds/ and datasets/); {DOWNLOAD_HINT}"
            )
        present = tuple(d for d in DATASETS if (metadata / d).is_dir())
        if dataset is None:
            if len(present) != 1:
                raise FileNotFoundError(
                    f"{metadata} holds {'no' if not present else ' and '.join(present)} dataset folder"
                    f"{'s' * (len(present) > 1)} of {DATASETS}; "
                    + ("name one: soundspaces/mp3d:ROOT or soundspaces/replica:ROOT" if present else DOWNLOAD_HINT)
                )
            dataset = present[0]
        if dataset not in DATASETS:
            raise ValueError(f"unknown SoundSpaces dataset {dataset!r}; expected one of {DATASETS}")
        if dataset not in present:
            raise FileNotFoundError(f"{metadata / dataset} is missing; {DOWNLOAD_HINT}")
        self.dataset = dataset

    def __repr__(self) -> str:
        return f"Layout({str(self.data)!r}, dataset={self.dataset!r})"

    # ------------------------------------------------------------------ scenes
    def scenes(self) -> tuple[str, ...]:
        """The scenes with metadata, sorted (a world's house ``i`` is scene ``i``)."""
        return tuple(sorted(p.name for p in (self.data / "metadata" / self.dataset).iterdir() if p.is_dir()))

    def metadata_dir(self, scene: str) -> Path:
        return self.data / "metadata" / self.dataset / scene

    def points_file(self, scene: str) -> Path:
        return self.metadata_dir(scene) / "points.txt"

    def graph_file(self, scene: str) -> Path:
        return self.metadata_dir(scene) / "graph.pkl"

    def rir_dir(self, scene: str) -> Path:
        return self.data / "binaural_rirs" / self.dataset / scene

    def rir_file(self, scene: str, azimuth: int, receiver: int, source: int) -> Path:
        """The binaural RIR heard at node ``receiver`` from ``source`` with the RIR folder's azimuth ``azimuth``."""
        return self.rir_dir(scene) / str(int(azimuth)) / f"{int(receiver)}_{int(source)}.wav"

    def observations_file(self, scene: str) -> Path:
        return self.data / "scene_observations" / self.dataset / f"{scene}.pkl"

    def house_file(self, scene: str) -> Path:
        return self.data / "scene_datasets" / self.dataset / scene / f"{scene}.house"

    # ------------------------------------------------------------------ sounds
    def sound_file(self, sound_id: str) -> Path:
        """An episode's ``sound_id`` (``"{split}/{category}.wav"``) under ``sounds/semantic_splits``."""
        return self.data / "sounds" / "semantic_splits" / sound_id

    def distractor_file(self, sound_id: str) -> Path:
        return self.data / "sounds" / "1s_all_distractor" / sound_id

    # ------------------------------------------------------------------ episodes
    def episodes_dir(self) -> Path:
        return self.data / "datasets" / "semantic_audionav" / self.dataset / "v1"

    def splits(self) -> tuple[str, ...]:
        """The episode splits present (folders of ``datasets/semantic_audionav/{dataset}/v1`` with an index file)."""
        folder = self.episodes_dir()
        if not folder.is_dir():
            return ()
        return tuple(sorted(p.name for p in folder.iterdir() if (p / f"{p.name}.json.gz").is_file()))

    def split_index(self, split: str) -> Path:
        return self.episodes_dir() / split / f"{split}.json.gz"

    def split_content(self, split: str) -> Path:
        return self.episodes_dir() / split / "content"

    def check(self, *, scenes=None, vision: bool = False) -> None:
        """Raise ``FileNotFoundError`` naming the first folder or file missing for ``scenes`` (all by default):
        each scene's ``points.txt``, ``graph.pkl`` and RIR folder, the sound folder, the episode folder and, with
        ``vision``, each scene's observation file."""
        scenes = self.scenes() if scenes is None else scenes
        if not scenes:
            raise FileNotFoundError(f"{self.data / 'metadata' / self.dataset} holds no scene folders; {DOWNLOAD_HINT}")
        needed = [self.data / "sounds" / "semantic_splits", self.episodes_dir()]
        for scene in scenes:
            needed += [self.points_file(scene), self.graph_file(scene), self.rir_dir(scene)]
            if vision:
                needed.append(self.observations_file(scene))
        for path in needed:
            if not path.exists():
                raise FileNotFoundError(f"{path} is missing from the SoundSpaces root {self.data}; {DOWNLOAD_HINT}")
