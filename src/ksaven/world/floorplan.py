"""Procedural floor plans: rectangular rooms on a 1 m grid, each a region type, joined by doors.

A plan is laid out the way many homes are: a *public* band (entryway, living room, dining room, kitchen,
and in large houses a family room, office, game room, ...) and a *private* band (bedrooms, bathrooms,
toilets, closets, laundry, stairs, ...) on either side of a hallway. Small houses have no hallway: a
living room with a kitchen, a bedroom and a bathroom. A band is a row of columns; a column may stack a
back room behind its front room (a walk-in closet or en-suite bathroom behind a bedroom, a laundry behind
a kitchen). Bands of different lengths give L-shaped footprints. Porches, balconies and yards attach
outside. The whole plan is then mirrored and/or transposed, so houses face every way.

Doors follow the uses of rooms: private rooms open onto the hallway, the dining room sits between the
living room and the kitchen with wide openings, back rooms open into their front room, outdoor spaces
open from living spaces; a last pass joins any room still unreachable to its most plausible neighbour.

Everything is integer cells: cell ``(x, y)`` spans ``[x, x+1) x [y, y+1)`` metres. The generator is a pure
function of a numpy Generator.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

HALLWAY = "hallway"

#: Public-band rooms besides the living room, dining room and kitchen, with their relative frequencies.
_PUBLIC_EXTRAS = {
    "familyroom/lounge": 0.3,
    "office": 0.2,
    "rec/game": 0.12,
    "lounge": 0.12,
    "meetingroom/conferenceroom": 0.08,
    "other room": 0.1,
    "junk": 0.08,
}

#: Width ranges (cells, inclusive) of each region along its band.
_WIDTHS = {
    "entryway/foyer/lobby": (2, 3),
    "living room": (4, 6),
    "dining room": (3, 4),
    "kitchen": (3, 4),
    "familyroom/lounge": (3, 5),
    "rec/game": (3, 5),
    "lounge": (3, 4),
    "office": (3, 4),
    "meetingroom/conferenceroom": (3, 5),
    "other room": (2, 4),
    "junk": (2, 3),
    "bedroom": (3, 4),
    "bathroom": (2, 3),
    "toilet": (1, 2),
    "closet": (1, 2),
    "laundryroom/mudroom": (2, 3),
    "utilityroom/toolroom": (2, 3),
    "stairs": (2, 2),
    "workout/gym/exercise": (3, 4),
    "spa/sauna": (2, 3),
}

#: Footprint area bounds (cells, before outdoor attachments) by size class.
SIZE_AREAS = {"small": (50, 95), "medium": (85, 170), "large": (160, 285)}
SIZE_WEIGHTS = {"small": 0.45, "medium": 0.40, "large": 0.15}
#: Longest side over shortest side of the footprint's bounding box: homes are compact, not corridors.
MAX_ASPECT = 1.5

#: Probability that a room next to the hallway gets a door onto it (1 where not listed).
_HALL_DOOR_P = {"kitchen": 0.5, "dining room": 0.3, "familyroom/lounge": 0.7, "rec/game": 0.7, "lounge": 0.7}

#: Adjacent pairs that get an opening (2 to 3 cells wide) and the probability of one.
_OPEN_PAIRS = {
    frozenset(("living room", "dining room")): 0.9,
    frozenset(("dining room", "kitchen")): 0.6,
    frozenset(("living room", "kitchen")): 0.6,
    frozenset(("entryway/foyer/lobby", "living room")): 0.7,
    frozenset(("living room", "familyroom/lounge")): 0.5,
    frozenset(("kitchen", "familyroom/lounge")): 0.4,
}
#: Adjacent pairs that get a one-cell door whenever they touch (and no opening was made).
_DOOR_PAIRS = {
    frozenset(p)
    for p in (
        ("living room", "dining room"),
        ("dining room", "kitchen"),
        ("entryway/foyer/lobby", "living room"),
        ("kitchen", "laundryroom/mudroom"),
        ("kitchen", "utilityroom/toolroom"),
        ("bathroom", "spa/sauna"),
        ("living room", "porch/terrace/deck"),
        ("entryway/foyer/lobby", "porch/terrace/deck"),
        ("dining room", "porch/terrace/deck"),
        ("living room", "balcony"),
        ("bedroom", "balcony"),
        ("kitchen", "outdoor"),
        ("living room", "outdoor"),
        ("dining room", "outdoor"),
    )
}
#: When a room is still unreachable, which reachable neighbour it opens onto first (lower is preferred).
_JOIN_RANK = {HALLWAY: 0, "living room": 1, "entryway/foyer/lobby": 2, "bedroom": 3, "kitchen": 4}


@dataclasses.dataclass(frozen=True)
class Room:
    """A rectangular room of cells ``[x0, x1) x [y0, y1)``."""

    region: str
    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def area(self) -> int:
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def shifted(self, dx: int, dy: int) -> Room:
        return dataclasses.replace(self, x0=self.x0 + dx, x1=self.x1 + dx, y0=self.y0 + dy, y1=self.y1 + dy)

    def overlaps(self, other: Room) -> bool:
        return self.x0 < other.x1 and other.x0 < self.x1 and self.y0 < other.y1 and other.y0 < self.y1


@dataclasses.dataclass
class FloorPlan:
    """Rooms, the grid that says which room each cell is in (-1 outside), and doors.

    A door is an open cell boundary ``(ax, ay, bx, by)`` between 4-adjacent cells of two rooms; an
    opening several cells wide is several doors.
    """

    room_map: np.ndarray  # int16 [H, W]
    rooms: list[Room]
    doors: list[tuple[int, int, int, int]]
    size_class: str


# --------------------------------------------------------------------------------------------------
# Programme: which rooms, how wide, in which band
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class _Column:
    front: str
    width: int
    back: str | None = None
    back_depth: int = 0


def _width(rng: np.random.Generator, region: str) -> int:
    lo, hi = _WIDTHS[region]
    return int(rng.integers(lo, hi + 1))


def _maybe(rng: np.random.Generator, p: float) -> bool:
    return bool(rng.random() < p)


def _public_band(rng: np.random.Generator, size: str, depth: int) -> list[_Column]:
    cols = [_Column("living room", _width(rng, "living room") + (size == "large"))]
    if size == "small":
        cols.append(_Column("kitchen", _width(rng, "kitchen") - 1))
    else:
        if _maybe(rng, 0.5 if size == "medium" else 0.8):
            cols.insert(0, _Column("entryway/foyer/lobby", _width(rng, "entryway/foyer/lobby")))
        if _maybe(rng, 0.6 if size == "medium" else 0.9):
            cols.append(_Column("dining room", _width(rng, "dining room")))
        kitchen = _Column("kitchen", _width(rng, "kitchen"))
        if depth >= 5 and _maybe(rng, 0.25 if size == "medium" else 0.4):
            kitchen.back = "laundryroom/mudroom" if _maybe(rng, 0.6) else "utilityroom/toolroom"
            kitchen.back_depth = 2
        cols.append(kitchen)
        n_extra = int(rng.integers(1, 4)) if size == "large" else int(_maybe(rng, 0.4))
        if n_extra:
            names, weights = list(_PUBLIC_EXTRAS), np.array(list(_PUBLIC_EXTRAS.values()))
            for region in rng.choice(names, size=n_extra, replace=False, p=weights / weights.sum()):
                # extras go at either end so that living room, dining room and kitchen stay in a row
                cols.insert(0 if _maybe(rng, 0.5) else len(cols), _Column(str(region), _width(rng, str(region))))
    return cols[::-1] if _maybe(rng, 0.5) else cols


def _private_band(rng: np.random.Generator, size: str, depth: int) -> list[_Column]:
    if size == "small":
        cols = [_Column("bedroom", _width(rng, "bedroom")), _Column("bathroom", _width(rng, "bathroom"))]
        if _maybe(rng, 0.3):
            cols.append(_Column("closet", 1))
        return cols[::-1] if _maybe(rng, 0.5) else cols
    large = size == "large"
    n_bed = int(rng.choice([1, 2, 3], p=[0.3, 0.5, 0.2])) if not large else int(rng.integers(2, 5))
    cols = []
    for _ in range(n_bed):
        bed = _Column("bedroom", _width(rng, "bedroom"))
        if depth >= 4 and _maybe(rng, 0.45):
            bed.back = "closet" if _maybe(rng, 0.6) else "bathroom"
            bed.back_depth = 1 if bed.back == "closet" and depth < 5 else 2
        cols.append(bed)
    optional = {
        "toilet": 0.35 if not large else 0.5,
        "closet": 0.3 if not large else 0.4,
        "laundryroom/mudroom": 0.2 if not large else 0.3,
        "office": 0.25 if not large else 0.3,
        "stairs": 0.15 if not large else 0.4,
        "workout/gym/exercise": 0.05 if not large else 0.3,
        "spa/sauna": 0.03 if not large else 0.25,
        "utilityroom/toolroom": 0.05 if not large else 0.2,
    }
    extras = [_Column("bathroom", _width(rng, "bathroom")) for _ in range(1 if not large else int(rng.integers(1, 3)))]
    extras += [_Column(region, _width(rng, region)) for region, p in optional.items() if _maybe(rng, p)]
    for col in extras:
        cols.insert(int(rng.integers(0, len(cols) + 1)), col)
    return cols


# --------------------------------------------------------------------------------------------------
# Layout: bands of columns around a hallway, then outdoor attachments
# --------------------------------------------------------------------------------------------------


def _lay_band(cols: list[_Column], x0: int, y0: int, depth: int, back_is_high: bool) -> list[tuple[Room, Room | None]]:
    """Place a band's columns left to right from ``x0``; rows ``[y0, y0 + depth)``. Returns (front, back) pairs."""
    out = []
    x = x0
    for col in cols:
        if col.back is None:
            out.append((Room(col.front, x, y0, x + col.width, y0 + depth), None))
        elif back_is_high:
            split = y0 + depth - col.back_depth
            out.append(
                (Room(col.front, x, y0, x + col.width, split), Room(col.back, x, split, x + col.width, y0 + depth))
            )
        else:
            split = y0 + col.back_depth
            out.append(
                (Room(col.front, x, split, x + col.width, y0 + depth), Room(col.back, x, y0, x + col.width, split))
            )
        x += col.width
    return out


def _layout(rng: np.random.Generator, size: str) -> tuple[list[Room], list[tuple[int, int]]]:
    """Rooms of one plan and the (front, back) index pairs of stacked columns."""
    depth_top = int(rng.integers(*{"small": (3, 6), "medium": (4, 7), "large": (5, 8)}[size]))
    depth_bottom = int(rng.integers(*{"small": (3, 5), "medium": (3, 6), "large": (4, 7)}[size]))
    top, bottom = _public_band(rng, size, depth_top), _private_band(rng, size, depth_bottom)
    len_top, len_bottom = sum(c.width for c in top), sum(c.width for c in bottom)
    length = max(len_top, len_bottom)
    hall = 0 if size == "small" else (2 if size == "large" and _maybe(rng, 0.4) else 1)
    # the shorter band sits at either end of the longer one: an L-shaped footprint
    top_x = 0 if _maybe(rng, 0.5) else length - len_top
    bottom_x = 0 if _maybe(rng, 0.5) else length - len_bottom
    placed = _lay_band(bottom, bottom_x, 0, depth_bottom, back_is_high=False)
    placed += _lay_band(top, top_x, depth_bottom + hall, depth_top, back_is_high=True)
    rooms: list[Room] = []
    stacks: list[tuple[int, int]] = []
    if hall:
        rooms.append(Room(HALLWAY, 0, depth_bottom, length, depth_bottom + hall))
    for front, back in placed:
        rooms.append(front)
        if back is not None:
            rooms.append(back)
            stacks.append((len(rooms) - 2, len(rooms) - 1))
    return rooms, stacks


def _attach_outdoor(rng: np.random.Generator, rooms: list[Room], size: str) -> list[Room]:
    """Porches above public rooms, balconies below private ones, a yard at one end, now and then."""
    y_min = min(r.y0 for r in rooms)
    y_max = max(r.y1 for r in rooms)
    attached: list[Room] = []

    def try_add(candidate: Room) -> None:
        if not any(candidate.overlaps(r) for r in rooms + attached):
            attached.append(candidate)

    def over(host_regions: tuple[str, ...], at_top: bool, region: str, depth: int) -> None:
        edge = y_max if at_top else y_min
        hosts = [r for r in rooms if r.region in host_regions and (r.y1 if at_top else r.y0) == edge]
        if not hosts:
            return
        host = hosts[int(rng.integers(len(hosts)))]
        width = min(host.x1 - host.x0, int(rng.integers(2, 5)))
        x0 = host.x0 + int(rng.integers(0, host.x1 - host.x0 - width + 1))
        y0 = y_max if at_top else y_min - depth
        try_add(Room(region, x0, y0, x0 + width, y0 + depth))

    if _maybe(rng, 0.2 if size == "small" else 0.35):
        over(("living room", "entryway/foyer/lobby", "dining room"), True, "porch/terrace/deck", 2)
    if _maybe(rng, 0.2):
        over(("bedroom", "living room"), False, "balcony", int(rng.integers(1, 3)))
    if size != "small" and _maybe(rng, 0.15):  # a yard beyond one end of the house
        x_min, x_max = min(r.x0 for r in rooms), max(r.x1 for r in rooms)
        ends = [r for r in rooms if r.region != HALLWAY and (r.x0 == x_min or r.x1 == x_max)]
        living = [r for r in ends if r.region in ("kitchen", "living room", "dining room")]
        host = (living or ends)[int(rng.integers(len(living or ends)))]
        width = int(rng.integers(2, 4))
        x0 = x_max if host.x1 == x_max else x_min - width
        try_add(Room("outdoor", x0, host.y0, x0 + width, host.y1))
    return rooms + attached


def _transform(rooms: list[Room], rng: np.random.Generator) -> list[Room]:
    """Shift to the origin, then mirror and/or transpose at random."""
    x_min, y_min = min(r.x0 for r in rooms), min(r.y0 for r in rooms)
    rooms = [r.shifted(-x_min, -y_min) for r in rooms]
    width, height = max(r.x1 for r in rooms), max(r.y1 for r in rooms)
    if _maybe(rng, 0.5):
        rooms = [dataclasses.replace(r, x0=width - r.x1, x1=width - r.x0) for r in rooms]
    if _maybe(rng, 0.5):
        rooms = [dataclasses.replace(r, y0=height - r.y1, y1=height - r.y0) for r in rooms]
    if _maybe(rng, 0.5):
        rooms = [Room(r.region, r.y0, r.x0, r.y1, r.x1) for r in rooms]
    return rooms


def _room_map(rooms: list[Room]) -> np.ndarray:
    width, height = max(r.x1 for r in rooms), max(r.y1 for r in rooms)
    room_map = np.full((height, width), -1, dtype=np.int16)
    for i, r in enumerate(rooms):
        room_map[r.y0 : r.y1, r.x0 : r.x1] = i
    return room_map


# --------------------------------------------------------------------------------------------------
# Doors
# --------------------------------------------------------------------------------------------------


def _shared_boundary(a: Room, b: Room) -> list[tuple[int, int, int, int]]:
    """Cell pairs ``(ax, ay, bx, by)`` across the wall that rooms ``a`` and ``b`` share, in order."""
    if a.x1 == b.x0 or b.x1 == a.x0:  # side by side
        ax, bx = (a.x1 - 1, b.x0) if a.x1 == b.x0 else (a.x0, b.x1 - 1)
        return [(ax, y, bx, y) for y in range(max(a.y0, b.y0), min(a.y1, b.y1))]
    if a.y1 == b.y0 or b.y1 == a.y0:  # one above the other
        ay, by = (a.y1 - 1, b.y0) if a.y1 == b.y0 else (a.y0, b.y1 - 1)
        return [(x, ay, x, by) for x in range(max(a.x0, b.x0), min(a.x1, b.x1))]
    return []


def _door_cells(rng: np.random.Generator, boundary: list, width: int) -> list[tuple[int, int, int, int]]:
    """``width`` consecutive pairs of a boundary, away from its ends where it is long enough."""
    width = min(width, len(boundary))
    lo, hi = (1, len(boundary) - 1) if len(boundary) - width >= 2 else (0, len(boundary))
    start = int(rng.integers(lo, hi - width + 1))
    return boundary[start : start + width]


def _place_doors(rng: np.random.Generator, rooms: list[Room], stacks: list[tuple[int, int]]) -> list:
    boundaries = {}
    for i in range(len(rooms)):
        for j in range(i + 1, len(rooms)):
            shared = _shared_boundary(rooms[i], rooms[j])
            if shared:
                boundaries[i, j] = shared
    linked: set[tuple[int, int]] = set()
    doors: list[tuple[int, int, int, int]] = []

    def link(i: int, j: int, width: int = 1) -> None:
        key = (min(i, j), max(i, j))
        if key in linked or key not in boundaries:
            return
        linked.add(key)
        doors.extend(_door_cells(rng, boundaries[key], width))

    stacked = {frozenset(s) for s in stacks}
    for front, back in stacks:
        link(front, back)
    for i, j in boundaries:
        pair = frozenset((rooms[i].region, rooms[j].region))
        if frozenset((i, j)) in stacked:
            continue
        if HALLWAY in pair and len(pair) == 2:
            other = rooms[j if rooms[i].region == HALLWAY else i].region
            if _maybe(rng, _HALL_DOOR_P.get(other, 1.0)):
                link(i, j)
        elif pair in _OPEN_PAIRS and _maybe(rng, _OPEN_PAIRS[pair]):
            link(i, j, width=int(rng.integers(2, 4)))
        elif pair in _DOOR_PAIRS:
            link(i, j)
    _connect_all(rng, rooms, boundaries, linked, link)
    return doors


def _connect_all(rng, rooms: list[Room], boundaries: dict, linked: set, link) -> None:
    """Join every room to the house: unreachable rooms open onto their most plausible reachable neighbour."""
    neighbours: dict[int, list[int]] = {i: [] for i in range(len(rooms))}
    for i, j in boundaries:
        neighbours[i].append(j)
        neighbours[j].append(i)
    root = next((i for i, r in enumerate(rooms) if r.region == HALLWAY), None)
    if root is None:
        root = next(i for i, r in enumerate(rooms) if r.region == "living room")
    while True:
        reached = {root}
        queue = deque([root])
        while queue:
            i = queue.popleft()
            for j in neighbours[i]:
                if j not in reached and (min(i, j), max(i, j)) in linked:
                    reached.add(j)
                    queue.append(j)
        if len(reached) == len(rooms):
            return
        candidates = [
            (_JOIN_RANK.get(rooms[j].region, 5), float(rng.random()), i, j)
            for i in range(len(rooms))
            if i not in reached
            for j in neighbours[i]
            if j in reached
        ]
        if not candidates:
            raise RuntimeError("floor plan has a room that touches no other room")  # impossible by construction
        _, _, i, j = min(candidates)
        link(i, j)


# --------------------------------------------------------------------------------------------------


def generate_floorplan(rng: np.random.Generator, size_class: str | None = None) -> FloorPlan:
    """Draw a floor plan; ``size_class`` is ``small``, ``medium``, ``large`` or None (drawn by SIZE_WEIGHTS)."""
    if size_class is None:
        size_class = str(rng.choice(list(SIZE_WEIGHTS), p=list(SIZE_WEIGHTS.values())))
    if size_class not in SIZE_AREAS:
        raise ValueError(f"unknown size class {size_class!r}; expected one of {tuple(SIZE_AREAS)}")
    lo, hi = SIZE_AREAS[size_class]
    for _ in range(1000):
        rooms, stacks = _layout(rng, size_class)
        width, height = max(r.x1 for r in rooms), max(r.y1 for r in rooms)
        if lo <= sum(r.area for r in rooms) <= hi and max(width, height) <= MAX_ASPECT * min(width, height):
            break
    else:  # pragma: no cover - the programmes above always reach their bounds quickly
        raise RuntimeError(f"could not lay out a {size_class} house within {SIZE_AREAS[size_class]} cells")
    rooms = _transform(_attach_outdoor(rng, rooms, size_class), rng)
    doors = _place_doors(rng, rooms, stacks)
    return FloorPlan(room_map=_room_map(rooms), rooms=rooms, doors=doors, size_class=size_class)
