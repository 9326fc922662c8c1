"""Where the agents' env computes the frozen vision classifier's scores: once per view (the default, a sensor)
or per step (a transform); both give the policy the same numbers, and the evaluator rebuilds the env a
checkpoint trained in."""

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate.evaluator import _agent_sensors
from ksaven.evaluate.trained import load_trained_agent
from ksaven.sensors.view_features import ViewFeatureSensor
from ksaven.train.env import agent_sensors, make_agent_env
from ksaven.train.policy import build_network
from ksaven.transforms import ClassifierScores
from ksaven.world import World


@pytest.fixture(scope="module")
def world():
    return World(num_houses=6)


def _seen(mode, checkpoints, world, steps=6):
    audio, vision = checkpoints
    env = make_agent_env(3, audio_checkpoint=audio, vision_checkpoint=vision, world=world, seed=1, vision_scores=mode)
    td = env.reset()
    seen = [td[keys.VISION_SCORES].clone()]
    turns = torch.tensor([1, 2, 3])
    for _ in range(steps - 1):
        td = env.step(td.set(keys.ACTION, turns))["next"]
        seen.append(td[keys.VISION_SCORES].clone())
    return env, torch.stack(seen)


def test_per_view_scores_equal_the_per_step_ones(fake_checkpoints, world):
    per_view_env, per_view = _seen("per_view", fake_checkpoints, world)
    per_step_env, per_step = _seen("per_step", fake_checkpoints, world)
    torch.testing.assert_close(per_view, per_step, rtol=0, atol=1e-5)
    assert any(isinstance(s, ViewFeatureSensor) for s in per_view_env.base_env.task.sensors)
    transforms = [t for t in per_view_env.transform if isinstance(t, ClassifierScores)]
    assert [t.out_keys for t in transforms] == [[keys.AUDIO_SCORES]]  # the vision scores come from the sensor
    assert not any(isinstance(s, ViewFeatureSensor) for s in per_step_env.base_env.task.sensors)
    check_env_specs(per_view_env)


def test_a_bad_vision_scores_value_is_named(fake_checkpoints, world):
    with pytest.raises(ValueError, match=r"vision_scores='per_frame'.*per_view.*per_step"):
        make_agent_env(2, audio_checkpoint=fake_checkpoints[0], world=world, vision_scores="per_frame")


def test_the_savi_env_has_no_vision_scores(fake_checkpoints):
    assert not any(isinstance(s, ViewFeatureSensor) for s in agent_sensors("default"))


def test_a_ksaven_checkpoint_is_evaluated_with_per_view_scores(tmp_path, fake_checkpoints):
    model = {"d_model": 16, "heads": 2, "location_width": 4, "hidden": 16, "ears": "mid-side"}
    net = build_network("ksaven", **model)
    audio, vision = map(str, fake_checkpoints)
    config = {"variant": "ksaven", "model": model, "audio_checkpoint": audio, "vision_checkpoint": vision}
    path = save_checkpoint(
        tmp_path / "k.pt", {"model": net.state_dict(), "variant": "ksaven", "stage": 1, "config": config}, "ppo"
    )
    agent = load_trained_agent(path)
    (scores,) = [s for s in _agent_sensors(agent) if isinstance(s, ViewFeatureSensor)]
    assert scores.fields[0].key == keys.VISION_SCORES and scores.size == 45
    assert not [t for t in agent.transform(2) if isinstance(t, ClassifierScores) and t.out_keys == [keys.VISION_SCORES]]
