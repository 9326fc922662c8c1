"""The knowledge graph as ConceptNet-style ``(head, relation, tail, weight)`` triples, in CSV or JSONL.

* ``LocatedNear``: object-object and region-region edges (each undirected edge once).
* ``AtLocation``: object-region edges, the object as head.
* ``UsedFor``: an object found only in regions whose names state an activity is used for those
  activities (``workout/gym/exercise`` -> ``object:gym_equipment UsedFor activity:workout``, ``exercise``),
  as in the paper's appendix. UsedFor tails are ``activity:<name>``; they annotate, they are not vertices,
  so importing a file rebuilds exactly the graph that was exported.

Heads and tails of graph edges are namespaced vertex ids (``object:toilet``, ``region:toilet``).

Examples:
    >>> from ksaven.kg import KnowledgeGraph
    >>> from ksaven.kg.triples import graph_triples
    >>> [t for t in graph_triples(KnowledgeGraph.from_tables()) if t.relation == "UsedFor"]
    [Triple(head='object:gym_equipment', relation='UsedFor', tail='activity:workout', weight=1.0), Triple(head='object:gym_equipment', relation='UsedFor', tail='activity:exercise', weight=1.0)]
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
from pathlib import Path

from ksaven import ontology
from ksaven.kg.graph import AT_LOCATION, LOCATED_NEAR, USED_FOR, KnowledgeGraph, relation_of

ACTIVITY_NAMESPACE = "activity"
#: Regions whose names state what people do there, and those activities.
REGION_ACTIVITIES: dict[str, tuple[str, ...]] = {
    "workout/gym/exercise": ("workout", "exercise"),
    "dining room": ("dining",),
    "meetingroom/conferenceroom": ("meeting", "conference"),
    "laundryroom/mudroom": ("laundry",),
    "rec/game": ("recreation", "game"),
}
FIELDS = ("head", "relation", "tail", "weight")


@dataclasses.dataclass(frozen=True)
class Triple:
    head: str
    relation: str
    tail: str
    weight: float = 1.0


def graph_triples(graph: KnowledgeGraph, used_for: bool = True) -> list[Triple]:
    """The graph's edges as triples (plus the UsedFor annotations when ``used_for``)."""
    out = []
    for u, v, w in graph.edges():
        relation = relation_of(u, v)
        if relation == AT_LOCATION and u.startswith(ontology.REGION_NAMESPACE + ":"):
            u, v = v, u
        out.append(Triple(u, relation, v, w))
    if used_for:
        for obj in ontology.OBJECTS:
            vertex = ontology.object_id(obj)
            if vertex not in graph.vertices:
                continue
            regions = [ontology.parse_id(r)[1] for r in graph.neighbors(vertex) if r.startswith("region:")]
            if regions and all(r in REGION_ACTIVITIES for r in regions):
                out += [
                    Triple(vertex, USED_FOR, f"{ACTIVITY_NAMESPACE}:{a}") for r in regions for a in REGION_ACTIVITIES[r]
                ]
    return out


def _check(triple: Triple, where: str) -> Triple:
    if triple.relation == USED_FOR:
        ontology.parse_id(triple.head)
        if not triple.tail.startswith(ACTIVITY_NAMESPACE + ":"):
            raise ValueError(f"{where}: a UsedFor tail must be 'activity:<name>', got {triple.tail!r}")
        return triple
    if triple.relation not in (LOCATED_NEAR, AT_LOCATION):
        raise ValueError(f"{where}: unknown relation {triple.relation!r}; expected LocatedNear, AtLocation or UsedFor")
    expected = relation_of(triple.head, triple.tail)
    if expected != triple.relation:
        raise ValueError(
            f"{where}: {triple.head} and {triple.tail} can only be joined by {expected}, not {triple.relation}"
        )
    if not triple.weight > 0:
        raise ValueError(f"{where}: weight must be positive, got {triple.weight}")
    return triple


def graph_from_triples(triples, vertices=ontology.VERTEX_IDS) -> KnowledgeGraph:
    """The graph whose edges the (non-UsedFor) triples list."""
    return KnowledgeGraph.from_edges(
        [(t.head, t.tail, t.weight) for t in triples if t.relation != USED_FOR], vertices=vertices
    )


def write_triples(triples, path: str | os.PathLike) -> Path:
    """Write triples as ``.csv`` (columns head, relation, tail, weight) or ``.jsonl``, by the file's suffix."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(FIELDS)
            writer.writerows([t.head, t.relation, t.tail, repr(t.weight)] for t in triples)
    elif path.suffix == ".jsonl":
        with path.open("w") as f:
            f.writelines(json.dumps(dataclasses.asdict(t)) + "\n" for t in triples)
    else:
        raise ValueError(f"cannot tell the format of {path}: use a .csv or .jsonl suffix")
    return path


def read_triples(path: str | os.PathLike) -> list[Triple]:
    """Read triples written by :func:`write_triples` (or by hand), checking each one."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"triples file {path} does not exist")
    out = []
    if path.suffix == ".csv":
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            if tuple(reader.fieldnames or ()) != FIELDS:
                raise ValueError(f"{path} has columns {reader.fieldnames}; expected {list(FIELDS)}")
            for n, row in enumerate(reader, start=2):
                out.append(
                    _check(Triple(row["head"], row["relation"], row["tail"], float(row["weight"])), f"{path}:{n}")
                )
    elif path.suffix == ".jsonl":
        with path.open() as f:
            for n, line in enumerate(f, start=1):
                if line.strip():
                    try:
                        out.append(_check(Triple(**json.loads(line)), f"{path}:{n}"))
                    except (json.JSONDecodeError, TypeError) as exc:
                        raise ValueError(f"{path}:{n} is not a triple ({exc})") from exc
    else:
        raise ValueError(f"cannot tell the format of {path}: use a .csv or .jsonl suffix")
    return out


PAPER = "paper"


def load_graph(source: str | os.PathLike = PAPER) -> KnowledgeGraph:
    """The graph an agent uses: ``"paper"`` (the appendix's tables) or a triples file (``.csv`` / ``.jsonl``,
    as ``ksaven kg build`` and ``ksaven kg export`` write, or a user's).

    Examples:
        >>> load_graph("paper").num_edges == KnowledgeGraph.from_tables().num_edges
        True
    """
    if str(source) == PAPER:
        return KnowledgeGraph.from_tables()
    path = Path(source)
    if not path.exists():
        raise FileNotFoundError(
            f"knowledge_graph={source}: no such file; give a triples file (.csv or .jsonl, "
            f"from `ksaven kg build` or `ksaven kg export`) or '{PAPER}' for the paper's tables"
        )
    if path.suffix not in (".csv", ".jsonl"):
        raise ValueError(f"knowledge_graph={source}: expected a .csv or .jsonl triples file, or '{PAPER}'")
    return graph_from_triples(read_triples(path))
