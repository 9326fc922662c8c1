"""``HoldLastSound`` and ``model.heard="held"``: while the sound is off the policy hears the last second that
sounded and where it was heard; the network reads that place in its query."""

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.evaluate.trained import TrainedAgent
from ksaven.modules.location import reexpress
from ksaven.train.env import make_agent_env
from ksaven.train.policy import build_network, make_actor_critic, network_step
from ksaven.transforms import HoldLastSound
from ksaven.transforms.held_sound import heard_offset
from ksaven.world import World


def test_heard_offset_is_the_heard_place_in_the_agents_frame_now():
    heard = torch.tensor([[1.0, 2.0, 0.3, 4.0], [0.0, 0.0, 0.0, 0.0]])
    pose = torch.tensor([[3.0, -1.0, 1.2, 10.0], [0.0, 0.0, 0.0, 0.0]])
    out = heard_offset(heard, pose)
    # the heard place is the origin of the heard frame, re-expressed in the frame of the pose now
    torch.testing.assert_close(out[:, :2], reexpress(torch.zeros(2, 2), heard, pose))
    c, s = math.cos(1.2), math.sin(1.2)  # by hand: (dx, dy) = (-2, 3) rotated into the heading 1.2
    torch.testing.assert_close(out[0, :2], torch.tensor([-2 * c + 3 * s, 2 * s + 3 * c]))
    torch.testing.assert_close(out[0, 2:], torch.tensor([math.cos(0.9), math.sin(0.9), 0.6]))
    assert out[1].tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]  # heard here and now


@pytest.fixture(scope="module")
def rollout(fake_checkpoints):
    audio, vision = fake_checkpoints
    env = make_agent_env(4, audio_checkpoint=audio, vision_checkpoint=vision, world=World(num_houses=6), heard="held")
    env.set_seed(0)
    torch.manual_seed(0)
    return env, env.rollout(60, break_when_any_done=False)


def test_the_env_holds_the_last_sounding_spectrogram_and_its_pose(rollout):
    env, td = rollout
    check_env_specs(env)
    silent = td[keys.NEXT, keys.SILENT].reshape(td.shape)
    started = td[keys.NEXT, keys.DONE].reshape(td.shape)  # the step after a done is a reset
    held = silent.clone()
    held[:, 1:] &= ~started[:, :-1]
    assert held.any() and (~silent).any()  # both cases occur
    now, before = td[keys.NEXT, keys.SPECTROGRAM], td[keys.SPECTROGRAM]
    assert torch.equal(now[held], before[held])
    assert now[~silent].abs().sum() > 0
    heard, pose = td[keys.NEXT, keys.HEARD_POSE], td[keys.NEXT, keys.POSE]
    assert torch.equal(heard[~silent], pose[~silent])
    assert torch.equal(heard[held], td[keys.HEARD_POSE][held])
    torch.testing.assert_close(td[keys.NEXT, keys.HEARD_OFFSET], heard_offset(heard, pose))


def test_without_held_sound_the_env_is_unchanged(fake_checkpoints):
    audio, vision = fake_checkpoints
    env = make_agent_env(2, audio_checkpoint=audio, vision_checkpoint=vision, world=World(num_houses=6))
    assert keys.HEARD_OFFSET not in env.observation_spec.keys()
    with pytest.raises(ValueError, match=r"model.heard='echo'.*live.*held"):
        make_agent_env(2, audio_checkpoint=audio, world=World(num_houses=6), heard="echo")


@pytest.mark.parametrize("name", ["savi", "ksaven"])
def test_the_held_network_reads_the_offset_in_its_query(name):
    torch.manual_seed(0)
    live = build_network(name, d_model=16, heads=2, location_width=4)
    held = build_network(name, d_model=16, heads=2, location_width=4, heard="held").eval()
    assert held.query.out_features == live.query.out_features + 5
    assert keys.HEARD_OFFSET in network_step(held).in_keys and keys.HEARD_OFFSET not in network_step(live).in_keys
    n = 4
    inputs = {
        keys.RGB: torch.randint(0, 256, (n, 3, 128, 128), dtype=torch.uint8),
        keys.DEPTH: torch.rand(n, 1, 128, 128),
        keys.SPECTROGRAM: torch.randn(n, 3, 65, 26),
        keys.SILENT: torch.tensor([[True], [False], [True], [False]]),
        keys.POSE: torch.randn(n, 4),
        keys.AUDIO_BELIEF: torch.softmax(torch.randn(n, 21), -1),
        keys.PREV_ACTION: torch.randint(0, 4, (n,)),
        keys.LOCATION_BELIEF: torch.randn(n, 2),
        keys.PREV_POSE: torch.randn(n, 4),
        keys.IS_INIT: torch.tensor([[True], [False], [False], [False]]),
        keys.VISION_SCORES: torch.rand(n, 45),
        keys.HEARD_OFFSET: torch.randn(n, 5),
    }
    td = network_step(held)(TensorDict(inputs, [n]))
    order = (keys.RGB, keys.DEPTH, keys.SPECTROGRAM, keys.SILENT, keys.POSE, keys.AUDIO_BELIEF, keys.PREV_ACTION)
    out = held(
        *(inputs[k] for k in order),
        *(inputs[k] for k in (keys.LOCATION_BELIEF, keys.PREV_POSE, keys.IS_INIT)),
        vision_scores=inputs[keys.VISION_SCORES],
        heard_offset=inputs[keys.HEARD_OFFSET],
    )
    torch.testing.assert_close(td[keys.LOGITS], out.logits, rtol=0, atol=0)
    moved = network_step(held)(TensorDict({**inputs, keys.HEARD_OFFSET: inputs[keys.HEARD_OFFSET] + 3.0}, [n]))
    assert not torch.allclose(moved[keys.LOGITS], td[keys.LOGITS])


def test_held_sound_is_for_the_smt_agents_and_names_the_option():
    with pytest.raises(ValueError, match=r"model.heard='held'.*GRU baseline 'audiogoal'"):
        build_network("audiogoal", heard="held")
    with pytest.raises(ValueError, match=r"model.heard='memory'"):
        build_network("savi", heard="memory")


def test_a_held_agent_collects_and_evaluates_through_the_same_transforms(rollout, fake_checkpoints):
    env, _ = rollout
    torch.manual_seed(0)
    net = build_network("ksaven", d_model=16, heads=2, location_width=4, heard="held")
    td = env.rollout(8, make_actor_critic(net).policy, break_when_any_done=False)
    assert td[keys.LOGITS].shape == (4, 8, 4)
    agent = TrainedAgent(net, audio_checkpoint=fake_checkpoints[0], vision_checkpoint=fake_checkpoints[1])
    assert any(isinstance(t, HoldLastSound) for t in agent.transform(2))
    live = build_network("savi", d_model=16, heads=2, location_width=4)
    assert not any(
        isinstance(t, HoldLastSound) for t in TrainedAgent(live, audio_checkpoint=fake_checkpoints[0]).transform(2)
    )
