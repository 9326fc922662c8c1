"""Objects placed region by region, by a count model derived from the paper's knowledge-graph tables.

Count model. For a room of region ``r``, object ``o`` is present with probability

* falling linearly from 0.9 to 0.5 along the region-objects row of ``r`` (the rows list a region's
  most frequent objects first; the tables' object-regions rows name exactly the same pairs),
* ``1`` for a region's fixtures (a bathroom's toilet and sink, a bedroom's bed, ...; each is in the
  region's row, the rule only makes it certain),
* :data:`RARE` for objects homes seldom have even where they belong (a fireplace in a living room),
* ``0`` otherwise.

Every pair of the tables is thus clearly more frequent than the rarest object at its best, which is what
lets ``ksaven.kg.builder`` recover the paper's graph from counts of these houses.

A present object has ``1 + Poisson(extra)`` instances, ``extra`` growing with the room's area for the
objects real homes hold many of (chairs, pictures, cushions). ``outdoor`` and ``stairs`` are in no table,
so they hold none of the 21 objects unless placed there against the priors. Then a share of the
instances (``against_prior_share``, default 5%) move to a room whose region the tables never pair
with them: real scans have such oddities (the paper's appendix shows a bathtub in a living room).

Placement. Every category has a shape (:data:`SHAPES`): sizes, height, and how it stands (against a wall,
hung on one, in a corner, in the room's middle, next to a host such as a chair by a table, or on a host
such as a cushion on a sofa; what finds no room in the middle or a corner stands against a wall, as a
table in a narrow room does). A candidate position is kept only if its box intersects no other box, keeps
door openings clear, leaves every room a free node and keeps the whole house connected. A node is
*blocked* when an object's footprint covers its cell centre.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ksaven import ontology
from ksaven.world.floorplan import FloorPlan, Room
from ksaven.world.navigation import NavGraph

#: Each region's fixtures: present in every room of that region (all are in the region's table row).
FIXTURES = {
    "bathroom": ("toilet", "sink"),
    "toilet": ("toilet",),
    "kitchen": ("counter", "sink"),
    "bedroom": ("bed",),
    "living room": ("sofa",),
    "dining room": ("table",),
    "closet": ("clothes",),
    "workout/gym/exercise": ("gym_equipment",),
    "office": ("table",),
}
#: Objects present in few rooms even of the regions they belong to.
RARE = {"fireplace": 0.3}
ROW_TOP, ROW_BOTTOM = 0.9, 0.5  # presence of the first and the last object of a region's row
#: Extra instances per 12 m^2 of room (Poisson mean) beyond the first.
EXTRA_PER_12M2 = {
    "chair": 0.3,
    "picture": 0.2,
    "cushion": 0.3,
    "plant": 0.1,
    "cabinet": 0.2,
    "stool": 0.4,
    "towel": 0.2,
}
DOOR_CLEARANCE = 0.6  # metres kept free in front of a door, on both sides


@dataclasses.dataclass(frozen=True)
class Shape:
    """How a category looks and stands: ranges (metres) of its size along the wall (``width``), into the
    room (``depth``), its ``height`` and its ``elevation`` above the floor; its ``placement``; its hosts."""

    width: tuple[float, float]
    depth: tuple[float, float]
    height: tuple[float, float]
    placement: str  # wall | hung | corner | center | near | on
    elevation: tuple[float, float] = (0.0, 0.0)
    hosts: tuple[str, ...] = ()


SHAPES: dict[str, Shape] = {
    "chair": Shape((0.45, 0.55), (0.45, 0.55), (0.8, 1.0), "near", hosts=("table",)),
    "table": Shape((0.8, 1.8), (0.7, 1.0), (0.7, 0.78), "center"),
    "picture": Shape((0.4, 1.2), (0.03, 0.05), (0.3, 0.9), "hung", elevation=(1.1, 1.5)),
    "cabinet": Shape((0.6, 1.6), (0.4, 0.48), (0.8, 2.0), "wall"),
    "cushion": Shape((0.35, 0.5), (0.35, 0.5), (0.12, 0.2), "on", hosts=("sofa", "bed", "seating", "chair")),
    "sofa": Shape((1.6, 2.4), (0.8, 0.95), (0.75, 0.9), "wall"),
    "bed": Shape((1.0, 1.9), (1.9, 2.1), (0.5, 0.65), "wall"),
    "chest_of_drawers": Shape((0.8, 1.2), (0.4, 0.48), (0.8, 1.2), "wall"),
    "plant": Shape((0.3, 0.5), (0.3, 0.45), (0.4, 1.6), "corner"),
    "sink": Shape((0.5, 0.8), (0.4, 0.48), (0.85, 0.95), "wall"),
    "toilet": Shape((0.38, 0.45), (0.6, 0.72), (0.75, 0.8), "wall"),
    "stool": Shape((0.35, 0.45), (0.35, 0.45), (0.45, 0.75), "near", hosts=("counter", "table")),
    "towel": Shape((0.4, 0.7), (0.03, 0.05), (0.5, 0.9), "hung", elevation=(0.5, 0.9)),
    "tv_monitor": Shape((0.8, 1.4), (0.06, 0.1), (0.5, 0.8), "hung", elevation=(0.6, 1.2)),
    "shower": Shape((0.8, 1.0), (0.8, 1.0), (1.9, 2.1), "corner"),
    "bathtub": Shape((1.5, 1.7), (0.7, 0.8), (0.5, 0.6), "wall"),
    "counter": Shape((1.2, 3.0), (0.55, 0.65), (0.88, 0.92), "wall"),
    "fireplace": Shape((1.0, 1.6), (0.35, 0.45), (1.0, 1.3), "wall"),
    "gym_equipment": Shape((0.6, 1.8), (0.6, 1.0), (0.5, 1.6), "wall"),
    "seating": Shape((0.9, 1.8), (0.45, 0.6), (0.45, 0.9), "wall"),
    "clothes": Shape((0.6, 1.5), (0.4, 0.48), (1.0, 1.5), "wall", elevation=(0.3, 0.5)),
}
#: Placement order: what others stand next to or on comes first, what hangs on walls last.
_ORDER = {"wall": 0, "corner": 0, "center": 0, "near": 1, "on": 2, "hung": 3}
_BIG_FIRST = ("bed", "sofa", "counter", "bathtub", "shower", "table", "fireplace", "gym_equipment")


@dataclasses.dataclass(frozen=True)
class SceneObject:
    """An object instance: its category, the room it stands in, its axis-aligned box (metres)."""

    category: str
    room: int
    box: tuple[float, float, float, float, float, float]  # x0, y0, z0, x1, y1, z1
    against_prior: bool = False

    @property
    def center(self) -> tuple[float, float, float]:
        x0, y0, z0, x1, y1, z1 = self.box
        return ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)


def presence_probabilities(region: str) -> dict[str, float]:
    """The count model's presence probability of each object in a room of ``region`` (zeros left out)."""
    row = ontology.knowledge_tables().region_objects.get(region, ())
    step = (ROW_TOP - ROW_BOTTOM) / max(len(row) - 1, 1)
    probs = {o: RARE.get(o, ROW_TOP - step * rank) for rank, o in enumerate(row)}
    for obj in FIXTURES.get(region, ()):
        probs[obj] = 1.0
    return probs


def blocked_cells(box) -> np.ndarray:
    """int64 [K, 2]: the cells whose centre lies strictly inside a box's footprint."""
    x0, y0, _, x1, y1, _ = box
    xs = np.arange(math.floor(x0 - 0.5) + 1, math.ceil(x1 - 0.5))
    ys = np.arange(math.floor(y0 - 0.5) + 1, math.ceil(y1 - 0.5))
    xs = xs[(xs + 0.5 > x0) & (xs + 0.5 < x1)]
    ys = ys[(ys + 0.5 > y0) & (ys + 0.5 < y1)]
    gx, gy = np.meshgrid(xs, ys)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def _overlap(a, b) -> bool:
    return all(a[i] < b[i + 3] and b[i] < a[i + 3] for i in range(3))


def _overlap_2d(a, zone) -> bool:
    return a[0] < zone[2] and zone[0] < a[3] and a[1] < zone[3] and zone[1] < a[4]


def _door_zones(plan: FloorPlan, room_index: int) -> list[tuple[float, float, float, float]]:
    """Rectangles ``(x0, y0, x1, y1)`` in front of the room's doors that must stay clear."""
    zones = []
    c = DOOR_CLEARANCE
    for ax, ay, bx, by in plan.doors:
        for (px, py), (qx, qy) in (((ax, ay), (bx, by)), ((bx, by), (ax, ay))):
            if plan.room_map[py, px] != room_index:
                continue
            if py == qy:  # boundary at x = max(px, qx)
                wall = max(px, qx)
                zones.append((wall - c, py, wall + c, py + 1))
            else:
                wall = max(py, qy)
                zones.append((px, wall - c, px + 1, wall + c))
    return zones


class _Placer:
    """Places boxes in a floor plan one at a time, keeping every constraint of the module docstring."""

    def __init__(self, plan: FloorPlan, rng: np.random.Generator):
        self.plan, self.rng = plan, rng
        self.blocked = np.zeros(plan.room_map.shape, dtype=bool)
        self.objects: list[SceneObject] = []
        self.zones = {i: _door_zones(plan, i) for i in range(len(plan.rooms))}
        self.door_cells = {(ax, ay) for ax, ay, _, _ in plan.doors} | {(bx, by) for _, _, bx, by in plan.doors}

    def _uniform(self, lo_hi) -> float:
        return float(self.rng.uniform(*lo_hi))

    def _fits(self, room_index: int, box, host: int | None) -> np.ndarray | None:
        """The cells the box would block if it can stand there, else None."""
        room = self.plan.rooms[room_index]
        if box[0] < room.x0 - 1e-9 or box[1] < room.y0 - 1e-9 or box[3] > room.x1 + 1e-9 or box[4] > room.y1 + 1e-9:
            return None
        if any(_overlap(box, o.box) for i, o in enumerate(self.objects) if i != host):
            return None
        if any(_overlap_2d(box, zone) for zone in self.zones[room_index]):
            return None
        cells = blocked_cells(box)
        if len(cells) == 0:
            return cells
        if any((int(x), int(y)) in self.door_cells for x, y in cells):
            return None
        blocked = self.blocked.copy()
        blocked[cells[:, 1], cells[:, 0]] = True
        nav = NavGraph(self.plan.room_map, self.plan.doors, blocked)
        free_rooms = set(self.plan.room_map[nav.cells[:, 1], nav.cells[:, 0]].tolist())
        if len(free_rooms) < len(self.plan.rooms) or nav.num_components() != 1:
            return None
        return cells

    def _candidate(self, category: str, room: Room, shape: Shape, placement: str) -> tuple[tuple, int | None] | None:
        """One random box for ``category`` in ``room`` (and the index of its host), or None."""
        rng = self.rng
        w, d, h = self._uniform(shape.width), self._uniform(shape.depth), self._uniform(shape.height)
        z0 = self._uniform(shape.elevation) if shape.elevation[1] > 0 else 0.0
        if placement in ("near", "on"):
            hosts = [i for i, o in enumerate(self.objects) if o.category in shape.hosts and self._in_room(o, room)]
            if not hosts:
                placement = "wall" if placement == "near" else "corner"
            else:
                host = hosts[int(rng.integers(len(hosts)))]
                hb = self.objects[host].box
                if placement == "on":
                    x = rng.uniform(hb[0], max(hb[0], hb[3] - w))
                    y = rng.uniform(hb[1], max(hb[1], hb[4] - d))
                    top = hb[2] + 0.6 * (hb[5] - hb[2])
                    return (x, y, top, min(x + w, hb[3]), min(y + d, hb[4]), top + h), host
                side = int(rng.integers(4))  # beside the host's W, E, S or N edge
                gap = 0.05
                if side < 2:
                    x = hb[0] - gap - w if side == 0 else hb[3] + gap
                    y = rng.uniform(hb[1] - d / 2, hb[4] - d / 2)
                else:
                    y = hb[1] - gap - d if side == 2 else hb[4] + gap
                    x = rng.uniform(hb[0] - w / 2, hb[3] - w / 2)
                return (x, y, z0, x + w, y + d, z0 + h), None
        if placement == "center":
            cx = (room.x0 + room.x1) / 2 + rng.uniform(-0.5, 0.5)
            cy = (room.y0 + room.y1) / 2 + rng.uniform(-0.5, 0.5)
            if rng.random() < 0.5:
                w, d = d, w
            return (cx - w / 2, cy - d / 2, z0, cx + w / 2, cy + d / 2, z0 + h), None
        side = int(rng.integers(4))  # against the room's W, E, S or N wall
        along = (room.y0, room.y1) if side < 2 else (room.x0, room.x1)
        if along[1] - along[0] < w:
            return None
        if placement == "corner":
            a = along[0] if rng.random() < 0.5 else along[1] - w
        else:
            a = rng.uniform(along[0], along[1] - w)
        if side == 0:
            box = (room.x0, a, z0, room.x0 + d, a + w, z0 + h)
        elif side == 1:
            box = (room.x1 - d, a, z0, room.x1, a + w, z0 + h)
        elif side == 2:
            box = (a, room.y0, z0, a + w, room.y0 + d, z0 + h)
        else:
            box = (a, room.y1 - d, z0, a + w, room.y1, z0 + h)
        return box, None

    def _in_room(self, obj: SceneObject, room: Room) -> bool:
        x, y, _ = obj.center
        return room.x0 <= x < room.x1 and room.y0 <= y < room.y1

    def place(self, category: str, room_index: int, against_prior: bool, tries: int = 24) -> bool:
        """Place one instance; after half the tries, what stands in the middle or a corner tries the walls."""
        shape = SHAPES[category]
        room = self.plan.rooms[room_index]
        for attempt in range(tries):
            late = attempt >= tries // 2 and shape.placement in ("center", "corner")
            candidate = self._candidate(category, room, shape, "wall" if late else shape.placement)
            if candidate is None:
                continue
            box, host = candidate
            box = tuple(round(float(v), 3) for v in box)
            cells = self._fits(room_index, box, host)
            if cells is None:
                continue
            self.blocked[cells[:, 1], cells[:, 0]] = True
            self.objects.append(SceneObject(category, room_index, box, against_prior))
            return True
        return False


def furnish(plan: FloorPlan, rng: np.random.Generator, against_prior_share: float = 0.05) -> list[SceneObject]:
    """Draw and place a house's objects."""
    if not 0.0 <= against_prior_share <= 1.0:
        raise ValueError(f"against_prior_share must lie in [0, 1], got {against_prior_share}")
    wanted: list[tuple[str, int, bool]] = []
    for room_index, room in enumerate(plan.rooms):
        for obj, p in presence_probabilities(room.region).items():
            if rng.random() < p:
                extra = EXTRA_PER_12M2.get(obj, 0.0) * room.area / 12.0
                wanted += [(obj, room_index, False)] * (1 + int(rng.poisson(extra)))
    for i, (obj, _room, _) in enumerate(wanted):
        if rng.random() < against_prior_share:
            odd = [j for j, r in enumerate(plan.rooms) if obj not in presence_probabilities(r.region)]
            if odd:
                wanted[i] = (obj, odd[int(rng.integers(len(odd)))], True)

    def order(item):
        obj = item[0]
        return (_ORDER[SHAPES[obj].placement], 0 if obj in _BIG_FIRST else 1)

    placer = _Placer(plan, rng)
    for obj, room_index, odd in sorted(wanted, key=order):
        placer.place(obj, room_index, odd)
    return placer.objects
