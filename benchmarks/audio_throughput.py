"""Hearing throughput on one core: impulse responses/s, audio env steps/s, spectrogram transforms/s, and
where an env step's time goes with audio and the spectrogram.

Target: the env with audio and the spectrogram transform over 3,000 steps/s at N = 32. Two envs are measured:
the hearing env (the foundation's sensors, pose, category, episode id and goal, plus audio) and the default
env (those and the rendered views, rgb + depth). Both put the spectrogram after the sensors and drop the raw
waveform afterwards, as the training pipeline does (``ksaven.train.env``). Every clip the training episodes
play is made before the timing (a run makes each once, then replays it for hours); that cost is printed on its
own. Each figure is the best of ``--repeats`` runs after a warm-up: this VM's speed varies by +-25%.

    python benchmarks/audio_throughput.py [--steps 300] [--houses 12] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import torch
from torchrl.envs import Compose, ExcludeTransform, TransformedEnv

from ksaven import keys, ontology
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.runtime import tune_allocator
from ksaven.sensors import AudioSensor, VisionSensor, default_sensors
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
    parser.add_argument("--steps", type=int, default=300, help="batched steps per env measurement")
    parser.add_argument("--houses", type=int, default=12)
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure; the best is printed")
    args = parser.parse_args()
    tune_allocator()
    torch.set_num_threads(1)
    world = World(num_houses=args.houses)
    world.build(progress=False)
    rng = np.random.default_rng(0)

    house = world.house(1)
    calls = [
        (int(rng.integers(len(house.objects))), int(rng.integers(house.nav.num_nodes)), int(rng.integers(4)))
        for _ in range(300)
    ]

    def rirs():
        model = AcousticModel(house)  # nothing cached
        for obj, node, heading in calls:
            model.rir(obj, node, heading)

    print(f"impulse responses/s (uncached paths): {per_second(rirs, len(calls)):,.0f}")

    library, start = SoundLibrary(), time.perf_counter()
    clips = [(c, k) for c in ontology.OBJECTS for k in ontology.clip_indices("train")]
    for category, clip in clips:
        library.clip(category, clip)
    print(
        f"every train clip made: {len(clips)} clips in {time.perf_counter() - start:.1f} s (not in the figures below)"
    )

    n = 32

    def make(vision: bool, audio: bool, spectrogram: bool, always: bool):
        sensors = [
            AudioSensor(library) if isinstance(s, AudioSensor) else s
            for s in default_sensors()
            if (vision or not isinstance(s, VisionSensor)) and (audio or not isinstance(s, AudioSensor))
        ]
        env = SemanticAudioVisualNavEnv(n, world=world, sensors=sensors)
        if always:
            env.task.source = AlwaysSounding(env.task.source)
        transforms = [BinauralSpectrogram(), ExcludeTransform(keys.AUDIO)] if spectrogram else []
        return TransformedEnv(env, Compose(*transforms))

    def best_rate(env) -> tuple[float, float]:
        env_rate(env, args.steps // 2)  # warm-up: the views' pages, the caches, the allocator
        runs = [env_rate(env, args.steps, seed=k + 1) for k in range(args.repeats)]
        return max(r for r, _ in runs), float(np.mean([share for _, share in runs]))

    stages = (("without audio", False, False), ("with audio", True, False), ("audio + spectrogram", True, True))
    rates = {}
    for vision in (False, True):
        env_name = "default env (+ rgb, depth)" if vision else "hearing env"
        for always in (False, True):
            case = "sound on every step" if always else "the task's sound durations"
            for name, audio, spectrogram in stages:
                rate, share = best_rate(make(vision, audio, spectrogram, always))
                rates[vision, always, name] = rate
                print(
                    f"{env_name}, N = {n}, random walk, {case}, {name}: {rate:,.0f} steps/s "
                    f"({share:.0%} of steps sounding)"
                )

    audio = torch.randn(n, 2, 16000) * 0.05
    transform = BinauralSpectrogram()
    from tensordict import TensorDict

    td = TensorDict({"audio": audio}, batch_size=[n])
    spec_rate = per_second(lambda: [transform(td.clone(False)) for _ in range(10)], 10 * n)
    print(f"spectrogram transforms/s (batch {n}, every row sounding): {spec_rate:,.0f}")

    for vision in (False, True):
        for always in (False, True):
            per_step = {name: 1e6 / rates[vision, always, name] for name, _, _ in stages}
            audio_cost = per_step["with audio"] - per_step["without audio"]
            spec_cost = per_step["audio + spectrogram"] - per_step["with audio"]
            total = per_step["audio + spectrogram"]
            case = "sound on every step" if always else "the task's durations"
            env_name = "default env" if vision else "hearing env"
            print(
                f"where a step's {total:.0f} µs go per env ({env_name}, {case}): task, other sensors and TorchRL "
                f"{per_step['without audio']:.0f} µs ({per_step['without audio'] / total:.0%}), audio "
                f"{audio_cost:.0f} µs ({audio_cost / total:.0%}), spectrogram {spec_cost:.0f} µs "
                f"({spec_cost / total:.0%})"
            )


if __name__ == "__main__":
    main()
