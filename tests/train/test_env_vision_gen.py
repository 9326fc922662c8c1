"""Stage 2's frozen GEN^v in the agents' env: its output, ``vision_gen``, computed once per view of a house (the
default, a sensor over the vision scores' table) or per step (the ``GraphEmbedding`` transform). Both give the
policy the same numbers, so a stage-2 policy takes the same actions; a stage-2 checkpoint is evaluated per view."""

import copy
import dataclasses

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs, step_mdp

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate import evaluate
from ksaven.evaluate.evaluator import _agent_sensors
from ksaven.evaluate.trained import TrainedAgent, load_trained_agent
from ksaven.sensors import default_sensors
from ksaven.sensors.view_features import ViewFeatureSensor
from ksaven.train.env import agent_sensors, agent_transforms, frozen_copy, gen_view_sensor, make_agent_env
from ksaven.train.policy import build_network
from ksaven.transforms import GraphEmbedding

MODEL = {"d_model": 16, "heads": 2, "location_width": 4, "hidden": 16, "ears": "mid-side"}
MEMORY = 4


@pytest.fixture(scope="module")
def net():
    """A stage-2 K-SAVEN network whose actor is far from uniform (as if trained), so its actions depend on its
    inputs."""
    torch.manual_seed(2)
    net = build_network("ksaven", **MODEL)
    torch.nn.init.normal_(net.actor.weight, std=0.5)
    return net.requires_grad_(False).eval()


def _rollout(mode, net, checkpoints, world, steps=8):
    audio, vision = checkpoints
    env = make_agent_env(
        3,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        seed=1,
        max_steps=5,  # episodes end inside the rollout: the memory and the scores are reset per slot
        memory=(MEMORY, net.spec.entry_dim),
        gen_v=frozen_copy(net.entry.gen_v),
        vision_scores=mode,
    )
    agent = TrainedAgent(net, audio_checkpoint=audio, vision_checkpoint=vision, memory_size=MEMORY, seed=5)
    td = env.reset()
    seen, actions = [td[keys.VISION_GEN].clone()], []
    for _ in range(steps):
        td = env.step(agent(td))
        actions.append(td[keys.ACTION].clone())
        seen.append(td[keys.NEXT, keys.VISION_GEN].clone())
        td = env.maybe_reset(step_mdp(td))
    return env, torch.stack(seen), torch.stack(actions)


def test_per_view_vision_gen_equals_the_per_step_one_and_so_do_the_actions(net, fake_checkpoints, small_world):
    per_view_env, per_view, per_view_actions = _rollout("per_view", net, fake_checkpoints, small_world)
    per_step_env, per_step, per_step_actions = _rollout("per_step", net, fake_checkpoints, small_world)
    # the untrained GEN's features are ~1e-3 and differ between views by ~1e-5: the tolerance is float rounding's
    torch.testing.assert_close(per_view, per_step, rtol=1e-5, atol=1e-9)
    assert (per_view - per_view[:1]).abs().max() > 10 * 1e-5 * per_view.abs().max()  # other views, other features
    assert torch.equal(per_view_actions, per_step_actions)
    assert len(per_view_actions.unique()) > 1  # the policy acts on what it sees; it does not repeat one action
    (gen,) = [s for s in per_view_env.base_env.task.sensors if s.fields[0].key == keys.VISION_GEN]
    assert isinstance(gen, ViewFeatureSensor) and gen.size == net.entry.gen_v.out_features
    assert not any(isinstance(t, GraphEmbedding) for t in per_view_env.transform)
    assert any(isinstance(t, GraphEmbedding) for t in per_step_env.transform)
    assert not any(isinstance(s, ViewFeatureSensor) for s in per_step_env.base_env.task.sensors)
    check_env_specs(per_view_env)


def test_the_gen_table_is_the_gen_of_the_scores_table(net, fake_checkpoints, small_world):
    sensors = agent_sensors(world=small_world, vision_checkpoint=fake_checkpoints[1], gen_v=net.entry.gen_v)
    scores, gen = (s for s in sensors if isinstance(s, ViewFeatureSensor))
    house = small_world.house(small_world.house_indices("seen")[0])
    table = gen.table(house)
    expected = net.entry.gen_v.pooled(torch.from_numpy(scores.table(house)))
    torch.testing.assert_close(torch.from_numpy(table), expected, rtol=1e-5, atol=1e-9)
    assert gen.source is scores and gen.cache is scores.cache and gen.path(house).exists()


def test_another_gen_or_classifier_gets_another_table(net, fake_checkpoints, small_world):
    audio, vision = fake_checkpoints
    (scores,) = [s for s in agent_sensors(vision_checkpoint=vision) if isinstance(s, ViewFeatureSensor)]
    same = copy.deepcopy(net.entry.gen_v)
    other = copy.deepcopy(net.entry.gen_v)
    with torch.no_grad():
        other.score.add_(0.01)  # another stage-1 checkpoint's GEN^v: the same shapes, other weights
    house = small_world.house(small_world.house_indices("seen")[0])
    first = gen_view_sensor(net.entry.gen_v, scores)
    assert gen_view_sensor(same, scores).path(house) == first.path(house)
    assert gen_view_sensor(other, scores).path(house) != first.path(house)
    stand_in = ViewFeatureSensor(keys.VISION_SCORES, lambda rgb: rgb, 45, "another classifier", cache=scores.cache)
    assert gen_view_sensor(net.entry.gen_v, stand_in).path(house) != first.path(house)
    first.table(house)
    fresh = gen_view_sensor(other, scores)
    assert not fresh.path(house).exists()
    assert not np.allclose(fresh.table(house), first.table(house))


class PerStepAgent(TrainedAgent):
    """The same agent reading ``vision_gen`` from the per-step ``GraphEmbedding`` (the default sensors)."""

    def sensors_for(self, world):
        return default_sensors(self.families, world=world)

    def transform(self, num_envs):
        return agent_transforms(
            num_envs,
            audio_checkpoint=self.audio_checkpoint,
            vision_checkpoint=self.vision_checkpoint,
            memory=(self.memory_size, self.net.spec.entry_dim),
            gen_v=self.net.entry.gen_v,
            view=self.net.entry.vision.view,
            vision_scores="per_step",
        )


def test_a_stage2_checkpoint_is_evaluated_through_the_per_view_gen(
    tmp_path, net, fake_checkpoints, small_world, test_episodes
):
    audio, vision = map(str, fake_checkpoints)
    config = {
        "variant": "ksaven",
        "model": MODEL,
        "audio_checkpoint": audio,
        "vision_checkpoint": vision,
        "memory_size": MEMORY,
    }
    payload = {"model": net.state_dict(), "variant": "ksaven", "stage": 2, "config": config}
    agent = load_trained_agent(save_checkpoint(tmp_path / "s2.pt", payload, "ppo"), seed=4)
    features = [s.fields[0].key for s in _agent_sensors(agent, small_world) if isinstance(s, ViewFeatureSensor)]
    assert features == [keys.VISION_SCORES, keys.VISION_GEN]
    assert not any(isinstance(t, GraphEmbedding) for t in agent.transform(2))
    stage1 = TrainedAgent(agent.net, audio_checkpoint=audio, vision_checkpoint=vision)  # GEN^v trains in stage 1
    assert [s.fields[0].key for s in stage1.sensors_for(small_world) if isinstance(s, ViewFeatureSensor)] == [
        keys.VISION_SCORES
    ]
    per_step = PerStepAgent(agent.net, audio_checkpoint=audio, vision_checkpoint=vision, memory_size=MEMORY, seed=4)
    episodes = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:3])
    runs = [
        evaluate(a, episodes, world=small_world, num_envs=3, max_steps=8, progress=False) for a in (agent, per_step)
    ]
    assert [r.path for r in runs[0]] == [r.path for r in runs[1]]
    assert len({tuple(r.path) for r in runs[0]}) > 1
