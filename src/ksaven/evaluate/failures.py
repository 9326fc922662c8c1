"""Where episodes fail: one failure category per episode, their shares per split, and their table.

Each episode falls in exactly one category, the first of these that holds (the order is the precedence):

1. ``success``: the episode succeeded (Stop on a viewpoint of the goal);
2. ``reached_no_stop``: the agent stood on a goal viewpoint (geodesic distance 0) at some step, the start
   included, but the episode did not succeed (it walked off, then stopped elsewhere or ran out of steps);
3. ``never_near``: it never came within :data:`NEAR` metres (geodesic, to the nearest viewpoint) of the goal;
4. ``stopped_elsewhere``: it came within ``NEAR`` but never onto a viewpoint, and ended by calling Stop;
5. ``out_of_steps``: it came within ``NEAR`` but never onto a viewpoint, and was truncated after the maximum
   number of actions (500) without calling Stop.

Together they are exhaustive and mutually exclusive: 2 catches every failure that reached a viewpoint, 3 every
other one that stayed far, and 4 and 5 split the rest by how the episode ended. A result that lacks what its
category needs (one written before these fields were recorded, read without its world) is :data:`UNKNOWN`.

The shares are also split by whether the goal still sounded when the episode ended: ``"sound on"`` and
``"sound ended"``, the latter as SWS counts it (the observation the last action was chosen on was silent,
:func:`ksaven.metrics.sound_ended`).

Examples:
    >>> classify_failure(success=0.0, min_distance_to_goal=2.0, reached_goal=False, stopped=True)
    'stopped_elsewhere'
    >>> classify_failure(success=0.0, min_distance_to_goal=0.0, reached_goal=True, stopped=None)
    'reached_no_stop'
"""

from __future__ import annotations

import numpy as np

from ksaven import keys, metrics
from ksaven.evaluate.tables import _pooled, _seeds, _splits

NEAR = 3.0  # metres; under the 4 m every episode starts beyond (MIN_GEODESIC): near is progress, not a close start

SUCCESS = keys.SUCCESS  # the category is named as the metric, and only keys.py may spell that string
REACHED_NO_STOP = "reached_no_stop"
NEVER_NEAR = "never_near"
STOPPED_ELSEWHERE = "stopped_elsewhere"
OUT_OF_STEPS = "out_of_steps"
UNKNOWN = "unknown"
CATEGORIES = (SUCCESS, NEVER_NEAR, REACHED_NO_STOP, STOPPED_ELSEWHERE, OUT_OF_STEPS)  # column order; precedence: above

ALL, SOUND_ON, SOUND_ENDED = "all", "sound on", "sound ended"
GROUPS = (ALL, SOUND_ON, SOUND_ENDED)


def classify_failure(
    success: float,
    min_distance_to_goal: float | None,
    reached_goal: bool | None,
    stopped: bool | None,
    near: float = NEAR,
) -> str:
    """The category of one episode (see the module docstring for the precedence), or ``"unknown"`` when a field
    the decision needs is None (``success`` alone decides a success; a failure that reached a viewpoint needs
    nothing else; ``never_near`` needs the minimum distance; the last two need ``stopped`` too)."""
    if success > 0:
        return SUCCESS
    if reached_goal is None:
        return UNKNOWN
    if reached_goal:
        return REACHED_NO_STOP
    if min_distance_to_goal is None:
        return UNKNOWN
    if min_distance_to_goal > near:
        return NEVER_NEAR
    if stopped is None:
        return UNKNOWN
    return STOPPED_ELSEWHERE if stopped else OUT_OF_STEPS


def path_progress(path, goal_distance: np.ndarray, is_viewpoint: np.ndarray) -> tuple[float, bool]:
    """(minimum geodesic distance to the goal's nearest viewpoint along ``path``, whether a node of it is a
    viewpoint) for ``path`` (node ids [T + 1], the start first), ``goal_distance`` (float [num_nodes], metres)
    and ``is_viewpoint`` (bool [num_nodes])."""
    nodes = np.asarray(path, dtype=np.int64)
    if nodes.size == 0:
        raise ValueError("an empty path: a result's path holds at least its start node")
    return float(np.min(goal_distance[nodes])), bool(np.any(is_viewpoint[nodes]))


def sound_ended(result) -> bool:
    """Whether the goal had stopped sounding when ``result``'s episode ended (as SWS counts it)."""
    return bool(metrics.sound_ended(result.num_actions, result.sound_duration))


def _shares(categories: list[str]) -> dict:
    """``{"n": count, category: percent, ...}`` (every category and ``"unknown"``; percents None when empty)."""
    n = len(categories)
    out: dict = {"n": n}
    for c in (*CATEGORIES, UNKNOWN):
        out[c] = 100.0 * sum(x == c for x in categories) / n if n else None
    return out


def summarize_failures(results) -> dict:
    """The failure shares of one agent on one split: ``{"all": shares, "sound on": shares, "sound ended":
    shares}``, each ``{"n": episodes, "success": percent, ..., "unknown": percent}`` (percents of that group's
    episodes, so each group sums to 100; None for a group with no episode), and ``"runs"``.

    ``results`` is a list of results or a list of per-run lists (agent seeds, training runs); runs are pooled,
    which with runs of the same episodes, as :func:`ksaven.evaluate.recipe.evaluate_agents` gives, is the mean
    over runs of each run's share (and, unlike that mean, defined for a sound group some run has no episode of).
    """
    runs = _seeds(results)
    pooled = _pooled(runs)
    if not pooled:
        raise ValueError("summarize_failures: no episode results to summarise")
    ended = [sound_ended(r) for r in pooled]
    out: dict = {
        ALL: _shares([r.failure for r in pooled]),
        SOUND_ON: _shares([r.failure for r, e in zip(pooled, ended) if not e]),
        SOUND_ENDED: _shares([r.failure for r, e in zip(pooled, ended) if e]),
    }
    out["runs"] = len(runs)
    return out


def _columns(failures: dict[str, dict[str, dict]]) -> tuple[str, ...]:
    """The categories shown: all of them, and ``unknown`` only where some episode is."""
    unknown = any((s[g].get(UNKNOWN) or 0) > 0 for row in failures.values() for s in row.values() for g in GROUPS)
    return (*CATEGORIES, UNKNOWN) if unknown else CATEGORIES


def _percent(value) -> str:
    return "-" if value is None else f"{value:.1f}"


FAILURES_NOTE = (
    f"Where episodes fail: the share (%) of a group's episodes in each category, first that holds: success; "
    f"reached_no_stop (stood on a goal viewpoint, did not succeed); never_near (never within {NEAR:g} m, geodesic, "
    f"of the nearest viewpoint); stopped_elsewhere (came within {NEAR:g} m, called Stop off the goal); "
    f"out_of_steps (came within {NEAR:g} m, ran out of steps). 'sound on' / 'sound ended': the episodes whose "
    f"last action was chosen while the goal still sounded / after it had stopped (as SWS counts); n: episodes in "
    f"the group."
)


def format_failures(failures: dict[str, dict[str, dict]], compact: bool = False) -> str:
    """``{agent: {split: summarize_failures(...)}}`` as a markdown table.

    The full table has a row per agent, split and group (all, sound on, sound ended) with its episode count; the
    ``compact`` one, for the console, a row per agent and split whose cells read ``all (sound on/sound ended)``.
    """
    columns = _columns(failures)
    splits = _splits(failures)
    if compact:
        lines = ["| Method | Split | " + " | ".join(columns) + " |", "|---|---|" + "---:|" * len(columns)]
        for agent, by_split in failures.items():
            for split in (s for s in splits if s in by_split):
                groups = by_split[split]
                cells = [
                    f"{_percent(groups[ALL][c])} ({_percent(groups[SOUND_ON][c])}/{_percent(groups[SOUND_ENDED][c])})"
                    for c in columns
                ]
                lines.append(f"| {agent} | {split} | " + " | ".join(cells) + " |")
        return "\n".join(lines)
    lines = [
        "| Method | Split | Episodes | n | " + " | ".join(columns) + " |",
        "|---|---|---|---:|" + "---:|" * len(columns),
    ]
    for agent, by_split in failures.items():
        for split in (s for s in splits if s in by_split):
            for group in GROUPS:
                shares = by_split[split][group]
                cells = [str(shares["n"])] + [_percent(shares[c]) for c in columns]
                lines.append(f"| {agent} | {split} | {group} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
