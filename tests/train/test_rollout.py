"""The rollout the PPO epochs keep: no "next" half, and the stage-2 memory rebuilt from one entry a step."""

import pytest
import torch
from torchrl.collectors import Collector
from torchrl.envs import TransformedEnv

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.sensors import default_sensors
from ksaven.train.env import agent_transforms
from ksaven.train.policy import build_network, make_actor_critic
from ksaven.train.rollout import collected_values, compact_rollout, memory_at, memory_window, minibatch
from ksaven.world import World

SLOTS, ENVS, STEPS = 3, 2, 15


@pytest.fixture(scope="module")
def collected(fake_checkpoints):
    """Two stage-2 rollouts of 2 envs x 15 steps (episodes of at most 4 steps, so several end in each) with a
    memory of 3 entries, and the actor-critic that collected them."""
    audio, vision = fake_checkpoints
    torch.manual_seed(0)
    net = build_network("ksaven", d_model=32, heads=4, location_width=4)
    net.entry.requires_grad_(False)
    with torch.no_grad():  # Stop at about 4% a step (not the initial 25%): episodes end both ways in a rollout
        net.actor.bias[0] = -2.0
    base = SemanticAudioVisualNavEnv(ENVS, world=World(num_houses=6), sensors=default_sensors(), max_steps=4)
    env = TransformedEnv(
        base,
        agent_transforms(
            ENVS,
            audio_checkpoint=audio,
            vision_checkpoint=vision,
            memory=(SLOTS, net.spec.entry_dim),
            gen_v=net.entry.gen_v,
        ),
    )
    modules = make_actor_critic(net, memory_size=SLOTS)
    collector = Collector(
        env,
        modules.policy,
        frames_per_batch=ENVS * STEPS,
        total_frames=2 * ENVS * STEPS,
        auto_register_policy_transforms=False,
    )
    batches = [batch.clone() for batch in collector]
    collector.shutdown()
    return batches, modules


def test_the_window_gives_every_frame_the_memory_it_read(collected):
    batches, _ = collected
    assert not batches[1][keys.IS_INIT][:, 0].all()  # the second rollout starts with the first one's memory
    for batch in batches:
        assert batch[keys.IS_INIT][:, 1:].any()  # and episodes start inside each
        frames, window = compact_rollout(batch)
        assert window.shape == (ENVS, SLOTS + STEPS, batch[keys.MEMORY].shape[-1]) and window.dtype == torch.float16
        rebuilt = memory_at(window, torch.arange(ENVS * STEPS), STEPS).reshape(batch[keys.MEMORY].shape)
        mask = batch[keys.MEMORY_MASK]
        assert mask.any() and not mask.all()
        assert torch.equal(rebuilt[mask], batch[keys.MEMORY][mask])  # every slot of the frame's episode, exactly
        assert not torch.equal(rebuilt, batch[keys.MEMORY])  # the masked slots differ: cleared when collected


def test_log_probs_recompute_exactly_from_the_compact_rollout(collected):
    batches, modules = collected
    batch = batches[1]
    frames, window = compact_rollout(batch)
    index = torch.randperm(ENVS * STEPS, generator=torch.Generator().manual_seed(1))[:20]
    shuffled = minibatch(frames, window, index, STEPS)
    assert keys.NEXT not in shuffled.keys()
    with torch.no_grad():
        dist = modules.actor.get_dist(shuffled.exclude(keys.LOGITS, keys.STATE_VALUE))
    torch.testing.assert_close(
        dist.log_prob(shuffled[keys.ACTION]), shuffled[keys.ACTION_LOG_PROB], atol=1e-6, rtol=1e-6
    )


def test_the_compact_rollout_is_smaller_and_without_a_memory_it_only_drops_next(collected):
    batch = collected[0][0]
    frames, window = compact_rollout(batch)
    assert frames.bytes() + window.numel() * window.element_size() < batch.bytes() / 2
    stage1 = batch.exclude(keys.MEMORY, (keys.NEXT, keys.MEMORY))
    frames, window = compact_rollout(stage1)
    assert window is None and frames.shape == (ENVS * STEPS,)
    assert set(frames.keys(True, True)) == set(stage1.exclude(keys.NEXT).keys(True, True))


def test_memory_window_checks_shapes():
    with pytest.raises(ValueError, match=r"\[N, T, S, E\]"):
        memory_window(torch.zeros(2, 3, 4), torch.zeros(2, 3, 4))


def test_the_collected_values_are_the_critics_on_every_root_and_next_observation(collected):
    """Episodes end inside the rollout by truncation (max_steps 4) and by Stop: shifting the collected values
    and the critic's pass over the terminal observations give the critic's value of every observation."""
    batches, modules = collected
    for batch in batches:
        assert batch[keys.NEXT, keys.TRUNCATED][:, :-1].any()
        with torch.no_grad():
            root = modules.critic(batch.clone())[keys.STATE_VALUE]
            after = modules.critic(batch[keys.NEXT].clone())[keys.STATE_VALUE]
        values = collected_values(batch.clone(), modules.critic)
        torch.testing.assert_close(values[keys.STATE_VALUE], root, atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(values[keys.NEXT, keys.STATE_VALUE], after, atol=1e-5, rtol=1e-5)
