"""DD-PPO-style data parallel training: gradients averaged over ranks, weights in sync, a torchrun recipe run."""

import os
import subprocess
import sys
from pathlib import Path

import torch
import torch.distributed as dist
import torch.multiprocessing as mp

from ksaven.checkpoints import load_checkpoint
from ksaven.train import distributed

RECIPES = Path(__file__).resolve().parents[2] / "recipes"


def _average_on_rank(rank, init_file, out):
    dist.init_process_group("gloo", init_method=f"file://{init_file}", rank=rank, world_size=2)
    try:
        ctx = distributed.Context(rank, 2)
        torch.manual_seed(rank)  # different weights on each rank ...
        net = torch.nn.Linear(3, 2)
        distributed.broadcast_parameters(net, ctx)  # ... until rank 0's are broadcast
        net(torch.full((4, 3), float(rank + 1))).sum().backward()  # different data on each rank
        distributed.average_gradients(net.parameters(), ctx)
        torch.save(
            {"weight": net.weight.detach(), "grad": net.weight.grad, "stop": distributed.any_rank(rank == 1, ctx)},
            f"{out}/{rank}.pt",
        )
    finally:
        dist.destroy_process_group()


def test_gradients_are_averaged_and_weights_broadcast(tmp_path):
    mp.spawn(_average_on_rank, args=(str(tmp_path / "init"), str(tmp_path)), nprocs=2, join=True)
    r0, r1 = (torch.load(tmp_path / f"{r}.pt") for r in (0, 1))
    assert torch.equal(r0["weight"], r1["weight"])
    # d(sum of outputs)/dW = 4 x input per row: 4 on rank 0 and 8 on rank 1, mean 6
    assert torch.equal(r0["grad"], torch.full((2, 3), 6.0)) and torch.equal(r1["grad"], r0["grad"])
    assert r0["stop"] and r1["stop"]  # one rank's request stops both


def test_a_single_process_context_does_nothing():
    ctx = distributed.setup()
    assert not ctx.enabled and ctx.main
    net = torch.nn.Linear(2, 1)
    net(torch.ones(1, 2)).sum().backward()
    grad = net.weight.grad.clone()
    distributed.average_gradients(net.parameters(), ctx)
    assert torch.equal(net.weight.grad, grad) and distributed.gather("x", ctx) == ["x"]


def test_torchrun_trains_stage1_on_two_cpu_processes(tmp_path, fake_checkpoints):
    audio, vision = fake_checkpoints
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc-per-node",
            "2",
            str(RECIPES / "stage1.py"),
            f"out_dir={tmp_path}/run",
            f"audio_checkpoint={audio}",
            f"vision_checkpoint={vision}",
            "num_envs=2",
            "num_houses=6",
            "max_steps=8",
            "model.d_model=16",
            "model.location_width=4",
            "ppo.total_frames=64",
            "ppo.frames_per_batch=16",
            "ppo.eval_every=0",
            "ppo.logger=''",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    state = load_checkpoint(tmp_path / "run" / "last.pt", "ppo")
    assert state["world_size"] == 2 and state["frames"] == 64 and state["updates"] == 2  # 2 x 16 frames an update
    ranks = state["collection"]["ranks"]
    assert len(ranks) == 2
    ids = [r["env"]["task"]["arrays"]["episode_ids"] for r in ranks]
    assert not torch.equal(ids[0], ids[1]), "each rank runs its own episodes"
