"""The SMT actor-critic inside the env pipeline, collected with TorchRL and re-evaluated as PPO does."""

import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.actor_critic import SMTActorCritic
from ksaven.modules.encoders import area_resize
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.variants import variant
from ksaven.sensors import default_sensors
from ksaven.train.env import agent_transforms
from ksaven.train.policy import make_actor_critic
from ksaven.transforms import BinauralSpectrogram
from ksaven.world import World


@pytest.fixture(scope="module")
def env(fake_checkpoints):
    audio, vision = fake_checkpoints
    base = SemanticAudioVisualNavEnv(3, world=World(num_houses=6), sensors=default_sensors(), max_steps=12)
    return TransformedEnv(
        base, agent_transforms(3, audio_checkpoint=audio, vision_checkpoint=vision, recurrent_size=32)
    )


def ksaven_net():
    graph, emb = KnowledgeGraph.from_tables(), load_node_embeddings()
    torch.manual_seed(0)
    return SMTActorCritic(
        variant("ksaven"),
        GraphEncoderNetwork.from_graph(graph, emb, scored="all"),
        GraphEncoderNetwork.from_graph(graph, emb, scored="objects"),
        d_model=32,
        heads=4,
        location_width=4,
    )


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
    collector = Collector(
        env, modules.policy, frames_per_batch=24, total_frames=24, auto_register_policy_transforms=False
    )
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


@pytest.mark.parametrize(
    "name",
    [
        "audiogoal",
        "audioobjectgoal",
        "savi",
        "ksaven-gen-b",
        "ksaven-gen-v",
        "ksaven-both-gens",
        "ksaven-both-gens-drr-delta",
        "ksaven",
    ],
)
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
    env = TransformedEnv(
        base,
        agent_transforms(
            2, audio_checkpoint=audio, vision_checkpoint=vision, memory=(5, net.spec.entry_dim), gen_v=net.entry.gen_v
        ),
    )
    modules = make_actor_critic(net, memory_size=5)
    collector = Collector(
        env, modules.policy, frames_per_batch=24, total_frames=24, auto_register_policy_transforms=False
    )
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
    torch.testing.assert_close(
        dist.log_prob(minibatch[keys.ACTION]), minibatch[keys.ACTION_LOG_PROB], atol=1e-6, rtol=1e-6
    )
    # GEN^v ran in the env: the stage-2 policy reads its output, and computing it in the network agrees
    assert keys.VISION_GEN in modules.actor.in_keys and keys.VISION_SCORES not in modules.actor.in_keys
    with torch.no_grad():
        torch.testing.assert_close(net.entry.gen_v(minibatch[keys.VISION_SCORES])[1], minibatch[keys.VISION_GEN])


def test_the_one_pass_loss_equals_clip_ppo_with_the_critic_and_a_separate_locator_pass(env):
    """SharedNetworkPPOLoss runs the network once; its losses and gradients are those of ClipPPOLoss(actor,
    critic) plus the location losses of a separate f_loc pass, as the loop computed them before."""
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    from ksaven.train.update import SharedNetworkPPOLoss

    net = ksaven_net()
    modules = make_actor_critic(net)
    env.set_seed(0)  # the same episodes whichever tests ran on this env before
    with torch.no_grad():
        td = env.rollout(6, modules.policy, break_when_any_done=False)
        GAE(gamma=0.99, lmbda=0.95, value_network=modules.critic, deactivate_vmap=True)(td)
    batch = td.reshape(-1)

    def grads(losses):
        net.zero_grad()
        sum(v for k, v in losses.items() if k.startswith("loss_")).backward()
        return {k: p.grad.clone() for k, p in net.named_parameters() if p.grad is not None}

    one = dict(
        SharedNetworkPPOLoss(net, modules.actor, modules.value_readout, entropy_coeff=0.05, critic_coeff=0.5)(
            batch.clone()
        )
    )
    reference = dict(ClipPPOLoss(modules.actor, modules.critic, entropy_coeff=0.05, critic_coeff=0.5)(batch.clone()))
    location, drr = net.locator(batch[keys.SPECTROGRAM])
    heard = batch[keys.SOUND_ON].reshape(-1) & ~batch[keys.SILENT].reshape(-1)  # the predictor runs on these only
    assert heard.any() and not heard.all()
    reference["loss_location"] = torch.nn.functional.mse_loss(location[heard], batch[keys.GOAL_REL][heard])
    reference["loss_drr"] = torch.nn.functional.mse_loss(drr[heard], batch[keys.DRR][heard])
    names = sorted(k for k in reference if k.startswith("loss_"))
    assert names == sorted(k for k in one if k.startswith("loss_"))
    assert {"loss_objective", "loss_critic", "loss_entropy", "loss_location", "loss_drr"} <= set(names)
    for name in names:
        torch.testing.assert_close(one[name], reference[name], rtol=1e-5, atol=1e-6)
    g_one, g_ref = grads(one), grads(reference)
    assert g_one.keys() == g_ref.keys() and any(k.startswith("locator.") for k in g_one)
    assert any(k.startswith("critic.") for k in g_one)
    for k in g_ref:
        torch.testing.assert_close(g_one[k], g_ref[k], rtol=1e-4, atol=1e-6)


def test_the_policy_hears_the_spectrogram_standardised_and_sees_the_whole_view_resized(fake_checkpoints):
    from ksaven.checkpoints import load_checkpoint
    from ksaven.train.env import make_agent_env

    audio, vision = fake_checkpoints
    env = make_agent_env(2, audio_checkpoint=audio, vision_checkpoint=vision, world=World(num_houses=6))
    raw = TransformedEnv(
        SemanticAudioVisualNavEnv(2, world=World(num_houses=6), sensors=default_sensors()), BinauralSpectrogram()
    )
    td, reference = env.reset(), raw.reset()
    stats = load_checkpoint(audio)["model_config"]
    mean, std = (torch.tensor(stats[k]).reshape(3, 1, 1) for k in ("mean", "std"))
    torch.testing.assert_close(td[keys.SPECTROGRAM], (reference[keys.SPECTROGRAM] - mean) / std)
    resized = area_resize(reference[keys.RGB], 64).round().to(torch.uint8)
    assert td[keys.RGB].shape == (2, 3, 64, 64) and torch.equal(td[keys.RGB], resized)
    torch.testing.assert_close(td[keys.DEPTH], area_resize(reference[keys.DEPTH], 64))
    assert keys.AUDIO not in td.keys()
    cropped = make_agent_env(
        2, audio_checkpoint=audio, vision_checkpoint=vision, world=World(num_houses=6), view="crop"
    ).reset()
    assert torch.equal(cropped[keys.RGB], reference[keys.RGB][..., 32:96, 32:96])


@pytest.mark.parametrize("name", ["savi", "ksaven", "ksaven-both-gens-drr-delta", "audioobjectgoal"])
def test_the_keyed_policy_computes_the_networks_forward(name):
    """The TensorDictSequential of parts (``network_step``) and the network's tensor ``forward`` agree."""
    from tensordict import TensorDict

    from ksaven.train.policy import build_network, network_step

    torch.manual_seed(0)
    net = build_network(name, d_model=16, heads=2, location_width=4, hidden=8).eval()
    n = 5
    inputs = {
        keys.RGB: torch.randint(0, 256, (n, 3, 128, 128), dtype=torch.uint8),
        keys.DEPTH: torch.rand(n, 1, 128, 128),
        keys.SPECTROGRAM: torch.randn(n, 3, 65, 26),
        keys.SILENT: torch.tensor([[True], [False], [False], [True], [False]]),
        keys.POSE: torch.randn(n, 4),
        keys.AUDIO_BELIEF: torch.softmax(torch.randn(n, 21), -1),
        keys.PREV_ACTION: torch.randint(0, 4, (n,)),
        keys.LOCATION_BELIEF: torch.randn(n, 2),
        keys.PREV_POSE: torch.randn(n, 4),
        keys.IS_INIT: torch.tensor([[True], [False], [True], [False], [False]]),
        keys.VISION_SCORES: torch.rand(n, 45),
        keys.CATEGORY: torch.eye(21)[torch.randint(0, 21, (n,))],
        keys.RECURRENT_STATE: torch.randn(n, 8),
    }
    td = network_step(net)(TensorDict(inputs, [n]))
    assert not {keys.MEMORY_ENTRY, keys.STATE_FEATURES, keys.VISION_FEATURES} & set(td.keys())  # intermediates
    if net.spec.policy == "gru":
        order = (keys.RGB, keys.DEPTH, keys.SPECTROGRAM, keys.POSE, keys.PREV_ACTION, keys.RECURRENT_STATE)
        out = net(*(inputs[k] for k in order), inputs[keys.IS_INIT], inputs[keys.CATEGORY])
        torch.testing.assert_close(td[keys.NEXT, keys.RECURRENT_STATE], out.hidden, rtol=0, atol=0)
    else:
        out = net(
            *(inputs[k] for k in (keys.RGB, keys.DEPTH, keys.SPECTROGRAM, keys.SILENT, keys.POSE, keys.AUDIO_BELIEF)),
            *(inputs[k] for k in (keys.PREV_ACTION, keys.LOCATION_BELIEF, keys.PREV_POSE, keys.IS_INIT)),
            vision_scores=inputs[keys.VISION_SCORES],
        )
        torch.testing.assert_close(td[keys.NEXT, keys.LOCATION_BELIEF], out.location, rtol=0, atol=0)
        torch.testing.assert_close(td[keys.LOCATION_ESTIMATE], out.location_hat, rtol=0, atol=0)
        assert (keys.VISION_SCORES in network_step(net).in_keys) == net.spec.gen_v
        assert keys.VISION_GEN in network_step(net, memory_size=4).in_keys or not net.spec.gen_v
    torch.testing.assert_close(td[keys.LOGITS], out.logits, rtol=0, atol=0)
    torch.testing.assert_close(td[keys.VALUE_ESTIMATE], out.value, rtol=0, atol=0)


def test_the_policy_code_never_asks_the_network_what_it_has():
    """Variants are compositions: the TorchRL policy and the update never branch on the network's type or
    attributes (``isinstance``/``hasattr``/``getattr`` on ``net``)."""
    import ast
    from pathlib import Path

    import ksaven

    src = Path(ksaven.__file__).parent
    found = []
    files = ["train/policy.py", "train/ppo.py", "train/imitation.py", "train/parameters.py", "evaluate/trained.py"]
    for path in (src / f for f in files):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in ("isinstance", "hasattr", "getattr")
                and node.args
                and "net" in ast.unparse(node.args[0])
            ):
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "compose the variant's parts instead: " + "; ".join(found)
