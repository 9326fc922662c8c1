"""Training throughput of stage 1 and stage 2 of ``savi`` and ``ksaven``: frames/s of the whole PPO loop
(collection + GAE + update) on the real env pipeline, where the time goes (env, transforms, policy
inference, GAE, update), the same network's forward + backward frames/s on synthetic inputs of the same
shapes, and the bytes stored per collected frame: what the PPO epochs keep
(``ksaven.train.rollout.compact_rollout``: the root keys, the stage-2 memory as one entry a step), and, for
comparison, the collector's batch before it (root and "next", the whole memory each step read), which
lives until GAE has run.

Targets (the training issue): the pipeline reaches at least 50% of the model-only rate in stage 1 and 80% in
stage 2; under 100 KB stored per frame in stage 2. Untrained classifier checkpoints stand in for the
pretrained ones (the cost is the same). Policy inference is timed by replaying a collected batch through the
policy; the transforms' share is the difference between the env with and without them (both stepped with
random actions); the env's share is the rest of the collection time. The rate of collection alone (env,
transforms and policy inference, nothing trained) bounds the ratio: it is what the pipeline would reach
with an update that cost nothing.

    python benchmarks/train_throughput.py [--variants savi ksaven] [--stages 1 2] [--envs 16] [--frames 1600]
                                          [--d-model 64] [--memory 150] [--workers 1]
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from pathlib import Path

import torch

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.modules.resnet import resnet18
from ksaven.modules.variants import variant as variant_spec
from ksaven.runtime import tune_allocator
from ksaven.sensors import default_sensors
from ksaven.sensors.vision import ViewCache
from ksaven.train.env import frozen_copy, make_agent_env
from ksaven.train.policy import build_network, make_actor_critic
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


def model_only(variant: str, d_model: int, n: int, memory: int) -> float:
    """Forward + backward frames/s of the network on synthetic inputs of the pipeline's shapes (``n`` frames,
    a PPO minibatch), with a scene memory of ``memory`` entries when ``memory`` > 1."""
    net = build_network(variant, d_model=d_model, heads=4)
    x = dict(
        rgb=torch.randint(0, 256, (n, 3, 64, 64), dtype=torch.uint8),
        depth=torch.rand(n, 1, 64, 64),
        spectrogram=torch.randn(n, 3, 65, 26),
        silent=torch.zeros(n, 1, dtype=torch.bool),
        pose=torch.randn(n, 4),
        audio_belief=torch.softmax(torch.randn(n, 21), -1),
        prev_action=torch.randint(0, 4, (n,)),
        prev_location=torch.randn(n, 2),
        prev_pose=torch.randn(n, 4),
        is_init=torch.zeros(n, 1, dtype=torch.bool),
        vision_scores=torch.rand(n, 45) if net.spec.gen_v else None,
    )
    if memory > 1:
        x["memory"] = torch.randn(n, memory, net.spec.entry_dim).half()
        x["memory_mask"] = torch.ones(n, memory, dtype=torch.bool)
    opt = torch.optim.Adam(net.parameters())
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        out = net(**x)
        (out.logits.logsumexp(-1).mean() + out.value.mean() + out.location_hat.mean()).backward()
        opt.step()
        opt.zero_grad()
        best = min(best, time.perf_counter() - start)
    return n / best


def env_rate(make_env, steps: int) -> float:
    """Frames/s of ``make_env()`` stepped with uniformly random actions (no policy)."""
    env = make_env()
    td = env.reset()
    n = env.batch_size[0]
    start = time.perf_counter()
    for _ in range(steps):
        td.set(keys.ACTION, torch.randint(0, 4, (n,)))
        _, td = env.step_and_maybe_reset(td)
    return steps * n / (time.perf_counter() - start)


def collected_batch(make_env, net, memory_size: int, frames: int):
    """One batch of ``frames`` frames (an update's) collected by ``net``'s policy, and that policy."""
    from torchrl.collectors import Collector

    modules = make_actor_critic(net, memory_size)
    collector = Collector(
        make_env(), modules.policy, frames_per_batch=frames, total_frames=frames, auto_register_policy_transforms=False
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
        start = time.perf_counter()
        for td in inputs:
            policy(td)
    return (time.perf_counter() - start) / batch.numel()


def run(args, variant: str, stage: int, audio, vision, world, root: Path) -> dict:
    memory = args.memory if stage == 2 else 1
    net = build_network(variant, d_model=args.d_model, heads=4)
    entry = net.spec.entry_dim
    if stage == 2:
        freeze_for_stage2(net)
    spec = variant_spec(variant)
    make_env = functools.partial(
        make_agent_env,
        args.envs // args.workers,
        audio_checkpoint=audio,
        vision_checkpoint=vision if spec.gen_v else None,
        world=world,
        memory=(memory, entry) if stage == 2 else None,
        gen_v=frozen_copy(net.entry.gen_v) if stage == 2 else None,
    )
    base = functools.partial(SemanticAudioVisualNavEnv, args.envs, world=world, sensors=default_sensors())
    steps = max(20, args.frames // args.envs // 2)
    if args.workers == 1:
        env_only, with_transforms = env_rate(base, steps), env_rate(make_env, steps)
    config = PPOConfig(
        total_frames=args.frames * args.updates,
        frames_per_batch=args.frames,
        epochs=args.epochs,
        minibatches=args.minibatches,
        eval_every=0,
        logger="",
        collector_workers=args.workers,
    )
    summary = train_ppo(
        net, make_env, config, root / f"{variant}-{stage}", progress=False, memory_size=memory, stage=stage
    )
    per_frame = {k: summary[f"time/{k}_s"] / args.frames for k in ("collect", "gae", "update")}
    batch, policy = collected_batch(
        make_env, build_network(variant, d_model=args.d_model, heads=4), memory, args.frames // args.workers
    )
    if args.workers == 1:
        policy_s = policy_seconds_per_frame(batch, policy)
        transforms_s = max(1 / with_transforms - 1 / env_only, 0.0)  # both with random actions
        env_s = max(per_frame["collect"] - policy_s - transforms_s, 0.0)  # the rest of the collection
        split = {"env": env_s, "transforms": transforms_s, "policy inference": policy_s}
    else:  # the workers' env, transforms and policy run in parallel: only the wall time of collection is known
        split = {f"collection ({args.workers} workers)": per_frame["collect"]}
    return {
        "variant": variant,
        "stage": stage,
        "memory": memory,
        "pipeline": summary["time/frames_per_s"],
        "model": model_only(variant, args.d_model, args.frames // args.minibatches, memory),
        "split": {**split, "GAE": per_frame["gae"], "update": per_frame["update"]},
        "collect_s": per_frame["collect"],
        "bytes": stored_bytes(batch) / batch.numel(),
        "collected_bytes": batch.bytes() / batch.numel(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", nargs="+", default=["savi", "ksaven"])
    parser.add_argument("--stages", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--frames", type=int, default=1600, help="frames per update")
    parser.add_argument("--updates", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--minibatches", type=int, default=2)
    parser.add_argument("--d-model", type=int, default=64)
    parser.add_argument("--houses", type=int, default=12)
    parser.add_argument("--memory", type=int, default=150, help="the stage-2 memory size")
    parser.add_argument("--workers", type=int, default=1, help="collector processes (ppo.collector_workers)")
    args = parser.parse_args()
    tune_allocator()
    torch.manual_seed(0)
    print(
        f"{args.envs} envs, {args.frames} frames an update, {args.epochs} epochs x {args.minibatches} minibatches, "
        f"d_model {args.d_model}, stage-2 memory {args.memory}, {torch.get_num_threads()} threads, "
        f"{args.workers} collector worker(s)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        audio, vision = checkpoints(Path(tmp))
        world = World(num_houses=args.houses)
        cache = ViewCache()
        for index in world.house_indices("seen"):  # render the training houses' views before timing
            cache.views(world.house(index))
        for variant in args.variants:
            for stage in args.stages:
                r = run(args, variant, stage, audio, vision, world, Path(tmp))
                target = 50 if stage == 1 else 80
                total = sum(r["split"].values())
                split = ", ".join(f"{k} {100 * v / total:.0f}%" for k, v in r["split"].items())
                print(f"{variant}, stage {stage} (memory {r['memory']}):")
                print(
                    f"  pipeline {r['pipeline']:.0f} frames/s; model only (forward + backward) {r['model']:.0f} "
                    f"frames/s; ratio {100 * r['pipeline'] / r['model']:.0f}% (target >= {target}%)"
                )
                collection = 1 / r["collect_s"]
                print(
                    f"  collection alone {collection:.0f} frames/s: with an update that cost nothing the ratio would "
                    f"be {100 * collection / r['model']:.0f}%"
                )
                print(f"  where the time goes: {split}")
                print(
                    f"  stored per collected frame: {r['bytes'] / 1024:.0f} KB (target < 100 KB in stage 2); "
                    f"the collector's batch before GAE: {r['collected_bytes'] / 1024:.0f} KB"
                )


if __name__ == "__main__":
    main()
