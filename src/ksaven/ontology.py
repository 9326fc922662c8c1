"""The task's vocabulary: 21 object and 24 region categories, their namespaced ids, the paper's
knowledge-graph tables, and every split (houses, sounding objects, sound clips, evaluation sets).

Categories are spelled as in the paper's appendix. Objects keep SAVi's index order (``chair`` is 0,
``clothes`` is 20), so a one-hot category or a 21-way score vector means the same thing everywhere.
Regions are the 22 of the knowledge-graph tables plus ``outdoor`` and ``stairs`` from the vision
classifier's table, in alphabetical order.

A vertex id is namespaced: ``object:toilet`` and ``region:toilet`` are different vertices.

Examples:
    >>> from ksaven import ontology
    >>> len(ontology.OBJECTS), len(ontology.REGIONS)
    (21, 24)
    >>> ontology.object_id("toilet"), ontology.region_id("toilet")
    ('object:toilet', 'region:toilet')
    >>> ontology.object_split("default").unheard
    ('cushion', 'stool', 'tv_monitor', 'bathtub', 'fireplace')
    >>> ontology.knowledge_tables().object_regions["gym_equipment"]
    ('workout/gym/exercise',)
"""

from __future__ import annotations

import dataclasses
import functools
import json
from importlib import resources

import numpy as np

OBJECTS: tuple[str, ...] = (
    "chair",
    "table",
    "picture",
    "cabinet",
    "cushion",
    "sofa",
    "bed",
    "chest_of_drawers",
    "plant",
    "sink",
    "toilet",
    "stool",
    "towel",
    "tv_monitor",
    "shower",
    "bathtub",
    "counter",
    "fireplace",
    "gym_equipment",
    "seating",
    "clothes",
)

REGIONS: tuple[str, ...] = (
    "balcony",
    "bathroom",
    "bedroom",
    "closet",
    "dining room",
    "entryway/foyer/lobby",
    "familyroom/lounge",
    "hallway",
    "junk",
    "kitchen",
    "laundryroom/mudroom",
    "living room",
    "lounge",
    "meetingroom/conferenceroom",
    "office",
    "other room",
    "outdoor",
    "porch/terrace/deck",
    "rec/game",
    "spa/sauna",
    "stairs",
    "toilet",
    "utilityroom/toolroom",
    "workout/gym/exercise",
)

NUM_OBJECTS = len(OBJECTS)
NUM_REGIONS = len(REGIONS)
OBJECT_INDEX = {name: i for i, name in enumerate(OBJECTS)}
REGION_INDEX = {name: i for i, name in enumerate(REGIONS)}

OBJECT_NAMESPACE = "object"
REGION_NAMESPACE = "region"


def _check(name: str, known: dict[str, int], what: str) -> str:
    if name not in known:
        raise ValueError(f"unknown {what} {name!r}; expected one of: {', '.join(known)}")
    return name


def check_object(name: str) -> str:
    """Return ``name`` if it is one of the 21 object categories, else raise a ValueError listing them."""
    return _check(name, OBJECT_INDEX, "object category")


def check_region(name: str) -> str:
    """Return ``name`` if it is one of the 24 region categories, else raise a ValueError listing them."""
    return _check(name, REGION_INDEX, "region category")


def object_id(name: str) -> str:
    """The namespaced vertex id of an object category: ``object_id("sink") == "object:sink"``."""
    return f"{OBJECT_NAMESPACE}:{check_object(name)}"


def region_id(name: str) -> str:
    """The namespaced vertex id of a region category: ``region_id("kitchen") == "region:kitchen"``."""
    return f"{REGION_NAMESPACE}:{check_region(name)}"


def parse_id(vertex_id: str) -> tuple[str, str]:
    """Split a namespaced id into ``(namespace, name)``, checking both."""
    namespace, sep, name = vertex_id.partition(":")
    if not sep or namespace not in (OBJECT_NAMESPACE, REGION_NAMESPACE):
        raise ValueError(f"bad vertex id {vertex_id!r}; expected 'object:<name>' or 'region:<name>'")
    (check_object if namespace == OBJECT_NAMESPACE else check_region)(name)
    return namespace, name


#: The 45 knowledge-graph vertices: the 21 objects, then the 24 regions.
VERTEX_IDS: tuple[str, ...] = tuple(object_id(o) for o in OBJECTS) + tuple(region_id(r) for r in REGIONS)


# --------------------------------------------------------------------------------------------------
# The paper's knowledge-graph tables (package data, transcribed row by row)
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class KnowledgeTables:
    """The paper's two appendix tables, as four relations, each row in the paper's order.

    ``object_objects[o]``: objects found near ``o``; ``object_regions[o]``: regions holding ``o``;
    ``region_objects[r]``: objects a region ``r`` holds; ``region_regions[r]``: regions like ``r``.
    The tables name 22 regions: ``outdoor`` and ``stairs`` appear in none of them.
    """

    object_objects: dict[str, tuple[str, ...]]
    object_regions: dict[str, tuple[str, ...]]
    region_objects: dict[str, tuple[str, ...]]
    region_regions: dict[str, tuple[str, ...]]
    source: str


@functools.cache
def knowledge_tables() -> KnowledgeTables:
    """Load the paper's tables from ``ksaven/data/knowledge_tables.json``, checking every name in them."""
    raw = json.loads(resources.files("ksaven").joinpath("data/knowledge_tables.json").read_text())
    checks = {
        "object_objects": (check_object, check_object),
        "object_regions": (check_object, check_region),
        "region_objects": (check_region, check_object),
        "region_regions": (check_region, check_region),
    }
    tables = {}
    for relation, (check_head, check_tail) in checks.items():
        tables[relation] = {
            check_head(head): tuple(check_tail(t) for t in tails) for head, tails in raw[relation].items()
        }
    return KnowledgeTables(**tables, source=raw["source"])


# --------------------------------------------------------------------------------------------------
# Splits: every split is listed here, and only here
# --------------------------------------------------------------------------------------------------

NUM_HOUSES = 85
#: The 17 unseen houses of the default world (drawn once with numpy's default_rng(2023)); the other 68 are seen.
UNSEEN_HOUSES: tuple[int, ...] = (4, 6, 8, 11, 15, 19, 20, 21, 32, 33, 36, 43, 44, 49, 54, 62, 82)
SEEN_HOUSES: tuple[int, ...] = tuple(i for i in range(NUM_HOUSES) if i not in UNSEEN_HOUSES)
HOUSE_SPLIT_NAMES = ("seen", "unseen", "all")


def house_split(name: str, num_houses: int = NUM_HOUSES) -> tuple[int, ...]:
    """House indices of split ``name`` (``seen``, ``unseen`` or ``all``) in a world of ``num_houses`` houses.

    The default world of 85 houses uses :data:`UNSEEN_HOUSES`; a world of another size (a test fixture, a
    smaller quickstart) makes every fifth house unseen (indices 4, 9, 14, ...).
    """
    if name not in HOUSE_SPLIT_NAMES:
        raise ValueError(f"unknown house split {name!r}; expected one of {HOUSE_SPLIT_NAMES}")
    if num_houses < 1:
        raise ValueError(f"a world needs at least one house, got num_houses={num_houses}")
    unseen = UNSEEN_HOUSES if num_houses == NUM_HOUSES else tuple(range(4, num_houses, 5))
    if name == "unseen":
        return unseen
    if name == "seen":
        return tuple(i for i in range(num_houses) if i not in unseen)
    return tuple(range(num_houses))


NUM_UNHEARD = 5
#: The default unheard objects: one broad object (cushion is in 13 regions of the tables) and four narrow ones
#: (tv_monitor and stool in 3, bathtub and fireplace in 1), each with heard relatives in the tables.
DEFAULT_UNHEARD: tuple[str, ...] = ("cushion", "stool", "tv_monitor", "bathtub", "fireplace")
#: Named object splits besides ``default``: ``seeded-<n>`` draws 5 unheard objects with default_rng(n).
SEEDED_OBJECT_SPLIT_PREFIX = "seeded-"
OBJECT_SPLIT_NAMES = ("default", "seeded-1", "seeded-2")


@dataclasses.dataclass(frozen=True)
class ObjectSplit:
    """Which sounding objects agents hear in training (``heard``) and which only at test (``unheard``)."""

    name: str
    heard: tuple[str, ...]
    unheard: tuple[str, ...]


def object_split(name: str = "default") -> ObjectSplit:
    """The object split called ``name``: ``default`` or ``seeded-<n>`` (n a non-negative integer)."""
    if name == "default":
        unheard = DEFAULT_UNHEARD
    elif name.startswith(SEEDED_OBJECT_SPLIT_PREFIX) and name[len(SEEDED_OBJECT_SPLIT_PREFIX) :].isdigit():
        rng = np.random.default_rng(int(name[len(SEEDED_OBJECT_SPLIT_PREFIX) :]))
        unheard = tuple(OBJECTS[i] for i in sorted(rng.choice(NUM_OBJECTS, NUM_UNHEARD, replace=False)))
    else:
        raise ValueError(
            f"unknown object split {name!r}; expected 'default' or 'seeded-<n>' (for example {OBJECT_SPLIT_NAMES})"
        )
    heard = tuple(o for o in OBJECTS if o not in unheard)
    return ObjectSplit(name=name, heard=heard, unheard=unheard)


CLIPS_PER_CATEGORY = 24
#: Clip indices of every category, by use. The sound library (``ksaven.sensors.sounds``) fills them.
CLIP_SPLITS: dict[str, tuple[int, ...]] = {
    "train": tuple(range(0, 16)),
    "val": tuple(range(16, 20)),
    "test": tuple(range(20, 24)),
}


def clip_indices(use: str) -> tuple[int, ...]:
    """Clip indices for ``use`` in ``train``, ``val`` or ``test``."""
    if use not in CLIP_SPLITS:
        raise ValueError(f"unknown clip split {use!r}; expected one of {tuple(CLIP_SPLITS)}")
    return CLIP_SPLITS[use]


@dataclasses.dataclass(frozen=True)
class EpisodeSplit:
    """An episode distribution: which houses, which objects sound, which clips play."""

    name: str
    houses: str  # a house split name: seen, unseen or all
    objects: str  # "heard", "unheard" or "all"
    clips: str  # a key of CLIP_SPLITS


#: The four test splits of the paper, the validation split, and the training distribution.
EPISODE_SPLITS: dict[str, EpisodeSplit] = {
    s.name: s
    for s in (
        EpisodeSplit("SH/HS", houses="seen", objects="heard", clips="test"),
        EpisodeSplit("SH/US", houses="seen", objects="unheard", clips="test"),
        EpisodeSplit("UH/HS", houses="unseen", objects="heard", clips="test"),
        EpisodeSplit("UH/US", houses="unseen", objects="unheard", clips="test"),
        EpisodeSplit("val", houses="seen", objects="heard", clips="val"),
        EpisodeSplit("train", houses="seen", objects="heard", clips="train"),
    )
}
TEST_SPLITS: tuple[str, ...] = ("SH/HS", "SH/US", "UH/HS", "UH/US")
FILE_SPLITS: tuple[str, ...] = (*TEST_SPLITS, "val")  # the splits shipped as episode files


def episode_split(name: str) -> EpisodeSplit:
    """The episode split called ``name`` (``SH/HS``, ``SH/US``, ``UH/HS``, ``UH/US``, ``val`` or ``train``)."""
    if name not in EPISODE_SPLITS:
        raise ValueError(f"unknown split {name!r}; expected one of {tuple(EPISODE_SPLITS)}")
    return EPISODE_SPLITS[name]


#: Training protocols of the pretrained classifiers: ``strict`` uses seen houses only (and, for hearing,
#: heard objects only), so the unseen and unheard splits measure generalisation; ``paper`` uses all houses
#: and all 21 objects, as the paper did.
PROTOCOLS: dict[str, dict[str, str]] = {
    "strict": {"houses": "seen", "objects": "heard"},
    "paper": {"houses": "all", "objects": "all"},
}


def protocol(name: str) -> dict[str, str]:
    """The house and object splits the classifiers of protocol ``name`` train on."""
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol {name!r}; expected one of {tuple(PROTOCOLS)}")
    return PROTOCOLS[name]


def split_objects(split: EpisodeSplit, objects: ObjectSplit) -> tuple[str, ...]:
    """The categories that may sound in ``split`` under the object split ``objects``."""
    return {"heard": objects.heard, "unheard": objects.unheard, "all": OBJECTS}[split.objects]


def split_file_name(name: str) -> str:
    """A file-system-safe name for a split: ``SH/HS`` -> ``sh_hs``."""
    return episode_split(name).name.lower().replace("/", "_")
