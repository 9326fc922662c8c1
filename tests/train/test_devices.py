"""Where the agents' env pipeline runs: on the CPU nothing moves unless asked; with ``device="cuda"`` the
task's outputs move to the GPU once and every transform runs there (``-m cuda``: skipped without a GPU)."""

import functools

import pytest
import torch
from torchrl.envs import DeviceCastTransform
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.train.env import make_agent_env
from ksaven.train.imitation import ImitationConfig, train_imitation
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.transforms import ClassifierScores
from ksaven.world import World
from tests.train.test_ppo import tiny_net

cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")


@pytest.fixture(scope="module")
def world():
    return World(num_houses=6)


def _env(fake_checkpoints, world, device=None, num_envs=3):
    audio, vision = fake_checkpoints
    return make_agent_env(
        num_envs, audio_checkpoint=audio, vision_checkpoint=vision, world=world, seed=2, device=device
    )


def _rollout(env, steps=5):
    td = env.reset()
    seen = [td.select(keys.VISION_SCORES, keys.AUDIO_SCORES, keys.SPECTROGRAM).cpu()]
    for _ in range(steps - 1):
        action = torch.tensor([1, 2, 3], device=td.device)[: env.batch_size[0]]
        td = env.step(td.set(keys.ACTION, action))[keys.NEXT]
        seen.append(td.select(keys.VISION_SCORES, keys.AUDIO_SCORES, keys.SPECTROGRAM).cpu())
    return td, torch.stack(seen)


@pytest.mark.parametrize("device", [None, "cpu"])
def test_on_the_cpu_nothing_moves_unless_asked(fake_checkpoints, world, device):
    env = _env(fake_checkpoints, world, device)
    assert not any(isinstance(t, DeviceCastTransform) for t in env.transform)
    td, _ = _rollout(env, steps=2)
    assert {v.device.type for v in td.values(True, True)} == {"cpu"}
    assert {p.device.type for p in env.transform.parameters()} == {"cpu"}


@pytest.mark.cuda
@cuda
def test_the_pipeline_runs_on_the_gpu_and_agrees_with_the_cpu(fake_checkpoints, world):
    env = _env(fake_checkpoints, world, "cuda")
    assert isinstance(env.transform[0], DeviceCastTransform) and env.device.type == "cuda"
    assert {p.device.type for p in env.transform.parameters()} == {"cuda"}
    check_env_specs(env)
    td, on_gpu = _rollout(env)
    assert {v.device.type for v in td.values(True, True)} == {"cuda"}
    _, on_cpu = _rollout(_env(fake_checkpoints, world))
    torch.testing.assert_close(on_gpu, on_cpu, rtol=1e-4, atol=1e-4)


@pytest.mark.cuda
@cuda
def test_scores_of_gpu_inputs_are_computed_there_without_the_host_cache(fake_checkpoints):
    scores = ClassifierScores(fake_checkpoints[1], keys.RGB, keys.VISION_SCORES)
    rgb = torch.randint(0, 256, (4, 3, 128, 128), dtype=torch.uint8)
    expected = scores._apply_transform(rgb)
    on_gpu = scores.to("cuda")._apply_transform(rgb.cuda())
    assert on_gpu.device.type == "cuda" and len(scores._cache) == 4  # only the CPU call filled it
    torch.testing.assert_close(on_gpu.cpu(), expected, rtol=1e-4, atol=1e-5)


@pytest.mark.cuda
@cuda
def test_ppo_trains_on_the_gpu_with_the_env_there(tmp_path, fake_checkpoints, world):
    audio, vision = fake_checkpoints
    make_env = functools.partial(
        make_agent_env, 2, audio_checkpoint=audio, vision_checkpoint=vision, world=world, max_steps=10, device="cuda"
    )
    config = PPOConfig(total_frames=16, frames_per_batch=8, epochs=1, minibatches=2, eval_every=0, device="cuda")
    net = tiny_net()
    summary = train_ppo(net, make_env, config, tmp_path, progress=False)
    assert summary["frames"] == 16 and next(net.parameters()).device.type == "cuda"


@pytest.mark.cuda
@cuda
def test_imitation_trains_on_the_gpu_with_the_env_there(tmp_path, fake_checkpoints, world):
    audio, vision = fake_checkpoints
    make_env = functools.partial(
        make_agent_env,
        2,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        max_steps=10,
        oracle=True,
        device="cuda",
    )
    config = ImitationConfig(
        total_frames=16, frames_per_batch=8, teacher=[1.0, 0.0], epochs=1, batch_size=8, logger="", device="cuda"
    )
    summary = train_imitation(tiny_net(), make_env, config, tmp_path, progress=False)
    assert summary["frames"] == 16
