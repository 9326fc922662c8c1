"""A few PPO updates of a tiny K-SAVEN on the real env pipeline: finite losses, learning parameters, resume."""

import functools
from dataclasses import replace as dataclasses_replace

import pytest
import torch

from ksaven.checkpoints import load_checkpoint
from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.actor_critic import SMTActorCritic
from ksaven.modules.gen import GraphEncoderNetwork
from ksaven.modules.variants import variant
from ksaven.train.env import make_agent_env
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.world import World


def tiny_net(name="ksaven"):
    spec = variant(name)
    graph, emb = KnowledgeGraph.from_tables(), load_node_embeddings()
    torch.manual_seed(0)
    return SMTActorCritic(
        spec,
        GraphEncoderNetwork.from_graph(graph, emb, scored="all") if spec.gen_v else None,
        GraphEncoderNetwork.from_graph(graph, emb, scored="objects") if spec.gen_b else None,
        d_model=32,
        heads=4,
        location_width=4,
    )


@pytest.fixture
def checkpoints(fake_checkpoints):
    return fake_checkpoints


def env_factory(checkpoints, vision=True):
    return functools.partial(
        make_agent_env,
        2,
        audio_checkpoint=checkpoints[0],
        vision_checkpoint=checkpoints[1] if vision else None,
        world=World(num_houses=6),
        max_steps=10,
    )


def test_updates_are_finite_train_the_network_and_resume(tmp_path, checkpoints):
    net = tiny_net()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    config = PPOConfig(total_frames=32, frames_per_batch=16, checkpoint_every=1, logger="csv")
    summary = train_ppo(net, env_factory(checkpoints), config, tmp_path, progress=False)
    assert summary["frames"] == 32 and summary["updates"] == 2
    for name in ("train/loss_objective", "train/loss_critic", "train/loss_location", "train/loss_drr"):
        assert torch.isfinite(torch.tensor(summary[name])), name
    changed = {k for k, v in net.state_dict().items() if not torch.equal(v, before[k])}
    assert any(k.startswith("locator.") for k in changed), "the location predictor learns from its losses"
    assert any(k.startswith("smt.") for k in changed) and any(k.startswith("entry.gen_v.") for k in changed)
    state = load_checkpoint(tmp_path / "last.pt", "ppo")
    assert state["frames"] == 32 and state["variant"] == "ksaven"
    assert (tmp_path / "logs").exists()
    # resume: a new network loads the checkpoint and goes on to the new total
    again = tiny_net()
    summary = train_ppo(
        again,
        env_factory(checkpoints),
        PPOConfig(total_frames=48, frames_per_batch=16, logger=""),
        tmp_path,
        resume=True,
        progress=False,
    )
    assert summary["frames"] == 48 and summary["updates"] == 3


def test_savi_trains_without_vision_scores_or_a_drr_head(tmp_path, checkpoints):
    net = tiny_net("savi")
    summary = train_ppo(
        net,
        env_factory(checkpoints, vision=False),
        PPOConfig(total_frames=16, frames_per_batch=16, logger=""),
        tmp_path,
        progress=False,
    )
    assert summary["updates"] == 1 and "train/loss_drr" not in summary


def test_the_seq2seq_baseline_trains_its_gru(tmp_path, checkpoints):
    from ksaven.train.policy import build_network

    torch.manual_seed(0)
    net = build_network("audioobjectgoal", hidden=16)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    make_env = functools.partial(
        make_agent_env, 2, audio_checkpoint=checkpoints[0], world=World(num_houses=6), max_steps=10, recurrent_size=16
    )
    summary = train_ppo(
        net, make_env, PPOConfig(total_frames=16, frames_per_batch=16, logger=""), tmp_path, progress=False
    )
    assert summary["updates"] == 1 and "train/loss_location" not in summary
    assert any(not torch.equal(v, before[k]) for k, v in net.state_dict().items() if k.startswith("gru."))


def test_periodic_evaluation_is_logged_under_eval(tmp_path, checkpoints):
    from ksaven.evaluate.trained import PeriodicEvaluation
    from ksaven.world import build_episode_set

    world = World(num_houses=6)
    episodes = build_episode_set(world, "val", num_episodes=3)
    calls = []

    class Spy(PeriodicEvaluation):
        def __call__(self, net):
            calls.append(net.training)
            return super().__call__(net)

    evaluation = Spy(episodes, world, checkpoints[0], checkpoints[1], num_envs=3, max_steps=6)
    config = PPOConfig(total_frames=48, frames_per_batch=16, eval_every=2, logger="csv")
    net = tiny_net()
    summary = train_ppo(net, env_factory(checkpoints), config, tmp_path, progress=False, evaluation=evaluation)
    assert len(calls) == 2  # after update 2, and at the end (update 3)
    assert net.training, "the evaluation puts the network back in training mode"
    assert summary["eval/episodes"] == 3 and 0.0 <= summary["eval/success"] <= 1.0 and summary["eval/dtg"] >= 0
    logged = (tmp_path / "logs" / "scalars" / "eval" / "success.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in logged] == ["32", "48"]


def _run(tmp_path, checkpoints, total, resume=False, evaluation=None, eval_every=0):
    torch.manual_seed(123)  # the network's initial weights are the run's
    net = tiny_net()
    config = PPOConfig(
        total_frames=total, frames_per_batch=16, checkpoint_every=100, eval_every=eval_every, logger="csv"
    )
    summary = train_ppo(
        net, env_factory(checkpoints), config, tmp_path, resume=resume, progress=False, evaluation=evaluation
    )
    return net, summary


UPDATES = 20  # an uninterrupted run's; the interrupted ones resume for at least 15 more


@pytest.fixture(scope="module")
def uninterrupted(fake_checkpoints, tmp_path_factory):
    """The weights and logs of a run of UPDATES updates nothing stopped."""
    directory = tmp_path_factory.mktemp("whole")
    return _run(directory, fake_checkpoints, 16 * UPDATES)[0].state_dict(), _logs(directory)


def _logs(directory):
    """Every CSV log but the timings, as text."""
    root = directory / "logs"
    return {str(p.relative_to(root)): p.read_text() for p in sorted(root.rglob("*.csv")) if "time" not in p.parts}


def _same_run(resumed, directory, uninterrupted):
    weights, logs = uninterrupted
    for name, value in weights.items():  # bit for bit: nothing that feeds an update is lost or recomputed
        assert torch.equal(resumed.state_dict()[name], value), name
    assert _logs(directory) == logs  # every row once, with the same values


def test_a_resumed_run_is_the_uninterrupted_one_bit_for_bit(tmp_path, checkpoints, uninterrupted):
    _run(tmp_path / "split", checkpoints, 64)  # stops at 4 updates, checkpointing at its end
    with (tmp_path / "split" / "logs" / "scalars" / "train" / "entropy.csv").open("a") as f:
        f.write("80,0.5\n")  # as if killed after logging update 5, before its checkpoint
    resumed, summary = _run(tmp_path / "split", checkpoints, 16 * UPDATES, resume=True)
    assert summary["frames"] == 16 * UPDATES and summary["updates"] == UPDATES
    _same_run(resumed, tmp_path / "split", uninterrupted)


def test_sigterm_stops_after_the_update_with_a_checkpoint_and_resume_continues(tmp_path, checkpoints, uninterrupted):
    import signal

    def preempt(net):  # the scheduler's SIGTERM arrives during update 2's evaluation
        signal.raise_signal(signal.SIGTERM)
        return {}

    previous = signal.getsignal(signal.SIGTERM)
    _, summary = _run(tmp_path / "run", checkpoints, 64, evaluation=preempt, eval_every=2)
    assert summary["interrupted"] == "SIGTERM" and summary["updates"] == 2
    assert signal.getsignal(signal.SIGTERM) is previous, "the run puts the signal handlers back"
    state = load_checkpoint(tmp_path / "run" / "last.pt", "ppo")
    assert state["updates"] == 2 and state["collection"]["env"]["task"]["next_episode"] > 0
    resumed, summary = _run(tmp_path / "run", checkpoints, 16 * UPDATES, resume=True)
    assert summary["updates"] == UPDATES
    _same_run(resumed, tmp_path / "run", uninterrupted)


@pytest.mark.parametrize(
    "name", ["audiogoal", "ksaven-gen-b", "ksaven-gen-v", "ksaven-both-gens", "ksaven-both-gens-drr-delta"]
)
def test_every_other_variant_builds_and_takes_ppo_updates(tmp_path, checkpoints, name):
    """(ksaven, savi and audioobjectgoal are above.) Finite losses, and the parameters that train change."""
    from ksaven.modules.variants import variant as spec_of
    from ksaven.train.policy import build_network

    torch.manual_seed(0)
    net = build_network(name, d_model=16, heads=2, location_width=4, hidden=16)
    spec = spec_of(name)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    make_env = functools.partial(
        make_agent_env,
        2,
        audio_checkpoint=checkpoints[0],
        vision_checkpoint=checkpoints[1] if spec.gen_v else None,
        world=World(num_houses=6),
        max_steps=10,
        recurrent_size=16 if spec.policy == "gru" else 0,
    )
    summary = train_ppo(
        net, make_env, PPOConfig(total_frames=32, frames_per_batch=16, logger=""), tmp_path, progress=False
    )
    assert summary["updates"] == 2
    losses = {k: v for k, v in summary.items() if k.startswith("train/loss_")}
    assert losses and all(torch.isfinite(torch.tensor(v)) for v in losses.values())
    assert ("train/loss_drr" in summary) == spec.drr_head  # the GEN-only ablations train no DRR head
    changed = {k.split(".")[0] for k, v in net.state_dict().items() if not torch.equal(v, before[k])}
    assert "actor" in changed and "critic" in changed


def test_the_training_device_comes_from_the_config(tmp_path, checkpoints):
    from ksaven.train.ppo import training_device

    assert training_device("cpu") == torch.device("cpu")
    with pytest.raises(ValueError, match="expected cpu, cuda or cuda:<index>"):
        training_device("tpu")
    if not torch.cuda.is_available():  # here: a CUDA config is refused before anything is built or written
        with pytest.raises(ValueError, match="ppo.device=cuda but torch sees no CUDA device"):
            train_ppo(
                tiny_net(),
                env_factory(checkpoints),
                PPOConfig(total_frames=8, frames_per_batch=4, device="cuda"),
                tmp_path / "run",
                progress=False,
            )
        assert not (tmp_path / "run").exists()


def test_a_curriculum_caps_the_starts_of_the_first_updates_then_lifts(tmp_path, checkpoints, monkeypatch):
    from ksaven.envs.sources import SampledEpisodes

    drawn = []
    episode = SampledEpisodes.episode

    def spy(self, k):
        ep = episode(self, k)
        drawn.append((self.max_geodesic, ep.geodesic_distance))
        return ep

    monkeypatch.setattr(SampledEpisodes, "episode", spy)
    config = PPOConfig(total_frames=64, frames_per_batch=16, logger="csv", curriculum=[[0.5, 5.0]])
    train_ppo(tiny_net(), env_factory(checkpoints), config, tmp_path, progress=False)
    capped = [d for cap, d in drawn if cap == 5.0]
    free = [d for cap, d in drawn if cap is None]
    assert capped and all(d <= 5.0 for d in capped)
    assert free and max(free) > 5.0, "after half the frames the starts are the paper's again"
    logged = (tmp_path / "logs" / "scalars" / "train" / "max_start_distance.csv").read_text().splitlines()
    assert [line.split(",")[:2] for line in logged] == [["16", "5.0"], ["32", "5.0"]]
    with pytest.raises(ValueError, match="caps starts at 2.0 m"):
        train_ppo(
            tiny_net(),
            env_factory(checkpoints),
            PPOConfig(total_frames=16, curriculum=[[1.0, 2.0]]),
            tmp_path / "bad",
            progress=False,
        )


def test_collector_workers_collect_with_the_weights_of_the_last_update(tmp_path, checkpoints):
    """Two MultiSyncCollector workers: with one epoch of one minibatch, each update's PPO ratio is exactly 1
    only if the workers sampled the batch with the weights the previous update left."""
    import csv

    net = tiny_net()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    config = PPOConfig(
        total_frames=48,
        frames_per_batch=16,
        epochs=1,
        minibatches=1,
        lr=1e-2,
        logger="csv",
        collector_workers=2,
        curriculum=[[0.5, 5.0]],
    )
    summary = train_ppo(net, env_factory(checkpoints), config, tmp_path, progress=False)
    assert summary["frames"] == 48 and summary["updates"] == 3
    assert any(not torch.equal(v, before[k]) for k, v in net.state_dict().items())
    scalars = tmp_path / "logs" / "scalars" / "train"
    for name in ("max_ratio", "mean_ratio"):
        ratios = [float(row[1]) for row in csv.reader((scalars / f"{name}.csv").open())]
        assert len(ratios) == 3 and ratios == pytest.approx([1.0] * 3, abs=1e-4), name
    assert [row[1] for row in csv.reader((scalars / "max_start_distance.csv").open())] == ["5.0", "5.0"]
    state = load_checkpoint(tmp_path / "last.pt", "ppo")
    assert state["collection"] == {"workers": 2}
    with pytest.warns(UserWarning, match="episodes start afresh"):
        summary = train_ppo(
            tiny_net(),
            env_factory(checkpoints),
            dataclasses_replace(config, total_frames=64),
            tmp_path,
            resume=True,
            progress=False,
        )
    assert summary["frames"] == 64


def test_collector_workers_must_be_a_positive_whole_number(tmp_path, checkpoints):
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="ppo.collector_workers"):
            train_ppo(
                tiny_net(),
                env_factory(checkpoints),
                PPOConfig(total_frames=16, collector_workers=bad),
                tmp_path,
                progress=False,
            )


def test_on_workers_calls_every_workers_env_and_names_a_failure(checkpoints):
    from torchrl.collectors import MultiSyncCollector

    from ksaven.train.collection import on_workers

    collector = MultiSyncCollector(
        [env_factory(checkpoints)] * 2, None, frames_per_batch=8, total_frames=8, cat_results=0, use_buffers=True
    )
    try:
        assert on_workers(collector, "env.base_env.max_start_distance") == [None, None]
        on_workers(collector, "env.base_env.limit_start_distance", 5.0)
        assert on_workers(collector, "env.base_env.max_start_distance") == [5.0, 5.0]
        with pytest.raises(RuntimeError, match="worker 0 failed in env.base_env.no_such_method"):
            on_workers(collector, "env.base_env.no_such_method")
    finally:
        collector.shutdown()


@pytest.mark.parametrize("detached", [False, True])
def test_value_detached_keeps_the_value_loss_on_the_critic_head(tmp_path, detached):
    from ksaven.train.ppo import PPORun

    net = tiny_net("savi")
    PPORun(net, PPOConfig(value_detached=detached, logger=""), tmp_path)
    state = torch.randn(3, net.critic.in_features, requires_grad=True)  # the shared network's output
    net.critic(state).sum().backward()
    assert net.critic.weight.grad is not None  # the head learns either way
    assert (state.grad is None) == detached  # and the network under it only when not detached
