"""The paper's knowledge-graph construction, from region-object co-occurrence counts.

Counts ``C[r, o]`` say how often object ``o`` occurs in rooms of region ``r`` (by default, in how many
rooms; or how many instances). With ``f[r, o] = C[r, o] / max_o' C[r, o']``, the frequency of ``o``
relative to the region's most frequent object:

1. **Objects.** ``o`` and ``o'`` are joined when both reach a threshold ``τ`` in the same region; ``τ``
   is the largest value that still joins every counted object to at least one other. The objects that
   reach ``τ`` in ``r`` (when at least two do) are the region's *joined objects* ``J_r``.
2. **Objects and regions.** ``o`` joins ``r`` when ``r`` holds objects ``o`` is joined to there:
   ``o ∈ J_r``.
3. **Regions.** Region ``a`` holds the share ``s(a → b) = |J_a ∩ J_b| / |J_a|`` of its joined objects
   in ``b``; ``a`` is joined to the regions with the largest share — the largest threshold that still
   joins ``a`` to at least one other. This per-region maximum is what reproduces the paper's
   region-region table exactly from its own region rows (92 directed pairs, 80 of them one way); the
   graph is the symmetrised union.

Vertices the counts never mention take no part in the maximality rules and are reported. Edge weights
are the frequencies: ``min(f[r, o], f[r, o'])`` at its best region for an object pair, ``f[r, o]`` for an
object and a region, ``s`` for two regions.

Counts come from ksaven houses (:func:`counts_from_houses`) or from a CSV of annotations, one row per
object instance (:func:`counts_from_csv`; columns ``scene_id, region_id, region, object``), so the same
code serves real scans such as Matterport3D's region and object labels.

Examples:
    >>> from ksaven.kg.builder import build_graph, counts_from_houses
    >>> from ksaven.world import World
    >>> houses = World(num_houses=8, cache_dir=None).build(progress=False)
    >>> built = build_graph(counts_from_houses(houses))
    >>> built.graph.num_vertices, 0 < built.object_threshold <= 1
    (45, True)
"""

from __future__ import annotations

import csv
import dataclasses
import os
from collections import Counter
from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.kg.graph import AT_LOCATION, KnowledgeGraph, edge_precision_recall, relation_of

UNITS = ("rooms", "instances")
CSV_COLUMNS = ("scene_id", "region_id", "region", "object")


@dataclasses.dataclass
class CooccurrenceCounts:
    """``counts`` int64 [24, 21]: rooms of each region (``ontology.REGIONS`` order) holding each object
    (``ontology.OBJECTS`` order), or instances with ``unit="instances"``; ``rooms`` int64 [24]."""

    counts: np.ndarray
    rooms: np.ndarray
    unit: str = "rooms"
    source: str = ""
    skipped: dict[str, int] = dataclasses.field(default_factory=dict)  # names not in the ontology, by count


def _check_unit(unit: str) -> str:
    if unit not in UNITS:
        raise ValueError(f"unknown count unit {unit!r}; expected one of {UNITS}")
    return unit


def _tally(rows, unit: str, source: str, skipped: Counter | None = None) -> CooccurrenceCounts:
    """Counts from ``(room key, region, object or None)`` rows."""
    counts = np.zeros((ontology.NUM_REGIONS, ontology.NUM_OBJECTS), dtype=np.int64)
    rooms: dict = {}
    seen: set = set()
    for room, region, obj in rows:
        r = ontology.REGION_INDEX[region]
        rooms[room] = r
        if obj is None:
            continue
        o = ontology.OBJECT_INDEX[obj]
        if unit == "instances" or (room, o) not in seen:
            counts[r, o] += 1
        seen.add((room, o))
    per_region = np.bincount(list(rooms.values()), minlength=ontology.NUM_REGIONS).astype(np.int64)
    return CooccurrenceCounts(counts, per_region, unit, source, dict(skipped or {}))


def counts_from_houses(houses, unit: str = "rooms") -> CooccurrenceCounts:
    """Co-occurrence counts of the objects in ``houses`` (``HouseWorld`` s)."""
    _check_unit(unit)
    rows = []
    for house in houses:
        rows += [((house.house_id, i), room.region, None) for i, room in enumerate(house.rooms)]
        rows += [((house.house_id, o.room), house.rooms[o.room].region, o.category) for o in house.objects]
    return _tally(rows, unit, source=f"{len(houses)} ksaven houses")


def write_annotations_csv(houses, path: str | os.PathLike) -> Path:
    """Write ``houses``' objects as an annotation CSV (one row per instance), the format of :func:`counts_from_csv`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for house in houses:
            for o in house.objects:
                writer.writerow([house.house_id, o.room, house.rooms[o.room].region, o.category])
    return path


def counts_from_csv(path: str | os.PathLike, unit: str = "rooms") -> CooccurrenceCounts:
    """Co-occurrence counts from an annotation CSV with columns ``scene_id, region_id, region, object``.

    Regions and objects must be spelled as in ``ksaven.ontology``; rows naming anything else (a scan's
    other categories: walls, doors, ...) are skipped and tallied in ``skipped``. Rooms with no object of
    the 21 are not seen (a CSV of object rows cannot show them).
    """
    _check_unit(unit)
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"annotation CSV {path} does not exist")
    skipped: Counter = Counter()
    rows = []
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise ValueError(f"{path} lacks the columns {missing}; expected a header with {list(CSV_COLUMNS)}")
        for line in reader:
            region, obj = line["region"].strip(), line["object"].strip()
            bad = [n for n, known in ((region, ontology.REGION_INDEX), (obj, ontology.OBJECT_INDEX)) if n not in known]
            if bad:
                skipped.update(bad)
                continue
            rows.append(((line["scene_id"], line["region_id"]), region, obj))
    return _tally(rows, unit, source=str(path), skipped=skipped)


# --------------------------------------------------------------------------------------------------
# The construction (pure functions on arrays)
# --------------------------------------------------------------------------------------------------


def relative_frequencies(counts: np.ndarray) -> np.ndarray:
    """float64 [R, O]: each row divided by its largest entry (rows of zeros stay zero)."""
    counts = np.asarray(counts, dtype=np.float64)
    top = counts.max(axis=1, keepdims=True)
    return np.divide(counts, top, out=np.zeros_like(counts), where=top > 0)


def object_threshold(freq: np.ndarray) -> float:
    """The largest τ at which every counted object reaches τ in a region where another object does too."""
    counted = freq.max(axis=0) > 0
    if counted.sum() < 2:
        raise ValueError("the counts mention fewer than two objects; nothing can be joined")
    best = []
    for o in np.nonzero(counted)[0]:
        partner = np.delete(freq, o, axis=1).max(axis=1)  # the best other object of each region
        best.append(np.minimum(freq[:, o], partner).max())
    return float(min(best))


def joined_objects(freq: np.ndarray, threshold: float) -> list[np.ndarray]:
    """Per region, the indices of objects reaching ``threshold`` when at least two do, else none."""
    out = []
    for row in freq:
        members = np.nonzero(row >= threshold)[0] if threshold > 0 else np.nonzero(row > 0)[0]
        out.append(members if len(members) >= 2 else np.zeros(0, dtype=np.int64))
    return out


def region_shares(sets: list[np.ndarray]) -> np.ndarray:
    """float64 [R, R]: ``s(a -> b) = |J_a ∩ J_b| / |J_a|`` (0 on the diagonal and for empty J_a)."""
    n = len(sets)
    share = np.zeros((n, n))
    for a in range(n):
        if len(sets[a]):
            for b in range(n):
                if b != a:
                    share[a, b] = len(np.intersect1d(sets[a], sets[b])) / len(sets[a])
    return share


@dataclasses.dataclass
class BuiltGraph:
    """A graph built from counts, with what the construction decided along the way."""

    graph: KnowledgeGraph
    object_threshold: float
    region_thresholds: dict[str, float]
    joined: dict[str, tuple[str, ...]]  # J_r by region name
    unmentioned: tuple[str, ...]  # vertex ids the counts never mention
    unjoined: tuple[str, ...]  # counted vertices left without an edge
    counts: CooccurrenceCounts

    def report(self, reference: KnowledgeGraph | None = None) -> str:
        """A few lines: thresholds, edges by kind, vertices left out, and agreement with ``reference``."""
        kinds = Counter(
            "object-region" if relation_of(u, v) == AT_LOCATION else u.split(":")[0] + "-" + v.split(":")[0]
            for u, v, _ in self.graph.edges()
        )
        lines = [
            f"counts: {self.counts.source} ({self.counts.unit}); {int(self.counts.rooms.sum())} rooms",
            f"object threshold τ = {self.object_threshold:.3f}; region thresholds "
            f"{min(self.region_thresholds.values(), default=0):.2f}-{max(self.region_thresholds.values(), default=0):.2f}",
            f"edges: {self.graph.num_edges} ({', '.join(f'{k} {v}' for k, v in sorted(kinds.items()))})",
            f"never mentioned by the counts: {', '.join(self.unmentioned) or 'none'}",
            f"counted but left unjoined: {', '.join(self.unjoined) or 'none'}",
        ]
        if self.counts.skipped:
            lines.append(f"skipped names: {dict(self.counts.skipped)}")
        if reference is not None:
            p, r = edge_precision_recall(self.graph, reference)
            lines.append(f"against the reference graph: edge precision {p:.3f}, recall {r:.3f}")
        return "\n".join(lines)


def build_graph(counts: CooccurrenceCounts) -> BuiltGraph:
    """Run the construction of the module docstring on ``counts``."""
    c = np.asarray(counts.counts)
    if c.shape != (ontology.NUM_REGIONS, ontology.NUM_OBJECTS):
        raise ValueError(f"counts have shape {c.shape}, expected ({ontology.NUM_REGIONS}, {ontology.NUM_OBJECTS})")
    freq = relative_frequencies(c)
    tau = object_threshold(freq)
    sets = joined_objects(freq, tau)
    o_id = [ontology.object_id(o) for o in ontology.OBJECTS]
    r_id = [ontology.region_id(r) for r in ontology.REGIONS]
    edges: dict[tuple[str, str], float] = {}

    def add(u: str, v: str, w: float) -> None:
        key = (u, v) if u < v else (v, u)
        edges[key] = max(edges.get(key, 0.0), float(w))

    for r, members in enumerate(sets):
        for i in members:
            add(o_id[i], r_id[r], freq[r, i])
            for j in members:
                if i < j:
                    add(o_id[i], o_id[j], min(freq[r, i], freq[r, j]))
    share = region_shares(sets)
    region_thresholds = {}
    for a in range(len(sets)):
        if len(sets[a]) and share[a].max() > 0:
            region_thresholds[ontology.REGIONS[a]] = float(share[a].max())
            for b in np.nonzero(share[a] == share[a].max())[0]:
                add(r_id[a], r_id[b], share[a, b])
    graph = KnowledgeGraph.from_edges([(u, v, w) for (u, v), w in edges.items()])
    mentioned = {o_id[i] for i in np.nonzero(c.sum(axis=0))[0]} | {r_id[r] for r in np.nonzero(c.sum(axis=1))[0]}
    unmentioned = tuple(v for v in ontology.VERTEX_IDS if v not in mentioned)
    unjoined = tuple(v for v in ontology.VERTEX_IDS if v in mentioned and not graph.neighbors(v))
    return BuiltGraph(
        graph=graph,
        object_threshold=tau,
        region_thresholds=region_thresholds,
        joined={ontology.REGIONS[r]: tuple(ontology.OBJECTS[i] for i in s) for r, s in enumerate(sets) if len(s)},
        unmentioned=unmentioned,
        unjoined=unjoined,
        counts=counts,
    )
