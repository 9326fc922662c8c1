"""Figures of training runs and evaluations: learning curves from the logs ``ksaven.train`` writes, and
success by episode difficulty from the evaluator's per-episode results.

``learning_curves([run_dir, ...])`` reads each run's TorchRL CSV logs (``<run>/logs/scalars/<group>/<name>.csv``,
one ``frames,value`` row per update) and draws reward, success (training episodes and the periodic val
evaluation), the location loss and the policy's entropy against frames, one line per run, into a PNG
(matplotlib's Agg backend: no display needed); a stage-2 run starts where its stage-1 checkpoint ended. A
resumed run's rows continue the same files; rows are ordered by frame and a frame logged twice keeps its
last value.

``success_by_distance(table, out)`` bins episodes by their geodesic distance to the goal and draws each
agent's success rate per bin with its 95% bootstrap interval, one panel per split.

``trajectories(table, world, episodes, out, split=..., episode_ids=[...])`` draws chosen episodes on the
house's top-down map, as the paper's trajectory figure: each agent's path in its own colour, the oracle's
dashed (from the oracle's results when the table has them, else planned as the oracle would walk it), the
start, the goal object's viewpoints, and where each agent stood when the sound stopped.
:func:`select_trajectories` gathers what the panels show and :func:`draw_trajectory` draws one.
"""

from __future__ import annotations

import csv
import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.evaluate.evaluator import read_results
from ksaven.evaluate.stats import mean_interval
from ksaven.plots import pyplot, save_figure
from ksaven.world.episodes import MAX_STEPS
from ksaven.world.navigation import STOP, plan_actions, take_actions
from ksaven.world.plotting import draw_path, draw_start, draw_top_down, draw_viewpoints

#: (panel title, [(log group/name, line label)]) of the learning-curve figure.
PANELS = (
    ("reward per step", [("train/reward", "train")]),
    ("success rate", [("train/success", "train episodes"), ("eval/success", "val evaluation")]),
    ("location loss (m²)", [("train/loss_location", "train")]),
    ("policy entropy (nats)", [("train/entropy", "train")]),
)


def read_scalar(run: str | os.PathLike, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(frames, values) of scalar ``name`` (e.g. ``"train/reward"``) in ``run``'s CSV logs; empty if absent."""
    path = Path(run) / "logs" / "scalars" / f"{name}.csv"
    if not path.exists():
        return np.zeros(0), np.zeros(0)
    rows: dict[float, float] = {}
    with path.open() as f:
        for row in csv.reader(f):
            if len(row) >= 2:
                try:
                    rows[float(row[0])] = float(row[1])
                except ValueError:
                    continue  # a header or a line cut short
    frames = np.array(sorted(rows))
    return frames, np.array([rows[x] for x in frames])


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(values) < window:
        return values
    kernel = np.ones(window) / window
    padded = np.concatenate([np.full(window - 1, values[0]), values])
    return np.convolve(padded, kernel, mode="valid")


def start_frames(run: str | os.PathLike) -> int:
    """Frames the run's network had trained on before the run began: for a stage-2 run, the frames of the
    ``stage1_checkpoint`` its ``last.pt`` records, for a stage-1 run those of its ``init_checkpoint`` (stage 0),
    and theirs before them (0 where a file is no longer there); 0 for a run from fresh weights."""
    last = Path(run) / "last.pt"
    if not last.exists():
        return 0
    config = load_checkpoint(last).get("config")
    source = (config.get("stage1_checkpoint") or config.get("init_checkpoint")) if isinstance(config, dict) else None
    if not source or not Path(source).exists():
        return 0
    return int(load_checkpoint(source).get("frames", 0)) + start_frames(Path(source).parent)


def curriculum_phases(run: str | os.PathLike) -> list[tuple[float, float, float]]:
    """``(first, last, cap)`` for each phase of a run's start-distance curriculum, from its logged
    ``train/max_start_distance`` (the frames at the end of a phase's first and last updates; empty if none)."""
    frames, caps = read_scalar(run, "train/max_start_distance")
    phases: list[tuple[float, float, float]] = []
    for frame, cap in zip(frames, caps):
        if phases and phases[-1][2] == cap:
            phases[-1] = (phases[-1][0], float(frame), float(cap))
        else:
            phases.append((float(frame), float(frame), float(cap)))
    return phases


def learning_curves(runs, out: str | os.PathLike, *, labels=None, smooth: int = 5, continued: bool = True) -> Path:
    """Draw the learning curves of ``runs`` (training output folders) into the PNG ``out``; training scalars
    are smoothed over ``smooth`` updates. With ``continued``, a stage-2 run is drawn from its stage-1
    checkpoint's frame count (:func:`start_frames`), so it carries on from its stage 1's curve. The phases of
    a start-distance curriculum (:func:`curriculum_phases`) are shaded and labelled. Returns ``out``."""
    plt = pyplot()

    runs = [Path(r) for r in runs]
    missing = [str(r) for r in runs if not (r / "logs" / "scalars").is_dir()]
    if missing:
        raise FileNotFoundError(
            f"no training logs (logs/scalars/) in {', '.join(missing)}; pass the out_dir of a "
            "recipes/stage1.py or stage2.py run with ppo.logger=csv"
        )
    labels = list(labels) if labels is not None else [r.name for r in runs]
    offsets = [start_frames(r) if continued else 0 for r in runs]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"] * 4
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.2 * len(PANELS), 3.4), constrained_layout=True)
    for ax, (title, series) in zip(axes, PANELS):
        for run, label, color, offset in zip(runs, labels, colors, offsets):
            for (name, kind), style in zip(series, ("-", "o--")):
                frames, values = read_scalar(run, name)
                if len(frames) == 0:
                    continue
                y = values if name.startswith("eval/") else _smooth(values, smooth)
                ax.plot(
                    frames + offset,
                    y,
                    style,
                    color=color,
                    label=f"{label} ({kind})" if len(series) > 1 else label,
                    markersize=3,
                )
        for run, offset in zip(runs, offsets):
            for k, (first, last, cap) in enumerate(curriculum_phases(run)):
                ax.axvspan(first + offset, last + offset, color="0.5", alpha=0.06 + 0.06 * (k % 2), lw=0)
                ax.text(
                    first + offset,
                    0.98,
                    f" starts ≤ {cap:g} m",
                    transform=ax.get_xaxis_transform(),
                    fontsize=6,
                    va="top",
                    color="0.35",
                )
        ax.set_title(title)
        ax.set_xlabel("frames")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    out = Path(out)
    return save_figure(fig, out, dpi=110)


#: Geodesic-distance bin edges (metres) of the success-by-difficulty figure; episodes start over 4 m away.
DISTANCE_BINS = (4.0, 6.0, 8.0, 10.0, 12.0, 15.0, float("inf"))


def success_by_distance(
    table: dict[str, dict[str, list]], out: str | os.PathLike, *, bins: tuple[float, ...] = DISTANCE_BINS
) -> Path:
    """Success rate by the episodes' geodesic distance to the goal, one panel per split and one line per agent,
    with 95% bootstrap intervals, into the PNG ``out``. ``table`` is ``{agent: {split: [EpisodeResult]}}``
    (e.g. read back from ``ksaven evaluate``'s JSONL with :func:`read_evaluation`). Returns ``out``."""
    plt = pyplot()

    present = {s for by_split in table.values() for s in by_split}
    splits = [s for s in ontology.TEST_SPLITS if s in present] + sorted(present - set(ontology.TEST_SPLITS))
    if not splits:
        raise ValueError("no episode results to draw")
    edges = np.asarray(bins, dtype=float)
    labels = [f"{lo:.0f}–{hi:.0f}" if np.isfinite(hi) else f"> {lo:.0f}" for lo, hi in zip(edges[:-1], edges[1:])]
    fig, axes = plt.subplots(
        1, len(splits), figsize=(3.8 * len(splits), 3.4), sharey=True, constrained_layout=True, squeeze=False
    )
    for ax, split in zip(axes[0], splits):
        for k, (agent, by_split) in enumerate(table.items()):
            results = by_split.get(split)
            if not results:
                continue
            distance = np.array([r.geodesic_distance for r in results])
            success = np.array([r.success for r in results]) * 100.0
            x, y, low, high = [], [], [], []
            for i in range(len(labels)):
                chosen = success[(distance >= edges[i]) & (distance < edges[i + 1])]
                if len(chosen):
                    ci = mean_interval(chosen)
                    x.append(i + 0.08 * (k - (len(table) - 1) / 2))
                    y.append(ci.mean)
                    low.append(ci.mean - ci.low)
                    high.append(ci.high - ci.mean)
            ax.errorbar(x, y, yerr=[low, high], marker="o", capsize=3, label=agent)
        ax.set_xticks(range(len(labels)), labels, rotation=30)
        ax.set_title(split)
        ax.set_xlabel("geodesic distance to the goal (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (%)")
    axes[0][-1].legend(fontsize=7)
    out = Path(out)
    return save_figure(fig, out, dpi=110)


def read_evaluation(directory: str | os.PathLike) -> dict[str, dict[str, list]]:
    """``{agent: {split: [EpisodeResult]}}`` from an output folder of ``ksaven evaluate`` (``<agent>/<split>.jsonl``;
    an evaluation of several agent seeds writes ``<agent>/seed<k>/<split>.jsonl``, read as agent ``<agent>/seed<k>``,
    and one of several training runs ``<agent>/train<k>/[seed<j>/]<split>.jsonl``, read as
    ``<agent>/train<k>[/seed<j>]``)."""
    directory = Path(directory)
    names = {ontology.split_file_name(s): s for s in ontology.EPISODE_SPLITS}
    table: dict[str, dict[str, list]] = {}
    patterns = ("*/*.jsonl", "*/seed*/*.jsonl", "*/train*/*.jsonl", "*/train*/seed*/*.jsonl")
    for path in sorted(p for pattern in patterns for p in directory.glob(pattern)):
        split = names.get(path.stem)
        results = read_results(path)
        if split is not None and results:
            table.setdefault(path.parent.relative_to(directory).as_posix(), {})[split] = results
    if not table:
        raise FileNotFoundError(
            f"no per-episode results (<agent>/<split>.jsonl) in {directory}; pass the --out "
            "folder of a `ksaven evaluate` run"
        )
    return table


# --------------------------------------------------------------------------------------------------
# Trajectories on the top-down map
# --------------------------------------------------------------------------------------------------

#: The folder of the oracle's results in ``ksaven evaluate``'s output; drawn dashed, as the reference path.
ORACLE = "oracle"
#: Line colours of the agents, in order (green, red and gold are the oracle's, the goal's and the start's).
AGENT_COLORS = ("royalblue", "darkorange", "purple", "saddlebrown", "deeppink", "teal", "olive", "slategray")
#: Episodes drawn when none are chosen: the first ones of the results.
DEFAULT_TRAJECTORIES = 4


@dataclasses.dataclass
class Trajectory:
    """What one panel of the trajectory figure shows: an episode, each drawn agent's result on it (in the
    order given), and the oracle's path (node ids, one per action from the start, as ``EpisodeResult.path``),
    taken from the oracle's results (``oracle_planned`` False) or planned."""

    episode: object  # ksaven.world.episodes.Episode
    results: dict[str, object]  # agent folder -> EpisodeResult
    oracle_path: list[int]
    oracle_planned: bool


def oracle_path(house, episode, max_steps: int | None = None) -> list[int]:
    """The nodes the oracle stands on in ``episode`` (from the start, one per action, Stop included), as its
    ``EpisodeResult.path`` would be: a shortest path to a nearest viewpoint with the fewest turns."""
    nav = house.nav
    cost = nav.cost_to_go(np.asarray(episode.view_points, dtype=np.int64))[None]
    node, heading = int(episode.start_node), int(episode.start_heading)
    if cost[0, node, heading] < 0:
        raise ValueError(f"episode {episode.episode_id}: no viewpoint of the goal is reachable from its start")
    path, node, heading = [node], np.array([node]), np.array([heading])
    for _ in range(MAX_STEPS if max_steps is None else max_steps):
        action = plan_actions(cost, nav.neighbors[None], node, heading)
        node, heading, _ = take_actions(nav.neighbors[None], node, heading, action)
        path.append(int(node[0]))
        if action[0] == STOP:
            break
    return path


def sound_stop_node(result) -> int | None:
    """The node the agent stood on when the sound stopped (its first silent observation, after
    ``sound_duration`` actions), or None if the episode ended while the goal still sounded."""
    t = int(result.sound_duration)
    return int(result.path[t]) if 0 <= t < len(result.path) else None


def _id_range(ids) -> str:
    ids = sorted(ids)
    if ids == list(range(ids[0], ids[-1] + 1)):
        return f"{len(ids)} episodes, ids {ids[0]}..{ids[-1]}"
    shown = ", ".join(map(str, ids[:8])) + (", ..." if len(ids) > 8 else "")
    return f"{len(ids)} episodes, ids {shown}"


def choose_split(table: dict[str, dict[str, list]], split: str | None = None) -> str:
    """``split`` if the table has results of it; with none given, the table's only split. Errors name the
    splits the table holds."""
    present = [s for s in ontology.EPISODE_SPLITS if any(s in by_split for by_split in table.values())]
    if split is None:
        if len(present) != 1:
            raise ValueError(f"the results hold {len(present)} splits ({', '.join(present) or 'none'}); choose one")
        return present[0]
    split = ontology.episode_split(split).name
    if split not in present:
        raise ValueError(f"no results of {split}; the results hold {', '.join(present) or 'no split'}")
    return split


def select_trajectories(
    table: dict[str, dict[str, list]], world, episodes, *, split: str | None = None, episode_ids=None, agents=None
) -> list[Trajectory]:
    """The panels of the trajectory figure (see :func:`trajectories` for the arguments), checked against the
    episode set: an episode of the results must be the same house, goal category and start there."""
    split = choose_split(table, split)
    if isinstance(episodes, Mapping):
        if split not in episodes:
            raise ValueError(f"no episode set of {split}; given {', '.join(episodes) or 'none'}")
        episodes = episodes[split]
    if episodes.split != split:
        raise ValueError(f"the episode set is of {episodes.split}, not {split}")
    holding = [a for a, by_split in table.items() if by_split.get(split)]
    if agents is None:
        agents = [a for a in holding if a != ORACLE]
    else:
        agents = list(agents)
        unknown = [a for a in agents if a not in holding]
        if unknown:
            raise ValueError(
                f"no results of {', '.join(unknown)} on {split}; the results hold {', '.join(holding)} there"
            )
    by_agent = {a: {r.episode_id: r for r in table[a][split]} for a in agents}
    oracle = {r.episode_id: r for r in table.get(ORACLE, {}).get(split, [])}
    if episode_ids is None:
        first = by_agent[agents[0]] if agents else oracle
        episode_ids = sorted(first)[:DEFAULT_TRAJECTORIES]
    episode_ids = [int(i) for i in episode_ids]
    if not episode_ids:
        raise ValueError("no episodes chosen")
    in_set = {ep.episode_id: ep for ep in episodes}
    panels = []
    for i in episode_ids:
        for agent in agents or [ORACLE]:
            if i not in by_agent.get(agent, oracle):
                raise ValueError(
                    f"episode {i} is not in the results of {agent} on {split}; they hold "
                    f"{_id_range(by_agent.get(agent, oracle))}"
                )
        if i not in in_set:
            raise ValueError(
                f"episode {i} is not in the episode set of {split} ({_id_range(in_set)}); pass the "
                "episode options the evaluation used (--num-episodes)"
            )
        ep = in_set[i]
        results = {a: by_agent[a][i] for a in agents}
        for agent, r in [*results.items(), *([(ORACLE, oracle[i])] if i in oracle else [])]:
            if (r.scene_id, r.object_category, r.path[:1]) != (ep.scene_id, ep.object_category, [ep.start_node]):
                raise ValueError(
                    f"episode {i} of {agent} ({r.scene_id}, {r.object_category}) is not episode {i} of "
                    f"the episode set ({ep.scene_id}, {ep.object_category}, start node "
                    f"{ep.start_node}); pass the world and episode options the evaluation used "
                    "(--world-seed, --num-houses, --object-split, --episode-seed)"
                )
        if i in oracle:
            path, planned = list(oracle[i].path), False
        else:
            path, planned = oracle_path(world.house(ep.house), ep), True
        panels.append(Trajectory(episode=ep, results=results, oracle_path=path, oracle_planned=planned))
    return panels


def draw_trajectory(ax, house, trajectory: Trajectory, colors=AGENT_COLORS) -> dict[str, object]:
    """Draw one panel on ``ax``: the house, the goal's viewpoints, the oracle's path dashed, each agent's path
    and where it was when the sound stopped, and the start. Returns the path lines (matplotlib ``Line2D``) by
    label: the agents' folders and ``"oracle"``."""
    ep = trajectory.episode
    draw_top_down(ax, house, highlight=ep.goal_object, names=True)
    draw_viewpoints(ax, house, ep.view_points, label="goal viewpoints", size=22, width=1.1)
    lines = {}
    label = "oracle (planned)" if trajectory.oracle_planned else "oracle"
    draw_path(ax, house, trajectory.oracle_path, "seagreen", label, width=2.6, style="--")
    lines[ORACLE] = ax.get_lines()[-1]
    for (agent, result), color in zip(trajectory.results.items(), list(colors) * 8):
        draw_path(ax, house, result.path, color, agent, width=1.6)
        lines[agent] = ax.get_lines()[-1]
        lines[agent].set_alpha(0.85)
        stop = sound_stop_node(result)
        if stop is not None:
            x, y = house.nav.positions[stop]
            stopped = "sound stopped" if len(trajectory.results) == 1 else f"sound stopped ({agent})"
            ax.scatter([x], [y], s=55, marker="X", color=color, edgecolors="white", lw=0.6, zorder=8, label=stopped)
    draw_start(ax, house, ep.start_node, size=90, zorder=9)
    scores = "\n".join(f"{a}: success {r.success:.0f}, SPL {r.spl:.2f}" for a, r in trajectory.results.items())
    ax.set_title(
        f"episode {ep.episode_id}: {ep.scene_id}, {ep.object_category} "
        f"({ep.geodesic_distance:.1f} m, sound {ep.duration} s)" + (f"\n{scores}" if scores else ""),
        fontsize=8,
    )
    return lines


def trajectories(
    table: dict[str, dict[str, list]],
    world,
    episodes,
    out: str | os.PathLike,
    *,
    split: str | None = None,
    episode_ids=None,
    agents=None,
    columns: int = 4,
) -> Path:
    """Draw chosen episodes' trajectories on the top-down map, one panel per episode, into the PNG ``out``.

    Args:
        table: ``{agent: {split: [EpisodeResult]}}``, e.g. :func:`read_evaluation` of ``ksaven evaluate``'s output.
        world: the :class:`~ksaven.world.World` the results were made in.
        episodes: the split's :class:`~ksaven.world.episodes.EpisodeSet` the results were made on, or a mapping
            ``{split: EpisodeSet}``.
        out: the PNG to write.
        split: the split to draw (default: the table's only split).
        episode_ids: the episodes to draw (default: the first four of the results).
        agents: the agent folders whose paths are drawn, each in its own colour (default: all but the oracle).
            The oracle's path is drawn dashed in every panel: its result where the table has one, else planned.
        columns: panels per row.

    Returns ``out``.
    """
    plt = pyplot()

    panels = select_trajectories(table, world, episodes, split=split, episode_ids=episode_ids, agents=agents)
    columns = max(1, min(columns, len(panels)))
    rows = -(-len(panels) // columns)
    houses = [world.house(p.episode.house) for p in panels]
    aspect = max(h.room_map.shape[0] / h.room_map.shape[1] for h in houses)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(4.0 * columns, (3.7 * aspect + 0.8) * rows + 0.5),
        squeeze=False,
        constrained_layout=True,
    )
    legend: dict[str, object] = {}
    for ax, house, panel in zip(axes.ravel(), houses, panels):
        draw_trajectory(ax, house, panel)
        for handle, label in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    for ax in axes.ravel()[len(panels) :]:
        ax.axis("off")
    fig.legend(
        list(legend.values()),
        list(legend.keys()),
        loc="outside lower center",
        ncols=min(len(legend), 2 * columns + 1),
        fontsize=8,
        frameon=False,
    )
    out = Path(out)
    return save_figure(fig, out, dpi=110)
