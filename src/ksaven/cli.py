"""``ksaven``: the command line.

    ksaven quickstart                      build the default world and episode sets, evaluate random and oracle
    ksaven houses build                    build (or check) the houses of a world
    ksaven episodes build                  build the val and test episode sets
    ksaven evaluate --agent random         evaluate agents on the four test splits (or --split ...): random,
                                           oracle, or a checkpoint (--agent ksaven_runs/stage2/last.pt); several
                                           --agent-seed: mean over seeds; --compare A B: paired differences;
                                           --data soundspaces:ROOT: on a SoundSpaces data root
    ksaven kg build --houses seen          build the knowledge graph from co-occurrence counts
    ksaven kg export | kg plot             the paper's graph as triples; its ISOMAP views as PNG
    ksaven views build                     render every view of the world's houses into the cache
    ksaven dataset vision                  the vision classifier's filtered image set
    ksaven render map --house 1            a top-down map; render sound-map: what the agent hears where
    ksaven render curves RUN [RUN ...]     learning curves of training runs
    ksaven render difficulty RESULTS       success by geodesic distance, from `ksaven evaluate`'s output
    ksaven render trajectories RESULTS     agents' paths on the top-down map for chosen episodes (--episode N)
    ksaven splits                          list the house, object, clip and episode splits
    ksaven pretrain audio|vision|locator   frozen perception, as recipes/pretrain_*.py; train stage0|stage1|stage2:
                                           the agents, as recipes/stage*.py (--config paper: a shipped config by
                                           name, or a YAML file; key=value overrides; --print-config as YAML)
    ksaven --version                       the installed version

Every command that builds a world takes ``--num-houses`` and ``--world-seed`` (``--seed`` is an alias), the
training and pretraining recipes included (they set the config's ``num_houses`` and ``world_seed``), and every
command that reads or writes the cache takes ``--cache DIR`` (default: $KSAVEN_CACHE, else ~/.cache/ksaven).

The file is a little over 600 lines because every subcommand's parser is declared here, beside the help it
prints, while what the commands run lives in the packages they call.

Each command imports what it runs inside its function, because the modules behind the commands import torch,
torchrl or scipy, which take seconds to load, and ``ksaven --help``, ``--version`` and a mistyped argument should
answer without them; the top of this module imports only modules free of them.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from ksaven import __version__, ontology
from ksaven.cache import CACHE_ENV
from ksaven.config import add_recipe_arguments, check_overrides, load_config, run_recipe, world_overrides
from ksaven.pretrain import run_pretraining
from ksaven.quickstart import VARIANTS, QuickstartConfig, run_quickstart
from ksaven.runtime import WORKERS, tune_allocator


def _world(args):
    if getattr(args, "data", None):
        from ksaven.soundspaces.world import open_data

        return open_data(args.data)
    from ksaven.world import World

    return World(seed=args.world_seed, num_houses=args.num_houses)


def _splits(args) -> list[str]:
    splits = args.split or list(ontology.TEST_SPLITS)
    for s in splits:
        ontology.episode_split(s)
    return splits


def cmd_houses_build(args) -> int:
    world = _world(args)
    start = time.perf_counter()
    houses = world.build(force=args.force, progress=not args.quiet)
    nodes = [h.nav.num_nodes for h in houses]
    objects = sum(len(h.objects) for h in houses)
    print(
        f"{len(houses)} houses ({min(nodes)}-{max(nodes)} nodes, {objects} objects) in {world.directory} "
        f"[{time.perf_counter() - start:.1f} s]"
    )
    return 0


def cmd_episodes_build(args) -> int:
    from ksaven.world import episode_set_path, load_or_build_episode_set

    world = _world(args)
    start = time.perf_counter()
    world.build(progress=not args.quiet)
    for split in args.split or list(ontology.FILE_SPLITS):
        episodes = load_or_build_episode_set(
            world,
            split,
            num_episodes=args.num_episodes,
            object_split=args.object_split,
            seed=args.episode_seed,
            force=args.force,
            progress=not args.quiet,
        )
        path = episode_set_path(world, split, args.object_split, args.episode_seed)
        print(f"{split:>6}: {len(episodes)} episodes -> {path}")
    print(f"[{time.perf_counter() - start:.1f} s]")
    return 0


def cmd_evaluate(args) -> int:
    """``ksaven evaluate``: :func:`ksaven.evaluate.recipe.evaluate_agents` (which ``recipes/evaluate.py`` runs too)
    over the agents, splits and agent seeds given; prints the table and where the files went."""
    from ksaven.evaluate.recipe import evaluate_agents, print_evaluation

    evaluation = evaluate_agents(
        args.agent or ["random", "oracle"],
        world=_world(args),
        out=args.out,
        splits=args.split,
        num_episodes=args.num_episodes,
        object_split=args.object_split,
        episode_seed=args.episode_seed,
        num_envs=args.num_envs,
        agent_seeds=args.agent_seed or [0],
        greedy=args.greedy,
        temperature=args.temperature,
        audio_checkpoint=args.audio_checkpoint,
        vision_checkpoint=args.vision_checkpoint,
        compare=args.compare or (),
        workers=args.workers,
        progress=not args.quiet,
    )
    print_evaluation(evaluation)
    return 0


def cmd_quickstart(args) -> int:
    config = QuickstartConfig(
        out_dir=args.out,
        world_seed=args.world_seed,
        num_houses=args.num_houses,
        num_episodes=args.num_episodes,
        sh_hs_episodes=args.sh_hs_episodes,
        variants=tuple(args.variant or VARIANTS),
        stage0_frames=args.stage0_frames,
        stage0_epochs=args.stage0_epochs,
        stage0_teacher_faces_goal=args.stage0_teacher_faces_goal,
        stage1_frames=args.stage1_frames,
        stage2_frames=args.stage2_frames,
        eval_envs=args.num_envs,
        agent_seed=args.agent_seed,
        temperature=args.temperature,
        workers=args.workers,
        train=not args.no_train,
    )
    run_quickstart(config, progress=not args.quiet)  # --cache is set for all commands in main()
    return 0


def _houses_for(args):
    world = _world(args)
    return world.build(world.house_indices(args.houses), progress=not args.quiet)


def cmd_kg_build(args) -> int:
    from ksaven.kg import KnowledgeGraph
    from ksaven.kg.builder import build_graph, counts_from_csv, counts_from_houses
    from ksaven.kg.triples import graph_triples, write_triples

    counts = counts_from_csv(args.csv, unit=args.unit) if args.csv else counts_from_houses(_houses_for(args), args.unit)
    built = build_graph(counts)
    out = Path(args.out)
    triples = graph_triples(built.graph)
    paths = [write_triples(triples, out / f"kg_built.{suffix}") for suffix in ("csv", "jsonl")]
    print(built.report(reference=KnowledgeGraph.from_tables()))
    print(f"triples: {', '.join(str(p) for p in paths)}")
    return 0


def cmd_kg_export(args) -> int:
    from ksaven.kg import KnowledgeGraph
    from ksaven.kg.triples import graph_triples, write_triples

    triples = graph_triples(KnowledgeGraph.from_tables())
    for suffix in ("csv", "jsonl"):
        print(write_triples(triples, Path(args.out) / f"kg_paper.{suffix}"))
    return 0


def cmd_kg_plot(args) -> int:
    from ksaven.kg import KnowledgeGraph
    from ksaven.kg.embeddings import load_glove, load_node_embeddings
    from ksaven.kg.plot import plot_all
    from ksaven.kg.triples import graph_from_triples, read_triples

    graph = KnowledgeGraph.from_tables() if args.triples is None else graph_from_triples(read_triples(args.triples))
    embeddings = load_glove(args.glove) if args.glove else load_node_embeddings()
    for path in plot_all(graph, embeddings, Path(args.out)):
        print(path)
    return 0


def _house_index(world, house: str) -> int:
    """A house given by index (``7``) or id (``house_007``)."""
    index = int(house.removeprefix("house_")) if house.removeprefix("house_").isdigit() else None
    if index is None:
        raise ValueError(f"unknown house {house!r}; give an index (0..{world.num_houses - 1}) or an id like house_007")
    return index


def cmd_render_sound_map(args) -> int:
    from ksaven.sensors.sound_maps import plot_sound_maps

    world = _world(args)
    house = world.house(_house_index(world, args.house))
    if args.object.isdigit():
        obj = int(args.object)
        if not 0 <= obj < len(house.objects):
            raise ValueError(f"object {obj} is out of range: {house.house_id} has {len(house.objects)} objects")
    else:
        matches = [i for i, o in enumerate(house.objects) if o.category == ontology.check_object(args.object)]
        if not matches:
            raise ValueError(
                f"{house.house_id} has no {args.object}; it has {sorted({o.category for o in house.objects})}"
            )
        obj = matches[0]
    print(plot_sound_maps(house, obj, args.out, heading=args.heading))
    return 0


def cmd_render_curves(args) -> int:
    from ksaven.evaluate.figures import learning_curves

    print(learning_curves(args.runs, args.out, smooth=args.smooth))
    return 0


def cmd_render_difficulty(args) -> int:
    from ksaven.evaluate.figures import read_evaluation, success_by_distance

    out = args.out or os.path.join(args.results, "success_by_distance.png")
    print(success_by_distance(read_evaluation(args.results), out))
    return 0


def cmd_render_trajectories(args) -> int:
    from ksaven.evaluate.figures import choose_split, read_evaluation, trajectories
    from ksaven.world import load_or_build_episode_set

    table = read_evaluation(args.results)
    split = choose_split(table, args.split)
    world = _world(args)
    episodes = load_or_build_episode_set(
        world,
        split,
        num_episodes=args.num_episodes,
        object_split=args.object_split,
        seed=args.episode_seed,
        progress=not args.quiet,
    )
    out = args.out or os.path.join(args.results, f"trajectories_{ontology.split_file_name(split)}.png")
    print(trajectories(table, world, episodes, out, split=split, episode_ids=args.episode, agents=args.agent))
    return 0


def cmd_render_map(args) -> int:
    from ksaven.world.plotting import plot_top_down

    world = _world(args)
    house = world.house(_house_index(world, args.house))
    print(plot_top_down(house, args.out))
    return 0


def cmd_views_build(args) -> int:
    from tqdm.auto import tqdm

    from ksaven.sensors.vision import ViewCache

    world = _world(args)
    cache = ViewCache()
    start = time.perf_counter()
    indices = world.house_indices(args.houses)
    views = 0
    for index in tqdm(indices, desc="views", unit="house", disable=args.quiet):
        views += 4 * cache.views(world.house(index)).num_nodes
    size = sum(f.stat().st_size for f in cache.root.rglob("*") if f.is_file())
    print(
        f"{views} views of {len(indices)} houses in {cache.root} ({size / 2**30:.2f} GiB) "
        f"[{time.perf_counter() - start:.0f} s]"
    )
    return 0


def cmd_dataset_vision(args) -> int:
    from ksaven.pretrain.vision_dataset import build_vision_dataset

    dataset = build_vision_dataset(_world(args), args.protocol, progress=not args.quiet)
    path = dataset.save(args.out)
    meta = dataset.meta
    print(f"{meta['kept']} of {meta['views']} views kept ({args.protocol} protocol) -> {path}")
    for name, count in meta["removed"].items():
        print(f"  removed, {name}: {count}")
    return 0


def _recipe(args):
    """(config schema, run function, how to show its result) of a recipe sub-command."""
    if args.command == "pretrain":
        from ksaven.pretrain.audio import AudioPretrainConfig
        from ksaven.pretrain.locator import LocatorPretrainConfig
        from ksaven.pretrain.vision import VisionPretrainConfig

        schemas = {"audio": AudioPretrainConfig, "vision": VisionPretrainConfig, "locator": LocatorPretrainConfig}
        return schemas[args.what], run_pretraining, None
    from ksaven.train.ppo import print_summary
    from ksaven.train.stage0 import Stage0Config, run_stage0
    from ksaven.train.stage1 import Stage1Config, run_stage1
    from ksaven.train.stage2 import Stage2Config, run_stage2

    stages = {
        "stage0": (Stage0Config, run_stage0),
        "stage1": (Stage1Config, run_stage1),
        "stage2": (Stage2Config, run_stage2),
    }
    return (*stages[args.what], print_summary)


def cmd_recipe(args) -> int:
    """``ksaven pretrain audio|vision`` and ``ksaven train stage0|stage1|stage2``: the recipes, from the command
    line."""
    schema, run, show = _recipe(args)
    check_overrides(args.overrides)
    overrides = [*world_overrides(schema, args), *args.overrides]  # key=value wins over the flags
    config = load_config(schema, args.config, overrides, recipe=args.recipe)
    return run_recipe(run, config, args, show)


def cmd_splits(args) -> int:
    world_houses = args.num_houses
    for name in ontology.HOUSE_SPLIT_NAMES[:2]:
        houses = ontology.house_split(name, world_houses)
        print(f"houses {name:>6} ({len(houses)}): {', '.join(map(str, houses))}")
    for name in ontology.OBJECT_SPLIT_NAMES:
        split = ontology.object_split(name)
        print(f"objects {name:>9}: unheard = {', '.join(split.unheard)}")
    for use, clips in ontology.CLIP_SPLITS.items():
        print(f"clips {use:>5}: {clips[0]}..{clips[-1]} of each category")
    for split in ontology.EPISODE_SPLITS.values():
        print(f"episodes {split.name:>6}: {split.houses} houses, {split.objects} objects, {split.clips} clips")
    return 0


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cache", default=None, help=f"cache root (default ${CACHE_ENV}, else ~/.cache/ksaven)")
    parser.add_argument("--world-seed", "--seed", dest="world_seed", type=int, default=0, help="the world's seed (0)")
    parser.add_argument("--num-houses", type=int, default=ontology.NUM_HOUSES, help="houses in the world (85)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _episode_options(parser: argparse.ArgumentParser, num_episodes: int = 1000) -> None:
    parser.add_argument("--num-episodes", type=int, default=num_episodes, help=f"episodes per split ({num_episodes})")
    parser.add_argument("--object-split", default="default", help="default, seeded-1, seeded-2, ...")
    parser.add_argument("--episode-seed", type=int, default=0, help="seed of the episode sets (0)")


def _eval_options(parser: argparse.ArgumentParser, out: str) -> None:
    parser.add_argument("--num-envs", type=int, default=32, help="episodes run at once (32)")
    parser.add_argument(
        "--agent-seed",
        type=int,
        action="append",
        help="seed of the random walk and of trained "
        "agents' sampled actions (0); repeatable: every seed runs every episode, into "
        "<agent>/seed<k>/, and the table's rows aggregate over seeds",
    )
    parser.add_argument("--out", default=out, help=f"where results and tables go ({out})")
    parser.add_argument(
        "--workers",
        type=int,
        default=WORKERS,
        help=f"processes playing the (agent, split, seed) runs at once, sharing the torch threads ({WORKERS}; 1: "
        "in this process)",
    )


def _version() -> str:
    """The installed distribution's version (a source tree on ``sys.path`` only: the package's own)."""
    try:
        return version("ksaven")
    except PackageNotFoundError:
        return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ksaven", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    q = QuickstartConfig()
    p = sub.add_parser(
        "quickstart",
        help="the whole pipeline at a small scale: world, classifiers, savi and ksaven "
        "trained by imitation of the oracle, evaluation on the four splits",
    )
    p.add_argument("--cache", default=None, help=f"cache root (default ${CACHE_ENV}, else ~/.cache/ksaven)")
    p.add_argument(
        "--world-seed",
        "--seed",
        dest="world_seed",
        type=int,
        default=q.world_seed,
        help=f"the world's seed ({q.world_seed})",
    )
    p.add_argument("--num-houses", type=int, default=q.num_houses, help=f"houses in the world ({q.num_houses})")
    p.add_argument(
        "--num-episodes",
        type=int,
        default=q.num_episodes,
        help=f"episodes of each test split but SH/HS ({q.num_episodes})",
    )
    p.add_argument(
        "--sh-hs-episodes",
        type=int,
        default=q.sh_hs_episodes,
        help=f"episodes of SH/HS, the split of the learning check ({q.sh_hs_episodes})",
    )
    p.add_argument(
        "--stage0-frames",
        type=int,
        default=q.stage0_frames,
        help=f"stage-0 frames per agent, the oracle imitated ({q.stage0_frames}; 0: no stage 0)",
    )
    p.add_argument(
        "--stage0-epochs",
        type=int,
        default=q.stage0_epochs,
        help="passes over the collected frames after each stage-0 round (0: the stage-0 recipe's, 4 of 256 frames)",
    )
    p.add_argument(
        "--stage0-teacher-faces-goal",
        action=argparse.BooleanOptionalAction,
        default=q.stage0_teacher_faces_goal,
        help="stage 0's teacher plans to a heading that sees the goal, so its Stops are in view "
        f"({'on' if q.stage0_teacher_faces_goal else 'off'})",
    )
    p.add_argument(
        "--stage1-frames", type=int, default=q.stage1_frames, help=f"stage-1 frames per agent ({q.stage1_frames})"
    )
    p.add_argument(
        "--stage2-frames", type=int, default=q.stage2_frames, help=f"stage-2 frames per agent ({q.stage2_frames})"
    )
    p.add_argument(
        "--variant", action="append", help=f"an agent to train (repeatable; default {' and '.join(q.variants)})"
    )
    p.add_argument("--no-train", action="store_true", help="only the world and the random and oracle agents (seconds)")
    p.add_argument("--num-envs", type=int, default=q.eval_envs, help=f"evaluation episodes run at once ({q.eval_envs})")
    p.add_argument("--agent-seed", type=int, default=q.agent_seed, help="seed of the agents' sampled actions (0)")
    p.add_argument(
        "--temperature",
        type=float,
        default=q.temperature,
        help=f"the trained agents sample from softmax(logits / T) ({q.temperature:g}; 1: their own distribution)",
    )
    p.add_argument("--out", default=q.out_dir, help=f"where everything goes ({q.out_dir})")
    p.add_argument(
        "--workers",
        type=int,
        default=q.workers,
        help=f"processes that train the agents side by side and play the evaluation's runs ({q.workers}; 1: one "
        "after another in this process)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_quickstart)

    houses = sub.add_parser("houses", help="house worlds").add_subparsers(dest="what", required=True)
    p = houses.add_parser("build", help="build (or load) every house of the world")
    _common(p)
    p.add_argument("--force", action="store_true", help="regenerate houses that are already cached")
    p.set_defaults(func=cmd_houses_build)

    episodes = sub.add_parser("episodes", help="episode sets").add_subparsers(dest="what", required=True)
    p = episodes.add_parser("build", help="build the val and test episode sets")
    _common(p)
    _episode_options(p)
    p.add_argument("--split", action="append", help="a split to build (repeatable; default val and the four tests)")
    p.add_argument("--force", action="store_true", help="rebuild sets that are already cached")
    p.set_defaults(func=cmd_episodes_build)

    p = sub.add_parser("evaluate", help="evaluate agents on the test splits")
    _common(p)
    _episode_options(p)
    _eval_options(p, out=os.path.join("ksaven_runs", "evaluate"))
    p.add_argument(
        "--agent",
        action="append",
        help="random, oracle, or a training checkpoint (last.pt of recipes/stage1.py or stage2.py), as "
        "LABEL=PATH to name its row (e.g. 'ksaven shuffled=runs/b/last.pt'), LABEL=PATH1,PATH2,... for "
        "one row over several training seeds' checkpoints (mean and two-level interval over them), "
        "or mute:PATH for that agent with its audio zeroed (the control: what does it get from its "
        "ears?); repeatable; default random and oracle",
    )
    p.add_argument(
        "--greedy",
        action="store_true",
        help="trained agents take their most probable action (default: sampled, as the reference evaluation)",
    )
    p.add_argument(
        "--temperature",
        type=float,
        default=1.0,
        help="trained agents sample from softmax(logits / T) (default 1: their own distribution; the quickstart "
        "evaluates at the temperature its config names)",
    )
    p.add_argument(
        "--audio-checkpoint",
        default=None,
        help="the audio classifier of trained agents (default: the one their training config names)",
    )
    p.add_argument("--vision-checkpoint", default=None, help="the vision classifier of trained agents (likewise)")
    p.add_argument(
        "--split",
        action="append",
        help="SH/HS, SH/US, UH/HS or UH/US (repeatable; default all four); with --data, the root's splits "
        "(train, val, ...; default all)",
    )
    p.add_argument(
        "--data",
        default=None,
        help="soundspaces:ROOT (or soundspaces/mp3d:ROOT, soundspaces/replica:ROOT): evaluate on a SoundSpaces 1 "
        "data root instead of ksaven's houses (docs/soundspaces.md)",
    )
    p.add_argument(
        "--compare",
        nargs=2,
        action="append",
        metavar=("A", "B"),
        help="two of the agents: their paired difference A - B on the same episodes, per split, with its "
        "95%% interval, into comparison.md (repeatable)",
    )
    p.set_defaults(func=cmd_evaluate)

    kg = sub.add_parser("kg", help="the knowledge graph").add_subparsers(dest="what", required=True)
    p = kg.add_parser("build", help="build a graph from co-occurrence counts (ksaven houses or a CSV)")
    _common(p)
    p.add_argument("--houses", default="seen", help="seen, unseen or all houses of the world (seen)")
    p.add_argument("--csv", default=None, help="an annotation CSV (scene_id, region_id, region, object) instead")
    p.add_argument("--unit", default="rooms", help="count rooms holding an object (rooms) or instances")
    p.add_argument("--out", default=os.path.join("ksaven_runs", "kg"), help="where the triples go (ksaven_runs/kg)")
    p.set_defaults(func=cmd_kg_build)
    p = kg.add_parser("export", help="write the paper's graph as triples (CSV and JSONL)")
    p.add_argument("--out", default=os.path.join("ksaven_runs", "kg"), help="where the triples go (ksaven_runs/kg)")
    p.set_defaults(func=cmd_kg_export)
    p = kg.add_parser("plot", help="ISOMAP views of the node embeddings and adjacency, and the graph, as PNG")
    p.add_argument("--triples", default=None, help="a triples file to plot (default: the paper's graph)")
    p.add_argument("--glove", default=None, help="a GloVe-format text file (default: the shipped embeddings)")
    p.add_argument("--out", default=os.path.join("ksaven_runs", "kg"), help="where the PNGs go (ksaven_runs/kg)")
    p.set_defaults(func=cmd_kg_plot)

    render = sub.add_parser("render", help="figures of a house or of training runs").add_subparsers(
        dest="what", required=True
    )
    p = render.add_parser("curves", help="learning curves of training runs (their out_dir), as one PNG")
    p.add_argument("runs", nargs="+", help="out_dir of recipes/stage1.py or stage2.py runs")
    p.add_argument("--smooth", type=int, default=5, help="updates the training curves are averaged over (5)")
    p.add_argument("--out", default=os.path.join("ksaven_runs", "curves.png"), help="the PNG (ksaven_runs/curves.png)")
    p.set_defaults(func=cmd_render_curves)
    p = render.add_parser(
        "difficulty", help="success by geodesic distance, per split and agent, from `ksaven evaluate`'s output"
    )
    p.add_argument("results", help="the --out folder of a `ksaven evaluate` run")
    p.add_argument("--out", default=None, help="the PNG (default: <results>/success_by_distance.png)")
    p.set_defaults(func=cmd_render_difficulty)
    p = render.add_parser(
        "trajectories",
        help="agents' and the oracle's paths on the top-down map for chosen episodes, from `ksaven evaluate`'s output",
    )
    _common(p)
    _episode_options(p)
    p.add_argument(
        "results", help="the --out folder of a `ksaven evaluate` run (give it the same world and episode options)"
    )
    p.add_argument("--split", default=None, help="SH/HS, SH/US, UH/HS or UH/US (default: the results' only split)")
    p.add_argument(
        "--episode",
        type=int,
        action="append",
        help="an episode id to draw (repeatable; default the first 4 of the results)",
    )
    p.add_argument(
        "--agent",
        action="append",
        help="an agent folder of the results to draw (repeatable; default "
        "all but the oracle, whose path is drawn dashed)",
    )
    p.add_argument("--out", default=None, help="the PNG (default: <results>/trajectories_<split>.png)")
    p.set_defaults(func=cmd_render_trajectories)
    p = render.add_parser("map", help="a top-down map of a house: regions, walls, doors, objects")
    _common(p)
    p.add_argument("--house", required=True, help="house index or id (house_007)")
    p.add_argument("--out", default="map.png", help="the PNG to write (map.png)")
    p.set_defaults(func=cmd_render_map)
    p = render.add_parser("sound-map", help="received level and DRR over a house's grid for one sounding object")
    _common(p)
    p.add_argument("--house", required=True, help="house index or id (house_007)")
    p.add_argument("--object", required=True, help="object index in the house, or a category (its first instance)")
    p.add_argument("--heading", type=int, default=0, help="the listener's heading, 0-3 (0)")
    p.add_argument("--out", default="sound_map.png", help="the PNG to write (sound_map.png)")
    p.set_defaults(func=cmd_render_sound_map)

    views = sub.add_parser("views", help="rendered views").add_subparsers(dest="what", required=True)
    p = views.add_parser("build", help="render (or load) every view of the world's houses into the cache")
    _common(p)
    p.add_argument("--houses", default="all", help="seen, unseen or all (all)")
    p.set_defaults(func=cmd_views_build)

    dataset = sub.add_parser("dataset", help="pretraining data sets").add_subparsers(dest="what", required=True)
    p = dataset.add_parser("vision", help="the vision classifier's filtered multi-label image set")
    _common(p)
    p.add_argument("--protocol", default="strict", help="strict (seen houses) or paper (all houses)")
    p.add_argument("--out", default=os.path.join("ksaven_runs", "data", "vision.npz"), help="the .npz to write")
    p.set_defaults(func=cmd_dataset_vision)

    pretrain = sub.add_parser("pretrain", help="train the frozen perception").add_subparsers(dest="what", required=True)
    train = sub.add_parser("train", help="train an agent").add_subparsers(dest="what", required=True)
    for group, what, recipe, help_text in (
        (pretrain, "audio", "pretrain_audio", "the audio classifier (the same as recipes/pretrain_audio.py)"),
        (pretrain, "vision", "pretrain_vision", "the vision classifier (the same as recipes/pretrain_vision.py)"),
        (pretrain, "locator", "pretrain_locator", "the location predictor, offline (as recipes/pretrain_locator.py)"),
        (train, "stage0", "stage0", "stage 0 of an SMT agent: imitation of the oracle (as recipes/stage0.py)"),
        (train, "stage1", "stage1", "stage 1 of an SMT agent or a seq2seq baseline (as recipes/stage1.py)"),
        (train, "stage2", "stage2", "stage 2 of an SMT agent, from its stage-1 checkpoint (as recipes/stage2.py)"),
    ):
        p = group.add_parser(what, help=help_text)
        add_recipe_arguments(p, default_config=recipe)
        p.add_argument("--cache", default=None, help=f"cache root (default ${CACHE_ENV}, else ~/.cache/ksaven)")
        p.set_defaults(func=cmd_recipe)

    p = sub.add_parser("splits", help="list every split")
    p.add_argument("--num-houses", type=int, default=ontology.NUM_HOUSES, help="houses in the world (85)")
    p.set_defaults(func=cmd_splits)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    tune_allocator()
    if getattr(args, "cache", None):
        os.environ[CACHE_ENV] = str(Path(args.cache).expanduser().resolve())  # also seen by worker processes
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, IndexError) as exc:
        print(f"ksaven: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ksaven: interrupted; finished episodes are saved, run the same command again to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
