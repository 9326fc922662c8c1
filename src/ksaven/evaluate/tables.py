"""Summaries of episode results and tables in the paper's layout.

Rows are agents, column groups are splits, and each group holds SR, SPL, SNA (percent), DTG (metres)
and SWS (percent), as in the paper's Table 1, each with its 95% bootstrap interval over episodes when the
summaries carry one. Tables are written as markdown, CSV or LaTeX.

:func:`summarize` summarises one run; :func:`summarize_seeds` several seeds of one agent (the mean over seeds,
with a two-level bootstrap interval, see :mod:`ksaven.evaluate.stats`); :func:`compare` gives the paired
difference of two agents on the same episodes. All three give the dict :func:`format_table` reads.
Where episodes fail (shares of failure categories, and their table) is :mod:`ksaven.evaluate.failures`.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from ksaven import keys, ontology
from ksaven.evaluate.stats import mean_interval, mean_interval_over_seeds, paired_difference_over_seeds

COLUMNS = ("SR", "SPL", "SNA", "DTG", "SWS")
_PERCENT = {"SR": keys.SUCCESS, "SPL": keys.SPL, "SNA": keys.SNA, "SWS": keys.SWS}  # EpisodeResult fields


def summarize(results, intervals: bool = False) -> dict[str, float]:
    """Means over episodes: SR, SPL, SNA, SWS in percent, DTG in metres, and the episode count ``n``; with
    ``intervals``, each column's 95% bootstrap interval too (``"SR low"``, ``"SR high"``, ...)."""
    if not results:
        raise ValueError("no episode results to summarise")
    values = _columns(results)
    out = {c: float(values[c].mean()) for c in COLUMNS}
    out["n"] = len(results)
    if intervals:
        for c in COLUMNS:
            ci = mean_interval(values[c])
            out[f"{c} low"], out[f"{c} high"] = ci.low, ci.high
    return out


def _columns(results) -> dict[str, np.ndarray]:
    """Per-episode values of each column: percent for SR, SPL, SNA, SWS, metres for DTG."""
    values = {
        name: 100.0 * np.array([getattr(r, attr) for r in results], dtype=float) for name, attr in _PERCENT.items()
    }
    values["DTG"] = np.array([r.distance_to_goal for r in results], dtype=float)
    return values


def _episode_key(r) -> tuple[str, int]:
    return r.split, r.episode_id


def _content(r) -> tuple[str, str]:
    return r.scene_id, r.object_category


def _describe(keys: list[tuple[str, int]], limit: int = 5) -> str:
    shown = ", ".join(f"{split} {episode}" for split, episode in sorted(keys)[:limit])
    return shown + (f", ... ({len(keys)} in all)" if len(keys) > limit else "")


def _aligned(runs: list, names: list[str], what: str) -> list[list] | None:
    """``runs`` (lists of results) reordered to the episode order of the first, when they all hold the same
    episodes (by split and episode id, each once, of the same scene and object); else None, or with ``what``
    a ValueError naming the first mismatch."""
    first = {}
    for k, run in enumerate(runs):
        by_key = {_episode_key(r): r for r in run}
        if len(by_key) != len(run):
            twice = [key for key in by_key if sum(_episode_key(r) == key for r in run) > 1]
            raise ValueError(f"{names[k]} holds episode{'s' * (len(twice) > 1)} {_describe(twice)} more than once")
        if k == 0:
            first = by_key
            continue
        only_first, only_here = sorted(set(first) - set(by_key)), sorted(set(by_key) - set(first))
        changed = [key for key in set(first) & set(by_key) if _content(first[key]) != _content(by_key[key])]
        if not (only_first or only_here or changed):
            continue
        if what is None:
            return None
        problems = []
        if only_first:
            problems.append(f"{len(only_first)} only in {names[0]} ({_describe(only_first)})")
        if only_here:
            problems.append(f"{len(only_here)} only in {names[k]} ({_describe(only_here)})")
        if changed:
            key = min(changed)
            a, b = first[key], by_key[key]
            problems.append(
                f"{len(changed)} with the same id but another episode (episode {key[0]} {key[1]} is "
                f"{a.scene_id} {a.object_category} in {names[0]}, {b.scene_id} {b.object_category} in "
                f"{names[k]})"
            )
        raise ValueError(
            f"{what}: {names[0]} and {names[k]} ran different episodes: {'; '.join(problems)}; "
            f"evaluate both on the same episode set"
        )
    order = [_episode_key(r) for r in runs[0]]
    indexed = [{_episode_key(r): r for r in run} for run in runs]
    return [[by_key[key] for key in order] for by_key in indexed]


def _seeds(results) -> list[list]:
    """A list of results, or a list of per-seed lists, as a list of per-seed lists."""
    results = list(results)
    if results and not isinstance(results[0], list | tuple):  # episodes, not seeds
        return [results]
    return [list(r) for r in results]


def _pooled(results) -> list:
    """A list of results, or a list of per-seed lists, as one list of every run's results."""
    return [r for run in _seeds(results) for r in run]


def summarize_seeds(seeds, *, seed: int = 0) -> dict:
    """Several seeds of one agent (``[results_seed0, results_seed1, ...]``) in one summary.

    Each column is the mean over seeds of the seed's mean over its episodes, with its 95% two-level bootstrap
    interval (``"SR low"``, ``"SR high"``, ...): seeds are resampled, and episodes too, shared by the seeds when
    they all ran the same episodes (matched by split and episode id) and within each seed when they did not (see
    :mod:`ksaven.evaluate.stats` for why both). ``"n"`` counts the episode results of all seeds, ``"seeds"`` the
    seeds, and ``"per seed"`` holds each seed's :func:`summarize` (without intervals). One seed gives the numbers
    of ``summarize(results, intervals=True)``. The resampling is seeded by ``seed``: the same seeds give the same
    summary.
    """
    runs = _seeds(seeds)
    if not runs or not all(runs):
        raise ValueError("summarize_seeds: every seed needs episode results")
    aligned = _aligned(runs, [f"seed {k}" for k in range(len(runs))], None) if len(runs) > 1 else runs
    same = aligned is not None
    columns = [_columns(run) for run in (aligned if same else runs)]
    out = {}
    for c in COLUMNS:
        ci = mean_interval_over_seeds([v[c] for v in columns], same_episodes=same, seed=seed)
        out[c], out[f"{c} low"], out[f"{c} high"] = ci.mean, ci.low, ci.high
    out["n"] = sum(len(run) for run in runs)
    out["seeds"] = len(runs)
    out["per seed"] = [summarize(run) for run in runs]
    return out


def compare(
    results_a, results_b, *, names: tuple[str, str] = ("the first agent", "the second agent"), seed: int = 0
) -> dict:
    """The paired difference ``a - b`` of two agents on the same episodes, per column, with its 95% interval.

    ``results_a`` and ``results_b`` are each a list of results, or a list of per-seed lists; every one must hold
    the same episodes (matched by split and episode id, in any order), else a ValueError names the episodes that
    differ (``names`` label the two sides). Episodes are resampled together for both agents, so what the two
    share (an episode's difficulty) cancels; with several seeds, each agent's seeds are resampled too (see
    :func:`ksaven.evaluate.stats.paired_difference_over_seeds`). Returns the dict :func:`format_table` reads:
    SR, SPL, SNA, SWS differences in percentage points, DTG in metres, and ``"n"``, the paired episodes.
    """
    a, b = _seeds(results_a), _seeds(results_b)
    if not all(a) or not all(b) or not a or not b:
        raise ValueError("compare: both agents need episode results")
    labels = [f"{names[0]}{f' (seed {k})' if len(a) > 1 else ''}" for k in range(len(a))]
    labels += [f"{names[1]}{f' (seed {k})' if len(b) > 1 else ''}" for k in range(len(b))]
    aligned = _aligned(a + b, labels, "compare")
    columns = [_columns(run) for run in aligned]
    out = {}
    for c in COLUMNS:
        ci = paired_difference_over_seeds(
            [v[c] for v in columns[: len(a)]], [v[c] for v in columns[len(a) :]], seed=seed
        )
        out[c], out[f"{c} low"], out[f"{c} high"] = ci.mean, ci.low, ci.high
    out["n"] = len(aligned[0])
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


_LATEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\^{}",
    "δ": r"$\delta$",
}


def latex_escape(text: str) -> str:
    r"""``text`` (a row label) with LaTeX's special characters escaped.

    Examples:
        >>> print(latex_escape("K-SAVEN only-GEN^b + δ_t"))
        K-SAVEN only-GEN\^{}b + $\delta$\_t
    """
    return "".join(_LATEX.get(c, c) for c in text)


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
            body = [
                f"| {agent} | " + " | ".join(cells[b * width : (b + len(block)) * width]) + " |"
                for agent, cells in rows
            ]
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
        lines += [f"{latex_escape(agent)} & " + " & ".join(cells) + r" \\" for agent, cells in rows]
        lines += [r"\bottomrule", r"\end{tabular}"]
        return "\n".join(lines)
    raise ValueError(f"unknown table format {fmt!r}; expected markdown, csv or latex")
