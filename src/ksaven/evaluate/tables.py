"""Summaries of episode results and tables in the paper's layout.

Rows are agents, column groups are splits, and each group holds SR, SPL, SNA (percent), DTG (metres)
and SWS (percent), as in the paper's Table 1, each with its 95% bootstrap interval over episodes when the
summaries carry one. Tables are written as markdown, CSV or LaTeX.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from ksaven import keys, ontology
from ksaven.evaluate.stats import mean_interval

COLUMNS = ("SR", "SPL", "SNA", "DTG", "SWS")
_PERCENT = {"SR": keys.SUCCESS, "SPL": keys.SPL, "SNA": keys.SNA, "SWS": keys.SWS}  # EpisodeResult fields


def summarize(results, intervals: bool = False) -> dict[str, float]:
    """Means over episodes: SR, SPL, SNA, SWS in percent, DTG in metres, and the episode count ``n``; with
    ``intervals``, each column's 95% bootstrap interval too (``"SR low"``, ``"SR high"``, ...)."""
    if not results:
        raise ValueError("no episode results to summarise")
    values = {name: 100.0 * np.array([getattr(r, attr) for r in results], dtype=float) for name, attr in _PERCENT.items()}
    values["DTG"] = np.array([r.distance_to_goal for r in results], dtype=float)
    out = {c: float(values[c].mean()) for c in COLUMNS}
    out["n"] = len(results)
    if intervals:
        for c in COLUMNS:
            ci = mean_interval(values[c])
            out[f"{c} low"], out[f"{c} high"] = ci.low, ci.high
    return out


def _number(value: float, column: str) -> str:
    return f"{value:.{2 if column == 'DTG' else 1}f}"


def _cell(s: dict | None, column: str, spread: bool) -> str:
    if s is None:
        return ""
    text = _number(s[column], column)
    if spread and f"{column} low" in s and s[f"{column} low"] != s[f"{column} high"]:  # no spread: the mean alone
        text += f" [{_number(s[f'{column} low'], column)}, {_number(s[f'{column} high'], column)}]"
    return text


def _bound(s: dict | None, column: str, which: str) -> str:
    value = None if s is None else s.get(f"{column} {which}")
    return "" if value is None else _number(value, column)


def _splits(table: dict[str, dict[str, dict]]) -> list[str]:
    present = {s for row in table.values() for s in row}
    ordered = [s for s in ontology.TEST_SPLITS if s in present]
    return ordered + sorted(present - set(ordered))


def format_table(table: dict[str, dict[str, dict]], fmt: str = "markdown") -> str:
    """Format ``{agent: {split: summary}}`` as ``markdown``, ``csv`` or ``latex``. Summaries with intervals
    (``summarize(..., intervals=True)``) show them as ``mean [low, high]``; CSV gives them columns of their own."""
    splits = _splits(table)
    rows = []
    for agent, by_split in table.items():
        cells = []
        for split in splits:
            cells += [_cell(by_split.get(split), c, fmt != "csv") for c in COLUMNS]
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
        spread = any("SR low" in s for row in table.values() for s in row.values())
        bounds = [f"{s} {c} {b}" for s in splits for c in COLUMNS for b in ("low", "high")] if spread else []
        writer.writerow(["method"] + [f"{s} {c}" for s in splits for c in COLUMNS] + bounds)
        for (agent, cells), by_split in zip(rows, table.values()):
            extra = [_bound(by_split.get(s), c, b) for s in splits for c in COLUMNS for b in ("low", "high")]
            writer.writerow([agent] + cells + (extra if spread else []))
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
