"""Success house by house: how many episodes each house of a split holds, and each agent's SR in it.

A split's interval is a bootstrap over its episodes, which holds its houses fixed: a split of few houses (a
small world's unseen splits have two or four) measures those houses, and how much houses differ is not in the
interval. The per-house table shows how much of a split's figure one house makes.

Examples:
    >>> from types import SimpleNamespace as R
    >>> results = [R(scene_id="house_004", success=1.0), R(scene_id="house_009", success=0.0),
    ...            R(scene_id="house_004", success=0.0)]
    >>> summarize_houses(results)
    {'house_004': {'n': 2, 'success': 50.0}, 'house_009': {'n': 1, 'success': 0.0}}
"""

from __future__ import annotations

from ksaven import keys
from ksaven.evaluate.tables import _pooled, _splits

HOUSES_NOTE = (
    "Success house by house: SR (%) of each agent in each house of a split, and the episodes the house holds "
    "(a row of several runs pools their episodes). A split's interval resamples its episodes, not its houses: "
    "with few houses it measures those houses."
)


def summarize_houses(results) -> dict[str, dict]:
    """``{scene_id: {"n": episodes, "success": SR in percent}}`` of one agent on one split, houses in name
    order; ``results`` is a list of results or of per-run lists, pooled (as
    :func:`ksaven.evaluate.failures.summarize_failures` pools them)."""
    pooled = _pooled(results)
    if not pooled:
        raise ValueError("summarize_houses: no episode results to summarise")
    counts: dict[str, list[float]] = {}
    for r in pooled:
        counts.setdefault(r.scene_id, []).append(float(r.success))
    return {h: {"n": len(v), keys.SUCCESS: 100.0 * sum(v) / len(v)} for h, v in sorted(counts.items())}


def format_houses(houses: dict[str, dict[str, dict]]) -> str:
    """``{agent: {split: summarize_houses(...)}}`` as markdown: a table per split, a row per house, an SR column
    per agent (``-`` where an agent has no episode in the house); the episode count is the first agent's."""
    blocks = []
    agents = list(houses)
    for split in _splits(houses):
        present = [a for a in agents if split in houses[a]]
        names = sorted({h for a in present for h in houses[a][split]})
        lines = [
            f"### {split}",
            "",
            "| House | Episodes | " + " | ".join(f"{a} SR" for a in present) + " |",
            "|---|---:|" + "---:|" * len(present),
        ]
        for house in names:
            n = next(houses[a][split][house]["n"] for a in present if house in houses[a][split])
            cells = [
                f"{houses[a][split][house][keys.SUCCESS]:.1f}" if house in houses[a][split] else "-" for a in present
            ]
            lines.append(f"| {house} | {n} | " + " | ".join(cells) + " |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)
