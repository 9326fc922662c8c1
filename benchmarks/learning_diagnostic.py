"""Is it the learner or the ears? Stage 1 of an SMT agent trained twice on the same episodes: once as it is
(the location predictor reads the spectrogram), once with the location predictor replaced by the privileged
``goal_rel`` (the true offset of the goal, what the predictor is trained to output). Prints the success rate
of the training episodes that ended in each update, side by side.

If the privileged run learns and the heard one does not, PPO, the rewards, the memory entry and the heads
work, and what holds the agent back is how much of the goal's position it can hear. A diagnostic only:
the privileged agent reads a key no policy may read, so it is never evaluated as an agent.

How the privileged offset reaches the network without changing it: a transform at the end of the pipeline
writes ``goal_rel`` into two cells of the spectrogram's GCC-PHAT channel (lags -32 and -31 of its first
frame), and the replacement locator reads them back; everything else the network reads is unchanged.

    python benchmarks/learning_diagnostic.py [--frames 32000] [--variant ksaven] [--arms heard privileged]
        [--trainer ppo|imitation] [--num-houses 85] [--out ksaven_runs/learning_diagnostic]
        [--audio-checkpoint ksaven_runs/pretrain_audio/best.pt]
        [--vision-checkpoint ksaven_runs/pretrain_vision/best.pt]

``--trainer imitation`` trains stage 0 (DAgger on the oracle, ``ksaven.train.imitation``, its default rounds)
instead of PPO's stage 1: the rows are then its rounds, and the last round's (the teacher never acts) is the
student's own success. With the privileged offset, the gap to the heard arm is what better hearing of where the
goal is could give the policy as it is.

Each arm's run (logs, ``last.pt``) is kept under ``--out``; a finished arm is read back, not trained again.

Needs the two classifier checkpoints of ``recipes/pretrain_audio.py`` and ``recipes/pretrain_vision.py``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch
from torch import nn
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.modules.variants import variant as variant_spec
from ksaven.train.env import make_agent_env
from ksaven.train.imitation import ImitationConfig, train_imitation
from ksaven.train.policy import build_network
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.train.stage1 import SMALL_PPO
from ksaven.world import World

CELLS = (2, 0, slice(0, 2))  # GCC-PHAT channel, lags -32 and -31, first frame


class WriteGoalIntoSpectrogram(Transform):
    """Diagnostic only: the privileged ``goal_rel`` [2] into two cells of the spectrogram."""

    def __init__(self):
        super().__init__(in_keys=[keys.GOAL_REL], out_keys=[keys.SPECTROGRAM])

    def _call(self, td):
        spectrogram = td[keys.SPECTROGRAM].clone()
        spectrogram[(..., *CELLS)] = td[keys.GOAL_REL]
        td[keys.SPECTROGRAM] = spectrogram
        return td

    forward = _call

    def _reset(self, td, td_reset):
        return self._call(td_reset)


class PrivilegedLocator(nn.Module):
    """Reads back what ``WriteGoalIntoSpectrogram`` wrote: the true offset as l̂_t, a constant DRR."""

    def __init__(self):
        super().__init__()
        self.drr_logit = nn.Parameter(torch.zeros(1))

    def forward(self, spectrogram):
        return spectrogram[(..., *CELLS)].float(), torch.sigmoid(self.drr_logit).expand(*spectrogram.shape[:-3], 1)


def run(arm: str, args, world: World, directory: Path) -> list[tuple[int, float]]:
    torch.manual_seed(0)
    net = build_network(args.variant, d_model=64, heads=4)
    if arm == "privileged":
        net.locator = PrivilegedLocator()
    vision = args.vision_checkpoint if variant_spec(args.variant).gen_v else None

    imitation = args.trainer == "imitation"

    def make_env():
        env = make_agent_env(
            16,
            audio_checkpoint=args.audio_checkpoint,
            vision_checkpoint=vision,
            world=world,
            seed=0,
            max_steps=500,
            oracle=imitation,
        )
        if arm == "privileged":
            env.append_transform(WriteGoalIntoSpectrogram())
        return env

    start = time.perf_counter()
    if imitation:
        config = ImitationConfig(total_frames=args.frames)
        summary = train_imitation(net, make_env, config, directory / arm, resume=True, progress=True)
    else:
        # the small config's PPO, from the paper's starts (no curriculum): the arms differ only in what they hear
        config = PPOConfig(
            total_frames=args.frames, frames_per_batch=1600, eval_every=0, checkpoint_every=1000, **SMALL_PPO
        )
        summary = train_ppo(net, make_env, config, directory / arm, resume=True, progress=True)
    if "interrupted" in summary:
        raise SystemExit(f"{arm}: interrupted; run the same command again to continue")
    print(f"{arm}: {args.frames} frames ({time.perf_counter() - start:.0f} s this time)")
    rows = []
    path = directory / arm / "logs" / "scalars" / "train" / "success.csv"
    for line in path.read_text().splitlines():
        frames, value = line.split(",")[:2]
        rows.append((int(float(frames)), float(value)))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=32_000)
    parser.add_argument("--out", default="ksaven_runs/learning_diagnostic")
    parser.add_argument("--variant", default="ksaven")
    parser.add_argument("--arms", nargs="+", default=["heard", "privileged"], choices=["heard", "privileged"])
    parser.add_argument("--trainer", default="ppo", choices=["ppo", "imitation"])
    parser.add_argument("--num-houses", type=int, default=85, help="the world's houses (the quickstart's: 24)")
    parser.add_argument("--audio-checkpoint", default="ksaven_runs/pretrain_audio/best.pt")
    parser.add_argument("--vision-checkpoint", default="ksaven_runs/pretrain_vision/best.pt")
    args = parser.parse_args()
    for path in (args.audio_checkpoint, args.vision_checkpoint):
        if not Path(path).exists():
            parser.error(f"{path} does not exist; run recipes/pretrain_audio.py and recipes/pretrain_vision.py first")
    world = World(0, args.num_houses)
    out = Path(args.out) / args.trainer if args.trainer != "ppo" else Path(args.out)
    curves = {arm: dict(run(arm, args, world, out)) for arm in args.arms}
    frames = sorted(set().union(*curves.values()))
    block = 1 if args.trainer == "imitation" else 8
    what = "stage 0, one row a round" if block == 1 else "stage 1; means over blocks of 8 updates"
    print(
        f"\nsuccess of the training episodes that ended in each update ({args.variant}, {args.num_houses} houses, "
        f"16 envs, {torch.get_num_threads()} threads; {what})"
    )
    print("frames   " + "  ".join(f"{arm:>10}" for arm in args.arms))
    for i in range(0, len(frames), block):
        block_frames = frames[i : i + block]
        cells = []
        for arm in args.arms:
            values = [curves[arm][f] for f in block_frames if f in curves[arm]]
            cells.append(f"{100 * sum(values) / max(1, len(values)):9.1f}%")
        print(f"{block_frames[-1]:>7}  " + "  ".join(cells))


if __name__ == "__main__":
    main()
