import functools

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import Compose, ParallelEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.modules.resnet import resnet18
from ksaven.sensors import AudioSensor, EpisodeIdSensor, GoalSensor, PoseSensor, VisionSensor
from ksaven.transforms import BinauralSpectrogram, ClassifierScores, ScoreBelief
from ksaven.world import World
from ksaven.world.navigation import TURN_LEFT


def checkpoint(path, kind, in_channels, outputs, stem, **extra):
    torch.manual_seed(0)
    net = resnet18(in_channels, outputs, width=4, stem=stem)
    config = {"in_channels": in_channels, "num_outputs": outputs, "width": 4, "stem": stem, **extra}
    return save_checkpoint(path, {"model": net.state_dict(), "model_config": config}, kind=kind)


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    root = tmp_path_factory.mktemp("ckpt")
    audio = checkpoint(root / "audio.pt", "audio_classifier", 3, 21, "small", output="softmax", channels=3)
    vision = checkpoint(
        root / "vision.pt",
        "vision_classifier",
        3,
        45,
        "image",
        output="sigmoid",
        mean=[0.5, 0.5, 0.5],
        std=[0.25, 0.25, 0.25],
    )
    return audio, vision


def make_env(audio_ckpt, vision_ckpt, num_envs=2):
    """Module-level so ParallelEnv can pickle it."""
    sensors = [PoseSensor(), EpisodeIdSensor(), VisionSensor(), AudioSensor(), GoalSensor()]
    env = SemanticAudioVisualNavEnv(num_envs, world=World(num_houses=6), sensors=sensors, max_steps=40)
    return TransformedEnv(
        env,
        Compose(
            BinauralSpectrogram(),
            ClassifierScores(audio_ckpt, keys.SPECTROGRAM, keys.AUDIO_SCORES),
            ScoreBelief(),
            ClassifierScores(vision_ckpt, keys.RGB, keys.VISION_SCORES),
        ),
    )


@pytest.mark.parametrize("batch", [(), (2,), (2, 3)])
def test_scores_are_probabilities_of_the_frozen_network(checkpoints, batch):
    audio, vision = checkpoints
    t = ClassifierScores(audio, keys.SPECTROGRAM, keys.AUDIO_SCORES, cache_size=0)
    spec = torch.rand(*batch, 3, 65, 26)
    out = t(TensorDict({keys.SPECTROGRAM: spec}, batch_size=batch))[keys.AUDIO_SCORES]
    assert out.shape == (*batch, 21)
    torch.testing.assert_close(out.sum(-1), torch.ones(batch))
    expected = torch.softmax(t.net(spec.reshape(-1, 3, 65, 26)), -1).reshape(*batch, 21)
    torch.testing.assert_close(out, expected)
    v = ClassifierScores(vision, keys.RGB, keys.VISION_SCORES)
    rgb = torch.randint(0, 256, (*batch, 3, 128, 128), dtype=torch.uint8)
    scores = v(TensorDict({keys.RGB: rgb}, batch_size=batch))[keys.VISION_SCORES]
    assert scores.shape == (*batch, 45) and ((scores > 0) & (scores < 1)).all()
    assert not any(p.requires_grad for p in v.net.parameters()) and not v.train().net.training


def test_the_score_cache_returns_what_the_network_would(checkpoints):
    _, vision = checkpoints
    cached = ClassifierScores(vision, keys.RGB, keys.VISION_SCORES, cache_size=3)
    plain = ClassifierScores(vision, keys.RGB, keys.VISION_SCORES, cache_size=0)
    rgb = torch.randint(0, 256, (5, 3, 128, 128), dtype=torch.uint8)
    td = TensorDict({keys.RGB: rgb[[0, 1, 0, 2, 1]]}, batch_size=[5])
    torch.testing.assert_close(cached(td.clone())[keys.VISION_SCORES], plain(td.clone())[keys.VISION_SCORES])
    assert len(cached._cache) == 3
    cached(TensorDict({keys.RGB: rgb[3:]}, batch_size=[2]))
    assert len(cached._cache) == 3  # bounded: the least recently used went


def test_a_checkpoint_for_another_input_fails_clearly(checkpoints, tmp_path):
    two = checkpoint(tmp_path / "wide.pt", "audio_classifier", 4, 21, "small", output="softmax")
    env = SemanticAudioVisualNavEnv(1, world=World(num_houses=6), sensors=[PoseSensor(), AudioSensor(), GoalSensor()])
    with pytest.raises(ValueError, match="has 3 channels .* takes 4"):
        _ = TransformedEnv(
            env, Compose(BinauralSpectrogram(), ClassifierScores(two, keys.SPECTROGRAM, keys.AUDIO_SCORES))
        ).observation_spec
    save_checkpoint(tmp_path / "toy.pt", {"model": {}}, kind="toy")
    with pytest.raises(ValueError, match="'toy' checkpoint; expected one of"):
        ClassifierScores(tmp_path / "toy.pt", keys.RGB, keys.VISION_SCORES)


def test_the_pipeline_passes_check_env_specs(checkpoints):
    check_env_specs(make_env(*checkpoints))


def test_the_pipeline_in_a_parallel_env(checkpoints):
    env = ParallelEnv(2, functools.partial(make_env, *checkpoints, 1), mp_start_method="spawn")
    try:
        check_env_specs(env)
    finally:
        env.close()


def test_the_belief_averages_holds_while_silent_and_resets_per_sub_env(checkpoints):
    env = make_env(*checkpoints, num_envs=3)
    td = env.reset()
    torch.testing.assert_close(td[keys.AUDIO_BELIEF].sum(-1), torch.ones(3))
    seen_silence = False
    for _ in range(30):
        previous = td[keys.AUDIO_BELIEF].clone()
        td = env.step(td.set(keys.ACTION, torch.full((3,), TURN_LEFT)))
        nxt = td["next"]
        silent = nxt[keys.SILENT].reshape(-1)
        expected = torch.where(silent[:, None], previous, 0.5 * nxt[keys.AUDIO_SCORES] + 0.5 * previous)
        torch.testing.assert_close(nxt[keys.AUDIO_BELIEF], expected)
        seen_silence |= bool(silent.any())
        td = step_mdp(td)
    assert seen_silence
    before = td[keys.AUDIO_BELIEF].clone()
    after = env.reset(td.clone().set(keys.RESET, torch.tensor([[True], [False], [False]])))
    torch.testing.assert_close(after[keys.AUDIO_BELIEF][1:], before[1:])  # the others keep their belief
    uniform = torch.full((21,), 1 / 21)  # the reset row starts again from the prior
    expected = uniform if after[keys.SILENT][0] else 0.5 * after[keys.AUDIO_SCORES][0] + 0.5 * uniform
    torch.testing.assert_close(after[keys.AUDIO_BELIEF][0], expected)


def test_belief_update_rejects_a_bad_delta():
    with pytest.raises(ValueError, match="delta must lie in \\[0, 1\\]"):
        ScoreBelief(delta=1.5)
