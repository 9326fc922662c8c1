"""The SMT actor-critic inside the env pipeline, collected with TorchRL and re-evaluated as PPO does."""

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.actor_critic import SMTActorCritic
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.variants import variant
from ksaven.sensors import default_sensors
from ksaven.train.policy import make_actor_critic, policy_primers
from ksaven.transforms import BinauralSpectrogram, ClassifierScores, ScoreBelief
from ksaven.world import World


@pytest.fixture(scope="module")
def env(fake_checkpoints):
    audio, vision = fake_checkpoints
    base = SemanticAudioVisualNavEnv(3, world=World(num_houses=6), sensors=default_sensors(), max_steps=12)
    return TransformedEnv(base, Compose(
        BinauralSpectrogram(),
        ClassifierScores(audio, keys.SPECTROGRAM, keys.AUDIO_SCORES),
        ScoreBelief(),
        ClassifierScores(vision, keys.RGB, keys.VISION_SCORES),
        policy_primers(3, recurrent_size=32),
    ))  # fmt: skip


def ksaven_net():
    graph, emb = KnowledgeGraph.from_tables(), load_node_embeddings()
    torch.manual_seed(0)
    return SMTActorCritic(
        variant("ksaven"), GraphEncoderNetwork.from_graph(graph, emb, scored="all"),
        GraphEncoderNetwork.from_graph(graph, emb, scored="objects"), d_model=32, heads=4, location_width=4,
    )  # fmt: skip


def test_the_env_with_primers_passes_check_env_specs(env):
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td[keys.IS_INIT].all() and (td[keys.PREV_ACTION] == 0).all()


@pytest.mark.parametrize("name", ["ksaven", "audioobjectgoal"])
def test_collected_log_probs_are_recomputed_exactly_on_a_shuffled_minibatch(env, name):
    from torchrl.collectors import Collector

    from ksaven.train.policy import build_network

    torch.manual_seed(0)
    net = ksaven_net() if name == "ksaven" else build_network(name, hidden=32)
    modules = make_actor_critic(net)
    collector = Collector(env, modules.policy, frames_per_batch=24, total_frames=24, auto_register_policy_transforms=False)
    batch = next(iter(collector)).reshape(-1)
    collector.shutdown()
    # the state carried into the next step: this step's action and pose, the belief the network computed
    torch.testing.assert_close(batch["next", keys.PREV_ACTION], batch[keys.ACTION])
    torch.testing.assert_close(batch["next", keys.PREV_POSE], batch[keys.POSE])
    assert batch[keys.IS_INIT].any() and not batch[keys.IS_INIT].all()
    order = torch.randperm(len(batch), generator=torch.Generator().manual_seed(0))
    minibatch = batch[order].clone()
    stored = minibatch[keys.ACTION_LOG_PROB].clone()
    with torch.no_grad():
        dist = modules.actor.get_dist(minibatch.exclude(keys.LOGITS, keys.STATE_VALUE))
    torch.testing.assert_close(dist.log_prob(minibatch[keys.ACTION]), stored, atol=1e-6, rtol=1e-6)


def test_ppo_loss_trains_the_shared_network(env):
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    net = ksaven_net()
    modules = make_actor_critic(net)
    gae = GAE(gamma=0.99, lmbda=0.95, value_network=modules.critic, deactivate_vmap=True)
    with torch.no_grad():  # as a collector does
        td = env.rollout(6, modules.policy, break_when_any_done=False)
        gae(td)
    loss = ClipPPOLoss(modules.actor, modules.critic, entropy_coeff=0.05, critic_coeff=0.5)
    losses = loss(td.reshape(-1))
    total = losses["loss_objective"] + losses["loss_critic"] + losses["loss_entropy"]
    assert torch.isfinite(total)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    optim = torch.optim.Adam(loss.parameters(), lr=1e-3)
    total.backward()
    optim.step()
    changed = [k for k, v in net.state_dict().items() if not torch.equal(v, before[k])]
    assert any(k.startswith("smt.") for k in changed) and any(k.startswith("actor.") for k in changed)
    assert any(k.startswith("critic.") for k in changed) and any(k.startswith("entry.vision.") for k in changed)
    # the GEN buffers (adjacency, node embeddings) are constants
    assert not any(k.endswith("adjacency") or k.endswith("node_features") for k in changed)


@pytest.mark.parametrize("name", ["audiogoal", "audioobjectgoal", "savi", "ksaven-gen-b", "ksaven-gen-v",
                                  "ksaven-both-gens", "ksaven-both-gens-drr-delta", "ksaven"])  # fmt: skip
def test_no_policy_reads_a_privileged_key(name):
    from ksaven.train.policy import build_network, input_keys

    net = build_network(name, d_model=16, heads=2, location_width=4, hidden=8)
    read = set(input_keys(net))
    assert not read & set(keys.PRIVILEGED), read & set(keys.PRIVILEGED)
    assert (keys.CATEGORY in read) == (name == "audioobjectgoal")  # only AudioObjectGoal reads the category
    assert (keys.VISION_SCORES in read) == net.spec.gen_v


def test_the_random_variant_has_no_network():
    from ksaven.train.policy import build_network

    with pytest.raises(ValueError, match="'random' has no network"):
        build_network("random")


def test_stage2_memory_log_probs_recompute_exactly(fake_checkpoints):
    """With a memory of 5 entries: the rollout stores the memory each step read; re-evaluating shuffled frames
    (the entry encoder frozen, as stage 2 freezes it) gives the stored log-probs."""
    from torchrl.collectors import Collector

    audio, vision = fake_checkpoints
    net = ksaven_net()
    net.entry.requires_grad_(False)
    base = SemanticAudioVisualNavEnv(2, world=World(num_houses=6), sensors=default_sensors(), max_steps=9)
    env = TransformedEnv(base, Compose(
        BinauralSpectrogram(), ClassifierScores(audio, keys.SPECTROGRAM, keys.AUDIO_SCORES), ScoreBelief(),
        ClassifierScores(vision, keys.RGB, keys.VISION_SCORES), policy_primers(2, memory=(5, net.spec.entry_dim)),
    ))  # fmt: skip
    modules = make_actor_critic(net, memory_size=5)
    collector = Collector(env, modules.policy, frames_per_batch=24, total_frames=24, auto_register_policy_transforms=False)
    batch = next(iter(collector))  # [2 envs, 12 steps]
    collector.shutdown()
    assert batch[keys.MEMORY].dtype == torch.float16 and batch[keys.MEMORY].shape == (2, 12, 5, 274)
    # the memory fills one slot a step and is cleared at an episode's start
    filled = batch[keys.NEXT, keys.MEMORY_MASK].sum(-1)
    steps = torch.zeros_like(filled)
    for t in range(12):
        steps[:, t] = torch.where(batch[keys.IS_INIT][:, t, 0], 1, (steps[:, t - 1] + 1) if t else 1)
    assert torch.equal(filled, steps.clamp(max=5))
    carried = ~batch[keys.NEXT, keys.DONE][:, :-1, 0]  # where no episode ended, the next step reads this memory
    torch.testing.assert_close(batch[keys.NEXT, keys.MEMORY][:, :-1][carried], batch[keys.MEMORY][:, 1:][carried])
    flat = batch.reshape(-1)
    minibatch = flat[torch.randperm(len(flat), generator=torch.Generator().manual_seed(1))].clone()
    with torch.no_grad():
        dist = modules.actor.get_dist(minibatch.exclude(keys.LOGITS, keys.STATE_VALUE))
    torch.testing.assert_close(dist.log_prob(minibatch[keys.ACTION]), minibatch[keys.ACTION_LOG_PROB], atol=1e-6, rtol=1e-6)
