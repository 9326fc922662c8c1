"""How much of the goal's position does one spectrogram carry? A location predictor (the agents' own
``LocationPredictor``) trained offline on the audio classifier's data set against each of three targets, as
unit directions in the agent's frame:

- ``goal``: towards the sounding object (the paper's target, as a direction);
- ``path``: towards the node 3 m along the shortest path to the goal's viewpoints;
- ``door``: towards the first node of the shortest path in another room (the door the sound comes through;
  the goal itself when it is in the agent's room).

Printed per target, at the epoch of best seen-house validation R²: R² against predicting the mean, the mean
cosine between prediction and target, and the share within 45°, on seen (val) and unseen (test) houses. A
target much easier to hear than ``goal`` would be worth training the predictor on.

    python benchmarks/locator_targets.py [--run-dir ksaven_runs/quickstart] [--num-houses 24] [--epochs 10]

``--run-dir`` holds ``pretrain_audio/`` (its ``data/`` and ``best.pt``, for the input normalisation), as
``ksaven quickstart`` or ``recipes/pretrain_audio.py`` leave it; ``--num-houses`` and ``--world-seed`` must be
the world it was generated in.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from ksaven import keys
from ksaven.modules.location import LocationPredictor
from ksaven.quickstart import QuickstartConfig
from ksaven.sensors.state import to_frame
from ksaven.transforms import ClassifierScores
from ksaven.world import World

TARGETS = ("goal", "path", "door")
LOOKAHEAD = 3  # nodes (metres) along the path for the ``path`` target


def target_point(house, obj: int, node: int, target: str) -> np.ndarray:
    """The point (metres, world frame) ``target`` names for an agent at ``node`` hearing object ``obj``."""
    goal = house.objects[obj].center[:2]
    if target == "goal":
        return goal
    nav = house.nav
    dist = nav.distance_to(house.viewpoints(obj))
    room = house.room_of_node(np.array([node]))[0]
    for step in range(1, int(dist[node]) + 1):
        node = next(m for m in nav.neighbors[node] if m >= 0 and dist[m] == dist[node] - 1)
        if target == "path" and step >= LOOKAHEAD:
            return nav.positions[node]
        if target == "door" and house.room_of_node(np.array([node]))[0] != room:
            return nav.positions[node]
    return goal


def load_set(world: World, directory: Path) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    shards = sorted(directory.glob("shard_*"))
    if not shards:
        raise SystemExit(f"no shards under {directory}: run recipes/pretrain_audio.py (or ksaven quickstart) first")
    spectrograms, targets = [], {t: [] for t in TARGETS}
    for shard in shards:
        spectrograms.append(np.load(shard / "spectrograms.npy"))
        for house_index, obj, node, heading, *_ in np.load(shard / "info.npy"):
            house = world.house(int(house_index))
            for t in TARGETS:
                offset = target_point(house, int(obj), int(node), t) - house.nav.positions[int(node)]
                v = to_frame(offset[None], np.array([int(heading)]))[0]
                targets[t].append(v / max(float(np.linalg.norm(v)), 1e-6))
    x = torch.from_numpy(np.concatenate(spectrograms).astype(np.float32))
    return x, {t: torch.tensor(np.array(v), dtype=torch.float32) for t, v in targets.items()}


def score(net: LocationPredictor, x: torch.Tensor, y: torch.Tensor) -> dict[str, float]:
    net.eval()
    with torch.no_grad():
        out = torch.cat([net(x[i : i + 256])[0] for i in range(0, len(x), 256)])
    net.train()
    mse = ((out - y) ** 2).sum(-1).mean()
    var = ((y - y.mean(0)) ** 2).sum(-1).mean()
    cos = torch.nn.functional.cosine_similarity(out, y, dim=-1)
    return {"R2": float(1 - mse / var), "cos": float(cos.mean()), "within45": float((cos > 2**-0.5).float().mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run-dir", type=Path, default=Path("ksaven_runs/quickstart"))
    parser.add_argument("--num-houses", type=int, default=QuickstartConfig.num_houses, help="the run's world")
    parser.add_argument("--world-seed", type=int, default=0)
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    audio_dir = args.run_dir / "pretrain_audio"
    world = World(args.world_seed, args.num_houses)
    norm = ClassifierScores(audio_dir / "best.pt", keys.SPECTROGRAM, keys.AUDIO_SCORES)
    data = {}
    for name in ("train", "val", "test"):
        x, y = load_set(world, audio_dir / "data" / name)
        data[name] = ((x - norm.mean.float()) / norm.std.float(), y)
    print(
        f"{len(data['train'][0])} training spectrograms, {len(data['val'][0])} val (seen houses), "
        f"{len(data['test'][0])} test (unseen houses)"
    )
    print("| target | best epoch | val R² | val cos | val within 45° | test R² | test cos | test within 45° |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for target in TARGETS:
        torch.manual_seed(args.seed)
        net = LocationPredictor(16)
        optimiser = torch.optim.Adam(net.parameters(), 1e-3)
        x, y = data["train"][0], data["train"][1][target]
        best, start = None, time.time()
        for epoch in range(args.epochs):
            for idx in torch.randperm(len(x)).split(128):
                loss = ((net(x[idx])[0] - y[idx]) ** 2).sum(-1).mean()
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
            val = score(net, data["val"][0], data["val"][1][target])
            if best is None or val["R2"] > best[1]["R2"]:
                best = (epoch + 1, val, score(net, data["test"][0], data["test"][1][target]))
        epoch, val, test = best
        cells = [f"{d[k]:.3f}" for d in (val, test) for k in ("R2", "cos", "within45")]
        print(f"| {target} | {epoch} | " + " | ".join(cells[:3]) + " | " + " | ".join(cells[3:]) + " |", flush=True)
    print(f"({time.time() - start:.0f} s for the last target)")


if __name__ == "__main__":
    main()
