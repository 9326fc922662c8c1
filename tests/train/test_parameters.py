"""The update's two parameter groups, clipped apart: the location loss's scale never reaches the policy's step."""

import copy

import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.objectives.value import GAE

from ksaven.envs.nav_env import SemanticAudioVisualNavEnv
from ksaven.sensors import default_sensors
from ksaven.train.env import agent_transforms
from ksaven.train.parameters import GROUPS, Movement, clip_groups, network_parts, parameter_groups
from ksaven.train.policy import make_actor_critic
from ksaven.train.update import SharedNetworkPPOLoss, update_step
from ksaven.world import World
from tests.train.test_policy import ksaven_net


@pytest.fixture(scope="module")
def batch(fake_checkpoints):
    audio, vision = fake_checkpoints
    base = SemanticAudioVisualNavEnv(3, world=World(num_houses=6), sensors=default_sensors(), max_steps=12, seed=3)
    env = TransformedEnv(base, agent_transforms(3, audio_checkpoint=audio, vision_checkpoint=vision))
    net = ksaven_net()
    modules = make_actor_critic(net)
    with torch.no_grad():
        td = env.rollout(16, modules.policy, break_when_any_done=False)
        GAE(gamma=0.99, lmbda=0.95, value_network=modules.critic, deactivate_vmap=True)(td)
    return td.reshape(-1)


def _one_update(batch, location_scale, clip_apart=True):
    """The weights before and after one PPO step of a fresh network on ``batch``, the location loss scaled."""
    net = ksaven_net()
    modules = make_actor_critic(net)
    loss = SharedNetworkPPOLoss(net, modules.actor, modules.value_readout, entropy_coeff=0.05, critic_coeff=0.5)
    groups = parameter_groups(net)
    optimizer = torch.optim.Adam(
        [{"params": groups["policy"], "lr": 2.5e-4}, {"params": groups["locator"], "lr": 1e-3}], eps=1e-5
    )
    losses = dict(loss(batch.clone()))
    total = sum(
        (location_scale if k == "loss_location" else 1.0) * v for k, v in losses.items() if k.startswith("loss_")
    )
    before = copy.deepcopy(net.state_dict())
    if clip_apart:
        norms = update_step(total, optimizer, groups, {"policy": 0.2, "locator": 1.0}, network_parts(net))
    else:  # the old joint clip, for contrast
        optimizer.zero_grad()
        total.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 0.2)
        optimizer.step()
        norms = {}
    return before, net.state_dict(), norms


def test_a_hundredfold_location_loss_leaves_the_policy_update_unchanged_and_the_predictor_learns(batch):
    before, after, norms = _one_update(batch, 1.0)
    _, scaled, scaled_norms = _one_update(batch, 100.0)
    policy = [k for k in after if not k.startswith("locator.") and after[k].is_floating_point()]
    moved = [k for k in policy if not torch.equal(after[k], before[k])]
    assert moved, "the policy takes a step"
    for k in policy:
        torch.testing.assert_close(scaled[k], after[k], rtol=1e-5, atol=1e-7, msg=k)
    locator = [k for k in after if k.startswith("locator.") and "weight" in k]
    assert any(not torch.equal(scaled[k], before[k]) for k in locator), "the predictor still learns"
    # the norms logged: the locator's gradient grows with its loss, the policy's does not
    assert scaled_norms["grad/locator"] > 50 * norms["grad/locator"]
    assert scaled_norms["grad/policy"] == pytest.approx(norms["grad/policy"], rel=1e-5)
    assert norms["grad/policy_clipped"] <= 0.2 + 1e-6 and norms["grad/locator_clipped"] <= 1.0 + 1e-6


def test_clipped_together_the_location_loss_shrinks_the_policy_step(batch):
    """The contrast: under one joint clip the same scaling changes the policy's update."""
    before, after, _ = _one_update(batch, 1.0, clip_apart=False)
    _, scaled, _ = _one_update(batch, 100.0, clip_apart=False)
    key = "smt.embed_memory.0.weight"
    assert not torch.allclose(scaled[key] - before[key], after[key] - before[key], rtol=1e-3, atol=1e-9)


def test_groups_and_parts_cover_every_trainable_parameter_once():
    net = ksaven_net()
    groups = parameter_groups(net)
    assert tuple(groups) == GROUPS
    ids = [id(p) for params in groups.values() for p in params]
    assert len(ids) == len(set(ids)) == sum(1 for p in net.parameters() if p.requires_grad)
    parts = network_parts(net)
    assert {"vision_encoder", "gen_v", "audio_encoder", "gen_b", "smt", "heads", "locator"} <= set(parts)
    part_ids = [id(p) for params in parts.values() for p in params]
    assert sorted(part_ids) == sorted(ids)
    net.entry.requires_grad_(False)  # stage 2's frozen entry: those parts leave the logs
    assert "vision_encoder" not in network_parts(net) and "smt" in network_parts(net)


def test_clip_groups_reports_norms_and_movement_measures_the_step():
    a, b = torch.nn.Parameter(torch.ones(4)), torch.nn.Parameter(torch.ones(9))
    a.grad, b.grad = torch.full((4,), 3.0), torch.full((9,), 1.0)  # norms 6 and 3
    out = clip_groups({"policy": [a], "locator": [b]}, {"policy": 0.5, "locator": 0.0})
    assert out["policy"] == pytest.approx((6.0, 0.5)) and out["locator"] == pytest.approx((3.0, 3.0))
    assert a.grad.norm().item() == pytest.approx(0.5, rel=1e-5) and b.grad.norm().item() == pytest.approx(3.0)
    movement = Movement({"a": [a]})
    movement.start()
    with torch.no_grad():
        a.add_(torch.tensor([3.0, 4.0, 0.0, 0.0]))
    step, relative = movement.measure()["a"]
    assert step == pytest.approx(5.0) and relative == pytest.approx(2.5)
