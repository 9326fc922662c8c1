"""Stage-1 training throughput: frames/s of the whole PPO loop (collection + update) on the real env
pipeline, beside the same network's forward + backward frames/s on synthetic inputs of the same shapes.

Target (the training issue): the pipeline reaches at least 50% of the model-only rate in stage 1.
It also prints the bytes a rollout stores per collected frame, in stage 1 and with a stage-2 memory of
``--memory`` entries (target of the training issue: under 100 KB in stage 2). Untrained classifier
checkpoints stand in for the pretrained ones (the cost is the same).

    python benchmarks/train_throughput.py [--variant ksaven] [--envs 4] [--frames 1200] [--d-model 64] [--memory 150]
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from pathlib import Path

import torch

from ksaven.checkpoints import save_checkpoint
from ksaven.modules.resnet import resnet18
from ksaven.runtime import tune_allocator
from ksaven.train.env import make_agent_env
from ksaven.train.policy import build_network, make_actor_critic
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.world import World


def checkpoints(root: Path) -> tuple[Path, Path]:
    out = []
    for kind, n, stem, width in (("audio_classifier", 21, "image", 32), ("vision_classifier", 45, "image", 16)):
        net = resnet18(3, n, width=width, stem=stem)
        cfg = {"in_channels": 3, "num_outputs": n, "width": width, "stem": stem,
               "output": "softmax" if n == 21 else "sigmoid"}  # fmt: skip
        out.append(save_checkpoint(root / f"{kind}.pt", {"model": net.state_dict(), "model_config": cfg}, kind))
    return tuple(out)


def model_only(args) -> float:
    """Forward + backward frames/s of the network on synthetic inputs (PPO's minibatch size)."""
    net = build_network(args.variant, d_model=args.d_model, heads=4)
    modules = make_actor_critic(net)
    n = args.frames // 2
    x = dict(
        rgb=torch.randint(0, 256, (n, 3, 128, 128), dtype=torch.uint8), depth=torch.rand(n, 1, 128, 128),
        spectrogram=torch.randn(n, 3, 65, 26), silent=torch.zeros(n, 1, dtype=torch.bool), pose=torch.randn(n, 4),
        audio_belief=torch.softmax(torch.randn(n, 21), -1), prev_action=torch.randint(0, 4, (n,)),
        prev_location=torch.randn(n, 2), prev_pose=torch.randn(n, 4), is_init=torch.zeros(n, 1, dtype=torch.bool),
        vision_scores=torch.rand(n, 45) if net.spec.gen_v else None,
    )  # fmt: skip
    opt = torch.optim.Adam(net.parameters())
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        out = net(**x)
        (out.logits.logsumexp(-1).mean() + out.value.mean()).backward()
        opt.step()
        opt.zero_grad()
        best = min(best, time.perf_counter() - start)
    del modules
    return n / best


def bytes_per_frame(make_env, net, memory_size: int) -> float:
    """Bytes of one collected batch (root and "next", every key) over its frames."""
    from torchrl.collectors import Collector

    modules = make_actor_critic(net, memory_size)
    collector = Collector(make_env(), modules.policy, frames_per_batch=32, total_frames=32,
                          auto_register_policy_transforms=False)  # fmt: skip
    batch = next(iter(collector))
    collector.shutdown()
    return batch.bytes() / batch.numel()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", default="ksaven")
    parser.add_argument("--envs", type=int, default=4)
    parser.add_argument("--frames", type=int, default=1200, help="frames per update")
    parser.add_argument("--updates", type=int, default=3)
    parser.add_argument("--d-model", type=int, default=64)
    parser.add_argument("--houses", type=int, default=12)
    parser.add_argument("--memory", type=int, default=150, help="stage-2 memory size for the bytes per frame")
    args = parser.parse_args()
    tune_allocator()
    torch.manual_seed(0)
    with tempfile.TemporaryDirectory() as tmp:
        audio, vision = checkpoints(Path(tmp))
        world = World(num_houses=args.houses)
        make_env = functools.partial(make_agent_env, args.envs, audio_checkpoint=audio, vision_checkpoint=vision,
                                     world=world)  # fmt: skip
        from ksaven.sensors.vision import ViewCache

        cache = ViewCache()
        for index in world.house_indices("seen"):  # render the training houses' views before timing
            cache.views(world.house(index))
        net = build_network(args.variant, d_model=args.d_model, heads=4)
        config = PPOConfig(total_frames=args.frames * args.updates, frames_per_batch=args.frames, logger="")
        start = time.perf_counter()
        summary = train_ppo(net, make_env, config, Path(tmp) / "run", progress=False)
        seconds = time.perf_counter() - start
        stage1_bytes = bytes_per_frame(make_env, build_network(args.variant, d_model=args.d_model, heads=4), 1)
        net2 = build_network(args.variant, d_model=args.d_model, heads=4)
        make_env2 = functools.partial(make_env, memory=(args.memory, net2.spec.entry_dim))
        stage2_bytes = bytes_per_frame(make_env2, net2, args.memory)
    pipeline = summary["frames"] / seconds
    update = summary["time/update_s"]
    model = model_only(args)
    print(f"{args.variant}, stage 1, {args.envs} envs, d_model {args.d_model}, {torch.get_num_threads()} threads")
    print(f"  pipeline: {pipeline:.0f} frames/s over {summary['frames']} frames ({seconds:.1f} s); "
          f"last update {update:.1f} s of {args.frames / pipeline:.1f} s per batch")
    print(f"  model only (forward + backward, synthetic inputs): {model:.0f} frames/s")
    print(f"  pipeline / model-only: {100 * pipeline / model:.0f}% (target >= 50%)")
    print(f"  stored per collected frame: stage 1 {stage1_bytes / 1024:.0f} KB, stage 2 with memory {args.memory} "
          f"{stage2_bytes / 1024:.0f} KB (target < 100 KB in stage 2)")


if __name__ == "__main__":
    main()
