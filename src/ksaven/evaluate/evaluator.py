"""Run an agent over an episode set, batched, and record one result per episode.

An *agent* is anything that takes the env's tensordict and writes ``"action"`` into it: a reference
agent from ``ksaven.evaluate.agents``, a trained one from ``ksaven.evaluate.trained``, a TorchRL policy
(``TensorDictModule``), or a plain callable. An agent may declare the sensors it reads (``sensors``), the sound
families the default sensors play (``families``: ``"shuffled"`` for the sound-family control) and the
transforms its env needs (``transform(num_envs)``, e.g. a spectrogram and primers of its state). Recurrent
state an agent writes (under ``"next"``) is carried from step to step the TorchRL way.

Results are appended to a JSONL file as episodes end (when one is given); an evaluation that finds
that file already holds some episodes runs only the others, so an interrupted run resumes where it
stopped and no episode is run twice or lost. Beside the file, ``<name>.meta.json`` records what was
evaluated (world, split, episode set, and the caller's ``tag``, e.g. the agent); resuming into a file of
another evaluation is refused.

Each result also says where its episode failed (``failure``, see :mod:`ksaven.evaluate.failures`), from what the
evaluator records along the way: the closest the agent came to the goal, whether it stood on a viewpoint, and
whether it ended by Stop. Lines written before these fields existed still load; resuming fills them in from the
world and the stored path.

Examples:
    >>> from ksaven.world import World, build_episode_set
    >>> from ksaven.evaluate import evaluate, make_agent
    >>> world = World(num_houses=6, cache_dir=None)
    >>> episodes = build_episode_set(world, "SH/HS", num_episodes=8)
    >>> results = evaluate(make_agent("oracle"), episodes, world=world, num_envs=4, progress=False)
    >>> [r.success for r in results] == [1.0] * 8
    True
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import step_mdp
from tqdm.auto import tqdm

from ksaven import keys
from ksaven.envs.nav_env import SemanticAudioVisualNavEnv
from ksaven.envs.sources import FixedEpisodes
from ksaven.evaluate.failures import classify_failure, path_progress
from ksaven.sensors import Sensor, default_sensors
from ksaven.world.episodes import MAX_STEPS, EpisodeSet
from ksaven.world.world import World

Agent = Callable[[TensorDictBase], TensorDictBase]


@dataclasses.dataclass
class EpisodeResult:
    """One episode's outcome. Distances in metres; ``sound_duration`` is when the sound stopped (steps).

    The last four fields say where the episode failed (:mod:`ksaven.evaluate.failures`); they default to None
    so that a JSONL line written before they existed still loads, and ``failure`` is then classified from what
    the line holds (``"unknown"`` where that is not enough; :func:`evaluate` fills them in when it resumes).
    """

    episode_id: int
    split: str
    scene_id: str
    object_category: str
    success: float
    spl: float
    sna: float
    distance_to_goal: float
    sws: float
    num_actions: int
    path_length: float
    geodesic_distance: float
    num_action_optimal: int
    sound_duration: int
    path: list[int]  # the nodes the agent stood on, from the start
    min_distance_to_goal: float | None = None  # the least geodesic distance to the nearest viewpoint along path
    reached_goal: bool | None = None  # some node of path is a viewpoint of the goal
    stopped: bool | None = None  # the episode ended by Stop (else it ran out of steps)
    failure: str | None = None  # a category of ksaven.evaluate.failures; None: classify from the fields above

    def __post_init__(self):
        # never raises: _read_valid reads a ValueError as a line cut short and would drop the rest of the file
        if self.failure is None:
            self.failure = classify_failure(self.success, self.min_distance_to_goal, self.reached_goal, self.stopped)

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), separators=(",", ":"))


def _read_valid(path: Path) -> tuple[list[EpisodeResult], int]:
    """Results of the complete lines at the start of a JSONL file, and the byte length of those lines."""
    out, valid = [], 0
    with path.open("rb") as f:
        for line in f:
            try:
                if not line.endswith(b"\n"):
                    raise ValueError("unterminated line")
                out.append(EpisodeResult(**json.loads(line)))
            except (ValueError, TypeError):
                break  # a line cut short by an interruption: that episode runs again
            valid += len(line)
    return out, valid


def read_results(path: str | os.PathLike) -> list[EpisodeResult]:
    """Results already in a JSONL file (an unfinished last line, from an interrupted run, is ignored)."""
    path = Path(path)
    return _read_valid(path)[0] if path.exists() else []


def _fill_in(result: EpisodeResult, ep, world: World, max_steps: int) -> EpisodeResult:
    """``result`` with the failure fields a line written before they existed lacks, from its world and path.

    Whether it ended by Stop is read from the action count: below ``max_steps`` only Stop ends an episode, and
    a success is a Stop; a failure after exactly ``max_steps`` actions could be either, so it stays None (and
    its ``failure`` unknown where the category depends on it)."""
    if result.reached_goal is not None and result.min_distance_to_goal is not None and result.stopped is not None:
        return result
    nav = world.house(ep.house).nav
    vps = np.asarray(ep.view_points, dtype=np.int64)
    is_viewpoint = np.zeros(nav.num_nodes, dtype=bool)
    is_viewpoint[vps] = True
    closest, reached = path_progress(result.path, nav.distance_to(vps), is_viewpoint)
    stopped = result.stopped
    if stopped is None and (result.success > 0 or result.num_actions < max_steps):
        stopped = True
    return dataclasses.replace(
        result, min_distance_to_goal=closest, reached_goal=reached, stopped=stopped, failure=None
    )


def _resume(jsonl: Path, episodes: EpisodeSet, world: World, tag: dict, max_steps: int) -> dict[int, EpisodeResult]:
    """Results ``jsonl`` already holds for this evaluation (old lines' failure fields filled in, see
    :func:`_fill_in`); writes its metadata for a new one."""
    meta = {
        "tag": tag,
        "split": episodes.split,
        "object_split": episodes.object_split,
        "seed": episodes.seed,
        "world": world.describe(),
    }
    meta_path = jsonl.with_name(jsonl.name + ".meta.json")
    jsonl.parent.mkdir(parents=True, exist_ok=True)
    if jsonl.exists():
        stored = json.loads(meta_path.read_text()) if meta_path.exists() else None
        if stored != json.loads(json.dumps(meta)):
            raise ValueError(
                f"{jsonl} holds results of another evaluation ({stored}, not {meta}); "
                f"write to another output folder or delete the file"
            )
        results, valid = _read_valid(jsonl)
        with jsonl.open("r+b") as f:
            f.truncate(valid)  # drop a line an interruption cut short, so appends start on a fresh line
        by_id = {ep.episode_id: ep for ep in episodes}
        for r in results:
            ep = by_id.get(r.episode_id)
            if ep is None or (ep.scene_id, ep.object_category) != (r.scene_id, r.object_category):
                raise ValueError(f"{jsonl} holds episode {r.episode_id} of another episode set; delete the file")
        return {r.episode_id: _fill_in(r, by_id[r.episode_id], world, max_steps) for r in results}
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    return {}


def _agent_sensors(agent, world=None) -> list[Sensor]:
    """The sensors an agent declares it reads for ``world`` (``agent.sensors_for(world)``), else those it declares
    (``agent.sensors``: sensors, or classes built with no arguments), else the world's default ones, playing the
    sound families it declares (``agent.families``, default ``"default"``)."""
    sensors_for = getattr(agent, "sensors_for", None)
    wanted = sensors_for(world) if sensors_for is not None else getattr(agent, "sensors", None)
    if wanted is None:
        return default_sensors(getattr(agent, "families", "default"), world=world)
    return [s if isinstance(s, Sensor) else s() for s in wanted]


def evaluate(
    agent: Agent,
    episodes: EpisodeSet,
    *,
    world: World,
    num_envs: int = 16,
    jsonl: str | os.PathLike | None = None,
    max_steps: int = MAX_STEPS,
    progress: bool = True,
    description: str | None = None,
    tag: dict | None = None,
) -> list[EpisodeResult]:
    """Run ``agent`` on every episode of ``episodes``; returns their results in episode order.

    Args:
        agent: writes ``"action"`` into the tensordict it is given (see the module docstring). If it has a
            ``sensors_for(world)`` method or a ``sensors`` attribute (sensors or sensor classes), the env observes
            exactly those; else the world's default ones (with the sound library's ``families`` the agent names, if
            it does). If it
            has a ``transform`` method, the env is wrapped in ``transform(num_envs)``.
        episodes: the episode set.
        world: the world the episodes were drawn from.
        num_envs: episodes run at once (batch size of the env).
        jsonl: append each result to this file as it ends, and skip episodes it already holds.
        max_steps: actions before an episode is truncated.
        progress: show a progress bar.
        description: the progress bar's label.
        tag: plain data naming what runs (the agent, its seed), stored with ``jsonl`` and checked on resume.
    """
    done: dict[int, EpisodeResult] = {}
    if jsonl is not None:
        jsonl = Path(jsonl)
        done = _resume(jsonl, episodes, world, tag or {}, max_steps)
    todo = [ep for ep in episodes if ep.episode_id not in done]
    if todo:
        remaining = dataclasses.replace(episodes, episodes=todo)
        _run(agent, remaining, world, min(num_envs, len(todo)), jsonl, max_steps, progress, description, done)
    return [done[ep.episode_id] for ep in episodes]


def _run(agent, episodes: EpisodeSet, world, num_envs, jsonl, max_steps, progress, description, done) -> None:
    env = SemanticAudioVisualNavEnv(
        num_envs,
        world=world,
        episodes=FixedEpisodes(episodes),
        sensors=_agent_sensors(agent, world),
        max_steps=max_steps,
    )
    task = env.task
    if hasattr(agent, "transform"):
        env = TransformedEnv(env, agent.transform(num_envs))
    wanted = {ep.episode_id: ep for ep in episodes}
    td = env.reset()
    paths = [[int(task.node[i])] for i in range(num_envs)]
    sink = None if jsonl is None else open(jsonl, "a")
    bar = tqdm(total=len(wanted), desc=description or episodes.split, unit="ep", disable=not progress, leave=False)
    try:
        with torch.no_grad():
            while any(i not in done for i in wanted):
                td = env.step(agent(td))
                finished = td.get((keys.NEXT, keys.DONE)).reshape(-1).cpu().numpy()
                # the task terminates an episode on Stop only and truncates it at max_steps otherwise
                stopped = td.get((keys.NEXT, keys.TERMINATED)).reshape(-1).cpu().numpy()
                metrics = td.get((keys.NEXT, keys.METRICS))
                for row in range(num_envs):
                    paths[row].append(int(task.node[row]))
                    if not finished[row]:
                        continue
                    ep = task.episodes[row]
                    if ep.episode_id in wanted and ep.episode_id not in done:
                        # the slot still holds this episode's tables: maybe_reset below replaces them
                        closest, reached = path_progress(paths[row], task.goal_distance[row], task.is_viewpoint[row])
                        result = _result(
                            ep, episodes.split, metrics[row], paths[row], closest, reached, bool(stopped[row])
                        )
                        done[ep.episode_id] = result
                        if sink is not None:
                            sink.write(result.to_json() + "\n")
                            sink.flush()
                        bar.update(1)
                td = env.maybe_reset(step_mdp(td))
                for row in range(num_envs):
                    if finished[row]:
                        paths[row] = [int(task.node[row])]
    finally:
        bar.close()
        if sink is not None:
            sink.close()


def _result(
    ep, split: str, metrics: TensorDictBase, path: list[int], closest: float, reached: bool, stopped: bool
) -> EpisodeResult:
    m = {k: float(v) for k, v in metrics.items()}
    return EpisodeResult(
        episode_id=ep.episode_id,
        split=split,
        scene_id=ep.scene_id,
        object_category=ep.object_category,
        success=m[keys.SUCCESS],
        spl=m[keys.SPL],
        sna=m[keys.SNA],
        distance_to_goal=m[keys.DISTANCE_TO_GOAL],
        sws=m[keys.SWS],
        num_actions=int(m[keys.NUM_ACTIONS]),
        path_length=m[keys.PATH_LENGTH],
        geodesic_distance=ep.geodesic_distance,
        num_action_optimal=ep.num_action,
        sound_duration=ep.duration,
        path=list(path),
        min_distance_to_goal=closest,
        reached_goal=reached,
        stopped=stopped,
    )
