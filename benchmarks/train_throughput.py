"""Training throughput of stage 1 and stage 2 of ``savi`` and ``ksaven``: frames/s of the whole PPO loop
(collection + GAE + update) on the real env pipeline against the floor of a frame's work measured in the
same run, where the time goes, and the bytes stored per collected frame.

The floor is the sum of four costs per frame, each measured alone: the env stepped with random actions of a
fixed seed (its sensors, the per-view vision scores among them; warmed up for an update's steps first), the
frozen perception (the pipeline's transforms: spectrogram, classifiers, GEN^v, norms: the same actions and
episodes through the whole pipeline, less the env alone), policy inference (a collected batch replayed
through the policy), and the update at the network's model-only rate (forward + backward on a minibatch of
the collected frames, ``epochs`` passes). The
fraction is the whole loop's rate (its last update's collection, GAE and update: the steady state, after
the first batches have filled the sound caches) over 1 / floor: what is left is glue (TorchRL's collector and
tensordicts, GAE, the loss's bookkeeping, logging). Target: at least 0.8 in both stages.

``--vision-scores per_view per_step`` measures the GEN^v variants both ways side by side: the vision
classifier's scores (and in stage 2 the frozen GEN^v's output) computed once per view of a house (sensors, the
default; their tables are computed before timing, like the views) or per step in the pipeline
(``ClassifierScores`` and ``GraphEmbedding``).

Bytes per frame: what the PPO epochs keep (``ksaven.train.rollout.compact_rollout``: the root keys, the
stage-2 memory as one entry a step), and the collector's batch before it (root and "next", the whole memory
each step read), which lives until GAE has run. Target: under 100 KB stored per frame in stage 2. Untrained
classifier checkpoints stand in for the pretrained ones (the cost is the same).

    python benchmarks/train_throughput.py [--variants savi ksaven] [--stages 1 2] [--envs 16] [--frames 1600]
                                          [--d-model 64] [--heads 4] [--memory 150] [--workers 1] [--device cpu]
                                          [--vision-scores per_view per_step]
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from pathlib import Path

import torch
from torchrl.collectors import Collector

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.modules.resnet import resnet18
from ksaven.modules.variants import variant as variant_spec
from ksaven.runtime import tune_allocator
from ksaven.sensors.view_features import ViewFeatureSensor
from ksaven.sensors.vision import ViewCache
from ksaven.train.env import VISION_SCORES, agent_sensors, frozen_copy, make_agent_env
from ksaven.train.policy import build_network, make_actor_critic, network_step
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.train.rollout import compact_rollout
from ksaven.train.stage2 import freeze_for_stage2
from ksaven.world import World


def checkpoints(root: Path) -> tuple[Path, Path]:
    out = []
    for kind, n, stem, width in (("audio_classifier", 21, "image", 32), ("vision_classifier", 45, "image", 16)):
        net = resnet18(3, n, width=width, stem=stem)
        cfg = {
            "in_channels": 3,
            "num_outputs": n,
            "width": width,
            "stem": stem,
            "output": "softmax" if n == 21 else "sigmoid",
        }
        if n == 21:  # the input statistics recipes/pretrain_audio.py stores
            cfg.update(mean=[8.87, 8.87, 0.001], std=[5.03, 5.03, 0.043])
        out.append(save_checkpoint(root / f"{kind}.pt", {"model": net.state_dict(), "model_config": cfg}, kind))
    return tuple(out)


def clock() -> float:
    """``time.perf_counter()`` after the GPU's queued work, if there is a GPU (its kernels run asynchronously)."""
    if torch.cuda.is_available():
        torch.cuda.synchronize()
    return time.perf_counter()


def model_only(net, batch, n: int, memory: int) -> float:
    """Forward + backward frames/s of ``net``'s step (the keyed parts the PPO loss runs) on ``n`` frames of a
    collected batch (a PPO minibatch), with a scene memory of ``memory`` entries when ``memory`` > 1."""
    step = network_step(net, memory)
    frames = batch.reshape(-1)[:n].exclude(keys.NEXT).clone()
    opt = torch.optim.Adam([p for p in net.parameters() if p.requires_grad])
    best = float("inf")
    for _ in range(3):
        start = clock()
        out = step(frames.clone())
        loss = out.get(keys.LOGITS).logsumexp(-1).mean() + out.get(keys.VALUE_ESTIMATE).mean()
        (loss + out.get(keys.LOCATION_ESTIMATE).mean()).backward()
        opt.step()
        opt.zero_grad()
        best = min(best, clock() - start)
    return n / best


def seconds_per_frame(env, steps: int, warmup: int) -> float:
    """Seconds per frame of ``env`` stepped with uniformly random actions of a fixed seed (no policy), after
    ``warmup`` steps that fill its sound and impulse-response caches as a run's first batches do."""
    generator = torch.Generator().manual_seed(0)
    td = env.reset()
    n = env.batch_size[0]
    for i in range(warmup + steps):
        if i == warmup:
            start = clock()
        td.set(keys.ACTION, torch.randint(0, 4, (n,), generator=generator).to(td.device))
        _, td = env.step_and_maybe_reset(td)
    return (clock() - start) / (steps * n)


def view_tables(make_env, world) -> float:
    """Compute the per-view feature tables of the training houses (as the views are rendered before timing);
    returns the seconds it took (0 when the env has none, or they were on disk)."""
    sensors = [s for s in make_env().base_env.task.sensors if isinstance(s, ViewFeatureSensor)]
    start = clock()
    for sensor in sensors:
        for index in world.house_indices("seen"):
            sensor.table(world.house(index))
    return clock() - start


def collected_batch(make_env, net, memory_size: int, frames: int):
    """One batch of ``frames`` frames (an update's) collected by ``net``'s policy (on the device ``net`` is on),
    and that policy."""
    modules = make_actor_critic(net, memory_size)
    device = next(net.parameters()).device
    devices = {} if device.type == "cpu" else dict(policy_device=device, storing_device=device)
    collector = Collector(
        make_env(),
        modules.policy,
        frames_per_batch=frames,
        total_frames=frames,
        auto_register_policy_transforms=False,
        **devices,
    )
    batch = next(iter(collector))
    collector.shutdown()
    return batch, modules.policy


def stored_bytes(batch) -> int:
    """Bytes of what the PPO epochs keep of ``batch``."""
    frames, window = compact_rollout(batch)
    return frames.bytes() + (0 if window is None else window.numel() * window.element_size())


def policy_seconds_per_frame(batch, policy) -> float:
    """Inference time of ``policy`` per frame, replayed on the root observations of a collected batch."""
    inputs = [batch[:, t].exclude(keys.NEXT).clone() for t in range(batch.shape[1])]
    with torch.no_grad():
        start = clock()
        for td in inputs:
            policy(td)
    return (clock() - start) / batch.numel()


def run(args, variant: str, stage: int, vision_scores: str, audio, vision, world, root: Path) -> dict:
    memory = args.memory if stage == 2 else 1
    net = build_network(variant, d_model=args.d_model, heads=args.heads)
    entry = net.spec.entry_dim
    if stage == 2:
        freeze_for_stage2(net)
    spec = variant_spec(variant)
    vision = vision if spec.gen_v else None
    gen_v = frozen_copy(net.entry.gen_v) if stage == 2 else None
    make_env = functools.partial(
        make_agent_env,
        args.envs // args.workers,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        memory=(memory, entry) if stage == 2 else None,
        gen_v=gen_v,
        vision_scores=vision_scores,
        device=args.device,
    )
    tables_s = view_tables(make_env, world)
    sensors = functools.partial(agent_sensors, vision_checkpoint=vision, vision_scores=vision_scores, gen_v=gen_v)
    base = functools.partial(SemanticAudioVisualNavEnv, args.envs, world=world, sensors=sensors())
    steps = max(20, args.frames // args.envs)  # an update's steps
    config = PPOConfig(
        total_frames=args.frames * args.updates,
        frames_per_batch=args.frames,
        epochs=args.epochs,
        minibatches=args.minibatches,
        eval_every=0,
        logger="",
        device=args.device,
        collector_workers=args.workers,
    )
    summary = train_ppo(
        net,
        make_env,
        config,
        root / f"{variant}-{stage}-{vision_scores}",
        progress=False,
        memory_size=memory,
        stage=stage,
    )
    per_frame = {k: summary[f"time/{k}_s"] / args.frames for k in ("collect", "gae", "update")}
    fresh = build_network(variant, d_model=args.d_model, heads=args.heads).to(args.device)
    batch, policy = collected_batch(make_env, fresh, memory, args.frames // args.workers)
    model = model_only(net, batch, args.frames // args.minibatches, memory)
    floor = {
        "env": (env_s := seconds_per_frame(base(), steps, warmup=steps)),
        # the same actions and episodes through the whole pipeline: the difference is the transforms' work
        "perception": max(seconds_per_frame(make_env(), steps, warmup=steps) - env_s, 0.0),
        "policy inference": policy_seconds_per_frame(batch, policy),
        "update": args.epochs / model,
    }
    pipeline = 1 / sum(per_frame.values())  # the last update's collection, GAE and update: the steady state
    return {
        "variant": variant,
        "stage": stage,
        "vision_scores": vision_scores if spec.gen_v else "",
        "memory": memory,
        "pipeline": pipeline,
        "run": summary["time/frames_per_s"],
        "model": model,
        "floor": floor,
        "fraction": pipeline * sum(floor.values()),
        "loop": {"collection": per_frame["collect"], "GAE": per_frame["gae"], "update": per_frame["update"]},
        "tables_s": tables_s,
        "bytes": stored_bytes(batch) / batch.numel(),
        "collected_bytes": batch.bytes() / batch.numel(),
    }


def report(r: dict) -> None:
    how = f", vision scores {r['vision_scores']}" if r["vision_scores"] else ""
    print(f"{r['variant']}, stage {r['stage']} (memory {r['memory']}{how}):")
    floor = sum(r["floor"].values())
    parts = ", ".join(f"{k} {1e3 * v:.2f}" for k, v in r["floor"].items())
    print(
        f"  whole loop {r['pipeline']:.0f} frames/s; floor {1 / floor:.0f} frames/s ({parts} ms/frame); "
        f"fraction {r['fraction']:.2f} (target >= 0.8)"
    )
    loop = ", ".join(f"{k} {1e3 * v:.2f}" for k, v in r["loop"].items())
    print(
        f"  the loop's time: {loop} ms/frame (the last update); the whole run, start-up included, "
        f"{r['run']:.0f} frames/s; model only (forward + backward) {r['model']:.0f} frames/s"
    )
    if r["tables_s"]:
        print(f"  per-view tables of the training houses computed before timing in {r['tables_s']:.1f} s")
    print(
        f"  stored per collected frame: {r['bytes'] / 1024:.0f} KB (target < 100 KB in stage 2); "
        f"the collector's batch before GAE: {r['collected_bytes'] / 1024:.0f} KB"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", nargs="+", default=["savi", "ksaven"])
    parser.add_argument("--stages", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--frames", type=int, default=1600, help="frames per update")
    parser.add_argument("--updates", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--minibatches", type=int, default=2)
    parser.add_argument("--d-model", type=int, default=64, help="the SMT's width (the paper: 256)")
    parser.add_argument("--heads", type=int, default=4, help="attention heads (the paper: 8)")
    parser.add_argument("--device", default="cpu", help="where the network trains and the transforms run (cuda)")
    parser.add_argument("--houses", type=int, default=12)
    parser.add_argument("--memory", type=int, default=150, help="the stage-2 memory size")
    parser.add_argument("--workers", type=int, default=1, help="collector processes (ppo.collector_workers)")
    parser.add_argument(
        "--vision-scores",
        nargs="+",
        default=["per_view"],
        choices=VISION_SCORES,
        help="where the GEN^v variants' vision scores are computed; both: measured side by side",
    )
    args = parser.parse_args()
    tune_allocator()
    torch.manual_seed(0)
    print(
        f"{args.envs} envs, {args.frames} frames an update, {args.epochs} epochs x {args.minibatches} minibatches, "
        f"d_model {args.d_model}, {args.heads} heads, stage-2 memory {args.memory}, {torch.get_num_threads()} "
        f"threads, {args.workers} collector worker(s), device {args.device}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        audio, vision = checkpoints(Path(tmp))
        world = World(num_houses=args.houses)
        cache = ViewCache()
        for index in world.house_indices("seen"):  # render the training houses' views before timing
            cache.views(world.house(index))
        results = []
        for variant in args.variants:
            for stage in args.stages:
                for vision_scores in args.vision_scores if variant_spec(variant).gen_v else args.vision_scores[:1]:
                    results.append(run(args, variant, stage, vision_scores, audio, vision, world, Path(tmp)))
                    report(results[-1])
        print(
            "\n| variant | stage | vision scores | whole loop frames/s | floor frames/s | fraction | "
            "model only frames/s | KB stored / frame |\n|---|---:|---|---:|---:|---:|---:|---:|"
        )
        for r in results:
            print(
                f"| {r['variant']} | {r['stage']} | {r['vision_scores'] or '-'} | {r['pipeline']:.0f} | "
                f"{1 / sum(r['floor'].values()):.0f} | {r['fraction']:.2f} | {r['model']:.0f} | {r['bytes'] / 1024:.0f} |"
            )
        for stage in args.stages:  # the two vision-score paths of a variant, side by side
            for variant in args.variants:
                rates = {
                    r["vision_scores"]: r["pipeline"] for r in results if (r["variant"], r["stage"]) == (variant, stage)
                }
                if {"per_view", "per_step"} <= set(rates):
                    print(
                        f"{variant}, stage {stage}: per-view vision scores {rates['per_view']:.0f} frames/s, "
                        f"per-step {rates['per_step']:.0f}: {rates['per_view'] / rates['per_step']:.2f}x"
                    )


if __name__ == "__main__":
    main()
