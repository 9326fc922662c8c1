"""Does what the agent hears lead to the goal? A scripted listener against the random walk, on the same episodes.

The listener turns towards the louder ear (the interaural level difference: the mean of the left minus the
right log-mel channel of the spectrogram the policies read) when it exceeds ``--threshold``, and moves forward
otherwise; while the sound is off, and on a ``--noise`` share of steps (to get off walls), it moves at random
like the random walk. Both agents are given the random walk's automatic Stop on a viewpoint (the privileged
``at_viewpoint``, as the paper's random baseline), so the difference between them is what the direction of
the sound is worth to navigation, with stopping taken out. A diagnostic, not an agent of the tables: it
reads a privileged key to stop.

If the listener beats the random walk by far and a trained agent does not, what the sound carries is not
what holds the agent back; learning to use it, and to stop, within the frame budget is.

    python benchmarks/hearing_baseline.py [--split SH/HS] [--episodes 100] [--houses 24] [--threshold 0.05]
                                          [--noise 0.2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from ksaven import keys
from ksaven.evaluate.agents import RandomWalkAgent, counter_uniform
from ksaven.evaluate.evaluator import evaluate
from ksaven.evaluate.tables import compare, summarize
from ksaven.quickstart import QuickstartConfig
from ksaven.sensors import AudioSensor, EpisodeIdSensor, OracleSensor, PoseSensor
from ksaven.transforms import BinauralSpectrogram
from ksaven.world import World, load_or_build_episode_set
from ksaven.world.navigation import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT


class Listener(TensorDictModuleBase):
    """Turns towards the louder ear, else forward; random moves while silent and on ``noise`` of the steps;
    Stop on a viewpoint. Its draws depend on (seed, episode, step) only, as the random walk's."""

    sensors = (PoseSensor, AudioSensor, EpisodeIdSensor, OracleSensor)

    def __init__(self, threshold: float, noise: float, seed: int = 0):
        super().__init__()
        self.threshold, self.noise, self.seed = float(threshold), float(noise), int(seed)
        self.in_keys = [keys.SPECTROGRAM, keys.SILENT, keys.AT_VIEWPOINT, keys.EPISODE_ID, keys.POSE]
        self.out_keys = [keys.ACTION]

    def transform(self, num_envs: int):
        return BinauralSpectrogram()

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        spectrogram = td.get(keys.SPECTROGRAM)
        ild = (spectrogram[..., 0, :, :] - spectrogram[..., 1, :, :]).mean((-1, -2)).reshape(-1)  # > 0: left louder
        episode = td.get(keys.EPISODE_ID).reshape(-1).numpy()
        t = td.get(keys.POSE)[..., 3].reshape(-1).numpy().astype(np.int64)
        wander = torch.from_numpy(counter_uniform(self.seed, episode, t) < self.noise)
        pick = torch.from_numpy((counter_uniform(self.seed + 1, episode, t) * 3).astype(np.int64).clip(max=2))
        heard = torch.where(
            ild > self.threshold, TURN_LEFT, torch.where(ild < -self.threshold, TURN_RIGHT, MOVE_FORWARD)
        )
        action = torch.where(wander | td.get(keys.SILENT).reshape(-1), MOVE_FORWARD + pick, heard)
        action = torch.where(td.get(keys.AT_VIEWPOINT).reshape(-1).bool(), STOP, action)
        return td.set(keys.ACTION, action.reshape(td.get(keys.EPISODE_ID).shape[:-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", default="SH/HS")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--houses", type=int, default=QuickstartConfig.num_houses, help="the quickstart's world")
    parser.add_argument("--world-seed", type=int, default=0)
    parser.add_argument("--threshold", type=float, default=0.05, help="|ILD| (log-mel units) that makes it turn")
    parser.add_argument("--noise", type=float, default=0.2, help="share of random moves")
    parser.add_argument("--envs", type=int, default=25)
    args = parser.parse_args()
    world = World(seed=args.world_seed, num_houses=args.houses)
    world.build(progress=False)
    episodes = load_or_build_episode_set(world, args.split, num_episodes=args.episodes)
    print(
        f"{args.split}, {len(episodes.episodes)} episodes, {args.houses} houses of world seed {args.world_seed}; "
        f"both agents Stop automatically on a viewpoint"
    )
    results = {}
    for name, agent in (("random walk", RandomWalkAgent(seed=0)), ("listener", Listener(args.threshold, args.noise))):
        start = time.perf_counter()
        results[name] = evaluate(agent, episodes, world=world, num_envs=args.envs, progress=False)
        s = summarize(results[name], intervals=True)
        print(
            f"  {name:12s} SR {s['SR']:5.1f} [{s['SR low']:.1f}, {s['SR high']:.1f}]  SPL {s['SPL']:4.1f}  "
            f"DTG {s['DTG']:5.2f} m  ({time.perf_counter() - start:.0f} s)"
        )
    d = compare(results["listener"], results["random walk"], names=("listener", "random walk"))
    print(
        f"  listener - random walk, paired: SR {d['SR']:+.1f} [{d['SR low']:+.1f}, {d['SR high']:+.1f}] points, "
        f"DTG {d['DTG']:+.2f} [{d['DTG low']:+.2f}, {d['DTG high']:+.2f}] m"
    )


if __name__ == "__main__":
    main()
