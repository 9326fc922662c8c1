"""Hearing throughput on one core: impulse responses/s, audio env steps/s, spectrogram transforms/s, and
where an env step's time goes with audio and the spectrogram.

Target: the env with audio and the spectrogram transform over 3,000 steps/s at N = 32.

    python benchmarks/audio_throughput.py [--steps 400] [--houses 12]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import torch
from torchrl.envs import TransformedEnv

from ksaven import ontology
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.runtime import tune_allocator
from ksaven.sensors import AudioSensor, default_sensors
from ksaven.sensors.acoustics import AcousticModel
from ksaven.sensors.sounds import SoundLibrary
from ksaven.transforms import BinauralSpectrogram
from ksaven.world import World


def per_second(fn, count: int, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return count / best


class AlwaysSounding:
    """Training episodes whose sound lasts the whole episode: the worst case for hearing."""

    def __init__(self, source):
        self.source = source
        self.seed, self.split = source.seed, source.split

    def episode(self, k):
        return dataclasses.replace(self.source.episode(k), duration=500)

    def with_seed(self, seed):
        return AlwaysSounding(self.source.with_seed(seed))


def env_rate(env, steps: int, seed: int = 0) -> tuple[float, float]:
    """Env steps/s under the paper's random walk (0.33 each move, 0.01 Stop), and the share of sounding steps."""
    gen = torch.Generator().manual_seed(seed)
    u = torch.rand(steps + 20, *env.batch_size, generator=gen)
    actions = torch.where(u < 0.01, 0, 1 + ((u - 0.01) / 0.33).long().clamp(max=2))
    td = env.reset()
    for i in range(20):
        _, td = env.step_and_maybe_reset(td.set("action", actions[i]))
    sounding = 0.0
    start = time.perf_counter()
    for i in range(20, steps + 20):
        sounding += float(td["sound_on"].float().mean())
        _, td = env.step_and_maybe_reset(td.set("action", actions[i]))
    return steps * env.batch_size[0] / (time.perf_counter() - start), sounding / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="batched steps per env measurement")
    parser.add_argument("--houses", type=int, default=12)
    args = parser.parse_args()
    tune_allocator()
    torch.set_num_threads(1)
    world = World(num_houses=args.houses)
    world.build(progress=False)
    rng = np.random.default_rng(0)

    house = world.house(1)
    calls = [(int(rng.integers(len(house.objects))), int(rng.integers(house.nav.num_nodes)), int(rng.integers(4))) for _ in range(300)]

    def rirs():
        model = AcousticModel(house)  # nothing cached
        for obj, node, heading in calls:
            model.rir(obj, node, heading)

    print(f"impulse responses/s (uncached paths): {per_second(rirs, len(calls)):,.0f}")

    n = 32
    base = [s for s in default_sensors() if not isinstance(s, AudioSensor)]

    def make(sensors=None, spectrogram=False, always=False):
        env = SemanticAudioVisualNavEnv(n, world=world, sensors=sensors)
        if always:
            env.task.source = AlwaysSounding(env.task.source)
        return TransformedEnv(env, BinauralSpectrogram()) if spectrogram else env

    rates = {}
    for always in (False, True):
        case = "sound on every step" if always else "the task's sound durations"
        for name, env in (
            ("without audio", make(base, always=always)),
            ("with audio", make(always=always)),
            ("audio + spectrogram", make(spectrogram=True, always=always)),
        ):
            rate, share = env_rate(env, args.steps)
            rates[always, name] = rate
            print(f"env steps/s at N = {n}, random walk, {case}, {name}: {rate:,.0f} ({share:.0%} of steps sounding)")

    # A training run makes each clip once and then replays it for hours; the figures above include making the
    # clips the first episodes play (a fresh library per env). This one starts with every train clip made.
    library, start = SoundLibrary(), time.perf_counter()
    clips = [(c, k) for c in ontology.OBJECTS for k in ontology.clip_indices("train")]
    for category, clip in clips:
        library.clip(category, clip)
    print(f"every train clip made: {len(clips)} clips in {time.perf_counter() - start:.1f} s")
    warm = [AudioSensor(library) if isinstance(s, AudioSensor) else s for s in default_sensors()]
    rate, share = env_rate(make(warm, spectrogram=True), args.steps)
    print(f"env steps/s at N = {n}, random walk, the task's sound durations, audio + spectrogram, every train clip "
          f"already made: {rate:,.0f} ({share:.0%} of steps sounding)")

    audio = torch.randn(n, 2, 16000) * 0.05
    transform = BinauralSpectrogram()
    from tensordict import TensorDict

    td = TensorDict({"audio": audio}, batch_size=[n])
    spec_rate = per_second(lambda: [transform(td.clone(False)) for _ in range(10)], 10 * n)
    print(f"spectrogram transforms/s (batch {n}): {spec_rate:,.0f}")

    for always in (False, True):
        per_step = {name: 1e6 / rates[always, name] for name in ("without audio", "with audio", "audio + spectrogram")}
        audio_cost = per_step["with audio"] - per_step["without audio"]
        spec_cost = per_step["audio + spectrogram"] - per_step["with audio"]
        total = per_step["audio + spectrogram"]
        case = "sound on every step" if always else "the task's durations"
        print(f"where a step's {total:.0f} µs go per env ({case}): task, other sensors and TorchRL "
              f"{per_step['without audio']:.0f} µs ({per_step['without audio'] / total:.0%}), audio {audio_cost:.0f} µs "
              f"({audio_cost / total:.0%}), spectrogram {spec_cost:.0f} µs ({spec_cost / total:.0%})")


if __name__ == "__main__":
    main()
