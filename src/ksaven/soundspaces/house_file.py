"""Matterport3D's ``.house`` files: the regions, categories and object boxes of a scene, and which region holds a point.

``scene_datasets/mp3d/{scene}/{scene}.house`` is ASCII (niessner/Matterport ``data_organization.md``; the reader of
its own tools is ``mpview``'s ``ReadAsciiFile``; sound-spaces reads it in ``soundspaces/mp3d_utils.py``
``HouseReader``): a first line ``ASCII 1.x``, an ``H`` header of counts, then one record a line, fields separated by
spaces, in the order L, R, P (portals), S, V, P (panoramas), I, C, O, E. The ones read here::

    R region_index level_index 0 0 label  px py pz  xlo ylo zlo xhi yhi zhi  height  0 0 0 0
    S surface_index region_index 0 label  px py pz  nx ny nz  xlo ylo zlo xhi yhi zhi  0 0 0 0 0
    V vertex_index surface_index label  px py pz  nx ny nz  0 0 0
    C category_index category_mapping_index category_mapping_name mpcat40_index mpcat40_name  0 0 0 0 0
    O object_index region_index category_index  px py pz  a0x a0y a0z  a1x a1y a1z  r0 r1 r2  0 0 0 0 0 0 0 0

A region's extent is a prism: its surfaces' vertex polygons (counter-clockwise) across, its ``height`` up from the
floor; a region without surface vertices is read as its box. An object is the oriented box of centre ``p``, axes
``a0``, ``a1`` and ``a0 x a1``, half-extents ``r``; its category index is a C record's or -1 (unlabelled). The
region label is a letter code (``a`` bathroom, ``b`` bedroom, ...; :data:`REGION_CODES` maps the ones of ksaven's
ontology). Coordinates are the mesh frame, Z up: habitat's ``(x, y, z)`` is ``(X, Z, -Y)`` (so a graph node's
mesh point is ``(x, -z, y)``, as ``HouseReader.find_points_in_bbx`` converts them).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.files import FileFormatError

#: Matterport's region label codes (data_organization.md) that name a region of ksaven's ontology; the others
#: (garage, library, tv, bar, classroom, dining booth, ``-`` no label) have none.
REGION_CODES = {
    "a": "bathroom",
    "b": "bedroom",
    "c": "closet",
    "d": "dining room",
    "e": "entryway/foyer/lobby",
    "f": "familyroom/lounge",
    "h": "hallway",
    "j": "laundryroom/mudroom",
    "k": "kitchen",
    "l": "living room",
    "m": "meetingroom/conferenceroom",
    "n": "lounge",
    "o": "office",
    "p": "porch/terrace/deck",
    "r": "rec/game",
    "s": "stairs",
    "t": "toilet",
    "u": "utilityroom/toolroom",
    "w": "workout/gym/exercise",
    "x": "outdoor",
    "y": "balcony",
    "z": "other room",
    "S": "spa/sauna",
    "Z": "junk",
}
#: Fields a record needs (its letter included), from the layouts above.
_MIN_FIELDS = {"R": 16, "S": 17, "V": 7, "C": 6, "O": 16}
#: Below a region's floor a point still belongs to it by this much (metres): graph nodes sit on the navmesh,
#: which lies a little above or below the scanned floor.
FLOOR_TOLERANCE = 0.5
#: A point outside every region's footprint goes to the nearest one within this distance (metres): nodes in
#: doorways fall between the polygons of the rooms they join.
NEAREST_REGION = 0.5


@dataclasses.dataclass(frozen=True)
class HouseRegion:
    """An R record: ``label`` its code, ``category`` ksaven's region index (-1 if the code names none), ``lo``/``hi``
    its box, ``height``, ``polygons`` its surfaces' vertex loops [V, 2] (x, y)."""

    index: int
    level: int
    label: str
    category: int
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    height: float
    polygons: tuple[np.ndarray, ...] = ()


@dataclasses.dataclass(frozen=True)
class HouseObject:
    """An O record's oriented box: ``centre`` [3], ``axes`` [3, 3] (rows a0, a1, a0 x a1, unit), ``radii`` [3];
    ``mpcat40`` its category's mpcat40 name (``""`` when unlabelled), ``category`` ksaven's object index or -1."""

    index: int
    region: int
    mpcat40: str
    category: int
    centre: np.ndarray
    axes: np.ndarray
    radii: np.ndarray


@dataclasses.dataclass(frozen=True)
class HouseFile:
    """The regions and objects of a ``.house`` file (see the module docstring); :func:`read_house` reads one."""

    path: Path
    regions: tuple[HouseRegion, ...]
    objects: tuple[HouseObject, ...]

    def region_of(self, points: np.ndarray) -> np.ndarray:
        """int64 [P]: the R record (its ``index``) holding each mesh point [P, 3] (floor height), -1 where none does.

        A point is in a region when its footprint (polygons, else box) holds it and it is no more than
        ``FLOOR_TOLERANCE`` below the region's floor nor above its top; of several, the smallest footprint wins;
        a point in none goes to the nearest footprint within ``NEAREST_REGION`` that passes the height test.
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.full(len(points), -1, dtype=np.int64)
        if not self.regions:
            return out
        inside = np.zeros((len(points), len(self.regions)), dtype=bool)
        gap = np.full((len(points), len(self.regions)), np.inf)
        for k, region in enumerate(self.regions):
            level = (points[:, 2] >= region.lo[2] - FLOOR_TOLERANCE) & (points[:, 2] <= region.hi[2])
            for polygon in _footprints(region):
                inside[:, k] |= level & _in_polygon(points[:, :2], polygon)
                gap[level, k] = np.minimum(gap[level, k], _polygon_distance(points[level, :2], polygon))
        area = np.array([sum(abs(_area(p)) for p in _footprints(r)) for r in self.regions])
        ranked = np.where(inside, area[None, :], np.inf)
        held = np.isfinite(ranked).any(axis=1)
        out[held] = ranked[held].argmin(axis=1)
        near = ~held & (gap.min(axis=1) <= NEAREST_REGION)
        out[near] = gap[near].argmin(axis=1)
        record = np.array([r.index for r in self.regions], dtype=np.int64)
        return np.where(out >= 0, record[np.maximum(out, 0)], -1)


def _footprints(region: HouseRegion) -> tuple[np.ndarray, ...]:
    if region.polygons:
        return region.polygons
    (x0, y0, _), (x1, y1, _) = region.lo, region.hi
    return (np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]),)


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """bool [P]: even-odd rule, a ray towards +x from each point."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    px, py = points[:, None, 0], points[:, None, 1]
    straddles = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        cross_x = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1]
        )
    return (straddles & (px < cross_x)).sum(axis=1) % 2 == 1


def _polygon_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """float [P]: distance from each point to the polygon's boundary."""
    a, b = polygon[None], np.roll(polygon, -1, axis=0)[None]
    ab, ap = b - a, points[:, None, :] - a
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=1)


def _numbers(path: Path, number: int, fields: list[str], start: int, stop: int, kind=float) -> list:
    try:
        return [kind(v) for v in fields[start:stop]]
    except ValueError as exc:
        raise FileFormatError(
            f"{path}:{number}: {fields[0]} record {' '.join(fields)!r} has a bad number ({exc})"
        ) from exc


def read_house(path: str | os.PathLike) -> HouseFile:
    """The :class:`HouseFile` at ``path``; a missing file or a malformed record is named with its line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing")
    regions: dict[int, dict] = {}
    surfaces: dict[int, int] = {}  # surface -> region
    vertices: dict[int, list] = {}  # surface -> [(x, y)]
    categories: dict[int, str] = {}
    objects = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0] not in _MIN_FIELDS:
            continue
        if len(fields) < _MIN_FIELDS[fields[0]]:
            raise FileFormatError(
                f"{path}:{number}: {fields[0]} record {line.strip()!r} has {len(fields)} fields, expected at least "
                f"{_MIN_FIELDS[fields[0]]} (niessner/Matterport data_organization.md)"
            )
        kind = fields[0]
        if kind == "R":
            index, level = _numbers(path, number, fields, 1, 3, int)
            box = _numbers(path, number, fields, 9, 16)
            regions[index] = {"level": level, "label": fields[5], "box": box[:6], "height": box[6]}
        elif kind == "S":
            index, region = _numbers(path, number, fields, 1, 3, int)
            surfaces[index] = region
        elif kind == "V":
            surface = _numbers(path, number, fields, 2, 3, int)[0]
            vertices.setdefault(surface, []).append(_numbers(path, number, fields, 4, 6))
        elif kind == "C":
            categories[_numbers(path, number, fields, 1, 2, int)[0]] = fields[5]
        else:
            objects.append((number, _numbers(path, number, fields, 1, 4, int), _numbers(path, number, fields, 4, 16)))
    polygons: dict[int, list] = {}
    for surface, loop in vertices.items():
        if surface in surfaces and len(loop) >= 3:
            polygons.setdefault(surfaces[surface], []).append(np.array(loop, dtype=np.float64))
    house_regions = tuple(
        HouseRegion(
            index=index,
            level=r["level"],
            label=r["label"],
            category=ontology.REGION_INDEX.get(REGION_CODES.get(r["label"], ""), -1),
            lo=tuple(r["box"][:3]),
            hi=tuple(r["box"][3:]),
            height=r["height"],
            polygons=tuple(polygons.get(index, ())),
        )
        for index, r in sorted(regions.items())
    )
    return HouseFile(path, house_regions, tuple(_object(path, categories, *o) for o in objects))


def _object(path: Path, categories: dict[int, str], number: int, ints: list[int], floats: list[float]) -> HouseObject:
    index, region, category = ints
    if category != -1 and category not in categories:
        raise FileFormatError(f"{path}:{number}: object {index} has category {category}, which no C record defines")
    name = categories.get(category, "")
    a0, a1 = np.array(floats[3:6]), np.array(floats[6:9])
    a2 = np.cross(a0, a1)
    if np.linalg.norm(a0) == 0 or np.linalg.norm(a2) == 0:
        raise FileFormatError(f"{path}:{number}: object {index}'s box axes {a0.tolist()}, {a1.tolist()} span no box")
    axes = np.stack([a0 / np.linalg.norm(a0), a1 / np.linalg.norm(a1), a2 / np.linalg.norm(a2)])
    return HouseObject(
        index=index,
        region=region,
        mpcat40=name,
        category=ontology.OBJECT_INDEX.get(name, -1),
        centre=np.array(floats[:3]),
        axes=axes,
        radii=np.abs(np.array(floats[9:12])),
    )
