"""``HouseWorld``: one house as plain data (rooms, doors, objects), what follows from it (navigation grid,
viewpoints), its seeded generator, and its versioned file format.

A house file is gzip-compressed JSON holding only the generated data; the navigation grid, geodesics and
viewpoints are recomputed from it on load (they are pure functions of it), so a loaded house equals the
generated one exactly.

Examples:
    >>> from ksaven.world.house import generate_house
    >>> house = generate_house(seed=7, house_id="house_007")
    >>> house.nav.num_nodes > 30, len(house.objects) > 5
    (True, True)
    >>> obj = house.goal_objects()[0]
    >>> bool(len(house.viewpoints(obj)) > 0)
    True
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.files import FileFormatError, read_json_gz, write_json_gz
from ksaven.world import camera
from ksaven.world.floorplan import FloorPlan, Room, generate_floorplan
from ksaven.world.furnishing import SceneObject, blocked_cells, furnish
from ksaven.world.navigation import NavGraph, open_boundaries

#: Version of the house file layout; files of another version are refused with a clear error.
FORMAT_VERSION = 1
#: Version of the generator; part of the cache key, so changing the generator never serves stale houses.
GENERATOR_VERSION = 2
FILE_KIND = "ksaven-house"


class HouseFormatError(FileFormatError):
    """A house file that is not a ksaven house of this format version."""


@dataclasses.dataclass(eq=False)
class HouseWorld:
    """One house: a grid of rooms joined by doors, with objects in them.

    Attributes:
        house_id: the house's name, used as ``scene_id`` in episode files.
        room_map: int16 [H, W], the room of each 1 m cell, -1 outside.
        rooms: the rooms, each a rectangle of cells with a region category.
        doors: open boundaries ``(ax, ay, bx, by)`` between 4-adjacent cells of two rooms.
        objects: object instances with their boxes (metres, z up).
        seed: the integers the generator was seeded with.
    """

    house_id: str
    room_map: np.ndarray
    rooms: list[Room]
    doors: list[tuple[int, int, int, int]]
    objects: list[SceneObject]
    seed: tuple[int, ...] = ()
    size_class: str = ""
    generator_version: int = GENERATOR_VERSION

    # ----- derived -----
    @functools.cached_property
    def content_hash(self) -> str:
        """sha256 of the house file's content (canonical JSON of :meth:`to_dict`): what caches key on."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":")).encode()).hexdigest()

    @functools.cached_property
    def blocked(self) -> np.ndarray:
        """bool [H, W]: cells whose centre an object's footprint covers."""
        out = np.zeros(self.room_map.shape, dtype=bool)
        for obj in self.objects:
            cells = blocked_cells(obj.box)
            if len(cells):
                out[cells[:, 1], cells[:, 0]] = True
        return out

    @functools.cached_property
    def nav(self) -> NavGraph:
        """The navigation grid (free nodes, moves, geodesics, plans)."""
        return NavGraph(self.room_map, self.doors, self.blocked)

    @functools.cached_property
    def sight_boundaries(self) -> tuple[np.ndarray, np.ndarray]:
        """``(open_x, open_y)``: boundaries a sight line may cross (walls block, doors and rooms do not)."""
        return open_boundaries(self.room_map, self.doors, outside_open=True)

    @functools.cached_property
    def _views(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per object: viewpoint nodes int64 [V] and the headings that see it, bool [V, 4]."""
        out = []
        positions = self.nav.positions.astype(np.float64)
        open_x, open_y = self.sight_boundaries
        for obj in self.objects:
            near = np.nonzero(camera.footprint_distance(positions, obj.box) <= camera.VIEWPOINT_RADIUS)[0]
            headings = camera.visible_headings(positions[near], obj.box, open_x, open_y)
            seen = headings.any(axis=1)
            out.append((near[seen], headings[seen]))
        return out

    def viewpoints(self, obj: int) -> np.ndarray:
        """int64 [V]: the nodes within 1 m of object ``obj``'s box from which some heading sees it."""
        return self._views[obj][0]

    def viewpoint_headings(self, obj: int) -> np.ndarray:
        """bool [V, 4]: which headings see object ``obj`` from each of its viewpoints."""
        return self._views[obj][1]

    def goal_objects(self, categories=None) -> list[int]:
        """Indices of objects with at least one viewpoint (optionally only of the given categories)."""
        allowed = set(ontology.OBJECTS if categories is None else categories)
        return [i for i, o in enumerate(self.objects) if o.category in allowed and len(self.viewpoints(i))]

    def room_of_node(self, nodes: np.ndarray) -> np.ndarray:
        cells = self.nav.cells[np.asarray(nodes)]
        return self.room_map[cells[..., 1], cells[..., 0]]

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) of the grid, in cells."""
        return tuple(self.room_map.shape)

    # ----- serialisation -----
    def to_dict(self) -> dict:
        return {
            "kind": FILE_KIND,
            "format_version": FORMAT_VERSION,
            "generator_version": self.generator_version,
            "house_id": self.house_id,
            "seed": list(self.seed),
            "size_class": self.size_class,
            "room_map": self.room_map.tolist(),
            "rooms": [[r.region, r.x0, r.y0, r.x1, r.y1] for r in self.rooms],
            "doors": [list(d) for d in self.doors],
            "objects": [[o.category, o.room, list(o.box), o.against_prior] for o in self.objects],
        }

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> HouseWorld:
        if not isinstance(data, dict) or data.get("kind") != FILE_KIND:
            raise HouseFormatError(f"{source} is not a ksaven house file (no kind={FILE_KIND!r} field)")
        version = data.get("format_version")
        if version != FORMAT_VERSION:
            raise HouseFormatError(
                f"{source} is a house file of format version {version}, this ksaven reads version "
                f"{FORMAT_VERSION}; rebuild it with `ksaven houses build --force`"
            )
        try:
            rooms = [
                Room(ontology.check_region(r), int(x0), int(y0), int(x1), int(y1))
                for r, x0, y0, x1, y1 in data["rooms"]
            ]
            objects = [
                SceneObject(ontology.check_object(c), int(room), tuple(float(v) for v in box), bool(odd))
                for c, room, box, odd in data["objects"]
            ]
            return cls(
                house_id=str(data["house_id"]),
                room_map=np.asarray(data["room_map"], dtype=np.int16),
                rooms=rooms,
                doors=[tuple(int(v) for v in d) for d in data["doors"]],
                objects=objects,
                seed=tuple(int(s) for s in data["seed"]),
                size_class=str(data["size_class"]),
                generator_version=int(data["generator_version"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise HouseFormatError(f"{source} is a corrupt house file: {exc}") from exc

    def save(self, path: str | os.PathLike) -> Path:
        """Write the house to ``path`` (gzip JSON), atomically: a temporary file renamed into place."""
        return write_json_gz(path, self.to_dict())

    @classmethod
    def load(cls, path: str | os.PathLike) -> HouseWorld:
        return cls.from_dict(read_json_gz(path, what="house file"), source=str(path))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, HouseWorld) and self.to_dict() == other.to_dict()


def generate_house(
    seed: int | tuple[int, ...],
    house_id: str,
    *,
    size_class: str | None = None,
    against_prior_share: float = 0.05,
) -> HouseWorld:
    """Generate one house, deterministically from ``seed`` (an int or a tuple of ints).

    Args:
        seed: seeds a numpy Generator through ``SeedSequence``; the same seed gives the same house.
        house_id: the name the house goes by.
        size_class: ``small`` (about 40-90 nodes), ``medium`` or ``large`` (up to about 300); None draws one.
        against_prior_share: share of objects placed in regions the tables do not pair them with.
    """
    seed = (seed,) if isinstance(seed, int) else tuple(int(s) for s in seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    plan: FloorPlan = generate_floorplan(rng, size_class)
    objects = furnish(plan, rng, against_prior_share=against_prior_share)
    return HouseWorld(
        house_id=house_id,
        room_map=plan.room_map,
        rooms=plan.rooms,
        doors=[tuple(d) for d in plan.doors],
        objects=objects,
        seed=seed,
        size_class=plan.size_class,
    )
