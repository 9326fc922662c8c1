"""Summaries of episode results and tables in the paper's layout.

Rows are agents, column groups are splits, and each group holds SR, SPL, SNA (percent), DTG (metres)
and SWS (percent), as in the paper's Table 1. Tables are written as markdown, CSV or LaTeX.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from ksaven import keys, ontology

COLUMNS = ("SR", "SPL", "SNA", "DTG", "SWS")
_PERCENT = {"SR": keys.SUCCESS, "SPL": keys.SPL, "SNA": keys.SNA, "SWS": keys.SWS}  # EpisodeResult fields


def summarize(results) -> dict[str, float]:
    """Means over episodes: SR, SPL, SNA, SWS in percent, DTG in metres, and the episode count ``n``."""
    if not results:
        raise ValueError("no episode results to summarise")
    out = {name: 100.0 * float(np.mean([getattr(r, attr) for r in results])) for name, attr in _PERCENT.items()}
    out["DTG"] = float(np.mean([r.distance_to_goal for r in results]))
    out["n"] = len(results)
    return {k: out[k] for k in (*COLUMNS, "n")}


def _splits(table: dict[str, dict[str, dict]]) -> list[str]:
    present = {s for row in table.values() for s in row}
    ordered = [s for s in ontology.TEST_SPLITS if s in present]
    return ordered + sorted(present - set(ordered))


def format_table(table: dict[str, dict[str, dict]], fmt: str = "markdown") -> str:
    """Format ``{agent: {split: summary}}`` as ``markdown``, ``csv`` or ``latex``."""
    splits = _splits(table)
    rows = []
    for agent, by_split in table.items():
        cells = []
        for split in splits:
            s = by_split.get(split)
            cells += ["" if s is None else f"{s[c]:.1f}" if c != "DTG" else f"{s[c]:.2f}" for c in COLUMNS]
        rows.append((agent, cells))
    if fmt == "markdown":  # the paper's layout: blocks of two splits, one above the other
        blocks = []
        width = len(COLUMNS)
        for b in range(0, len(splits), 2):
            block = splits[b : b + 2]
            header = "| Method | " + " | ".join(f"{s} {c}" for s in block for c in COLUMNS) + " |"
            rule = "|---|" + "---:|" * (len(block) * width)
            body = [f"| {agent} | " + " | ".join(cells[b * width : (b + len(block)) * width]) + " |" for agent, cells in rows]
            blocks.append("\n".join([header, rule, *body]))
        return "\n\n".join(blocks)
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["method"] + [f"{s} {c}" for s in splits for c in COLUMNS])
        for agent, cells in rows:
            writer.writerow([agent] + cells)
        return buf.getvalue()
    if fmt == "latex":
        spec = "l" + "|rrrrr" * len(splits)
        groups = " & ".join(rf"\multicolumn{{5}}{{c}}{{{s}}}" for s in splits)
        lines = [
            rf"\begin{{tabular}}{{{spec}}}",
            r"\toprule",
            rf" & {groups} \\",
            r"Method & " + " & ".join(COLUMNS * len(splits)) + r" \\",
            r"\midrule",
        ]
        lines += [f"{agent} & " + " & ".join(cells) + r" \\" for agent, cells in rows]
        lines += [r"\bottomrule", r"\end{tabular}"]
        return "\n".join(lines)
    raise ValueError(f"unknown table format {fmt!r}; expected markdown, csv or latex")
