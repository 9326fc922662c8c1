"""Trained agents in the evaluator: rebuilt from a PPO checkpoint, behind the transforms they trained with."""

import dataclasses

import pytest
import torch

from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate import evaluate
from ksaven.evaluate.trained import TrainedAgent, load_trained_agent, sample_actions
from ksaven.train.policy import build_network

MODEL = {"d_model": 16, "heads": 2, "location_width": 4, "hidden": 16, "ears": "mid-side"}


def _checkpoint(path, fake_checkpoints, variant="ksaven", stage=1, memory_size=1, weights_seed=1, model=MODEL):
    audio, vision = fake_checkpoints
    torch.manual_seed(weights_seed)
    net = build_network(variant, **model)
    torch.nn.init.normal_(net.actor.weight, std=0.1)  # as if trained: the initial head is near-uniform (gain 0.01)
    config = {
        "variant": variant,
        "model": model,
        "audio_checkpoint": str(audio),
        "vision_checkpoint": str(vision),
        "memory_size": memory_size,
    }
    save_checkpoint(path, {"model": net.state_dict(), "variant": variant, "stage": stage, "config": config}, "ppo")
    return net


def test_inverse_cdf_sampling_follows_the_distribution():
    logits = torch.log(torch.tensor([0.1, 0.2, 0.3, 0.4]))
    u = torch.rand(40_000, generator=torch.Generator().manual_seed(0))
    counts = torch.bincount(sample_actions(logits.expand(len(u), 4), u), minlength=4) / len(u)
    assert torch.allclose(counts, torch.tensor([0.1, 0.2, 0.3, 0.4]), atol=0.01)


@pytest.mark.parametrize(("variant", "stage"), [("ksaven", 1), ("ksaven", 2), ("audiogoal", 1)])
def test_a_checkpoint_evaluates_the_same_episodes_the_same_way_at_any_batch_size(
    tmp_path, fake_checkpoints, small_world, test_episodes, variant, stage
):
    path = tmp_path / "last.pt"
    _checkpoint(path, fake_checkpoints, variant, stage, memory_size=4 if stage == 2 else 1)
    agent = load_trained_agent(path, seed=3)
    assert agent.memory_size == (4 if stage == 2 else 1)
    episodes = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:6])
    runs = [evaluate(agent, episodes, world=small_world, num_envs=n, max_steps=12, progress=False) for n in (1, 3)]
    assert [dataclasses.asdict(r) for r in runs[0]] == [dataclasses.asdict(r) for r in runs[1]]
    assert all(1 <= r.num_actions <= 12 for r in runs[0])
    paths = {tuple(r.path) for r in runs[0]}
    assert len(paths) > 1  # the policy acts; it does not replay one path


def test_greedy_and_other_seeds_change_the_actions(tmp_path, fake_checkpoints, small_world, test_episodes):
    path = tmp_path / "last.pt"
    _checkpoint(path, fake_checkpoints)
    episodes = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:4])

    def paths(agent):
        return [r.path for r in evaluate(agent, episodes, world=small_world, num_envs=4, max_steps=10, progress=False)]

    sampled = paths(load_trained_agent(path, seed=0))
    assert paths(load_trained_agent(path, seed=0)) == sampled
    assert paths(load_trained_agent(path, seed=1)) != sampled
    assert paths(load_trained_agent(path, greedy=True)) != sampled


def test_greedy_actions_are_the_policys_most_probable(fake_checkpoints, small_world, test_episodes):
    audio, vision = fake_checkpoints
    torch.manual_seed(0)
    net = build_network("savi", **MODEL)
    agent = TrainedAgent(net, audio_checkpoint=audio, greedy=True)
    env_agent = []

    def spy(td):
        agent(td)
        env_agent.append((td["logits"].argmax(-1).clone(), td["action"].clone()))
        return td

    spy.transform = agent.transform
    episodes = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:2])
    evaluate(spy, episodes, world=small_world, num_envs=2, max_steps=5, progress=False)
    assert env_agent and all(torch.equal(a, b) for a, b in env_agent)


def test_a_checkpoint_made_before_the_ears_option_reads_them_as_they_are(tmp_path, fake_checkpoints):
    path = tmp_path / "last.pt"
    older = {k: v for k, v in MODEL.items() if k != "ears"}
    net = _checkpoint(path, fake_checkpoints, model={**older, "ears": "left-right"})
    state = torch.load(path, weights_only=True)
    state["config"]["model"] = older  # as the checkpoints of earlier versions were written
    torch.save(state, path)
    agent = load_trained_agent(path)
    assert agent.net.locator.ears.ears == "left-right"
    for name, value in net.state_dict().items():
        torch.testing.assert_close(agent.net.state_dict()[name], value)


def test_a_missing_classifier_names_the_option(tmp_path, fake_checkpoints):
    path = tmp_path / "last.pt"
    _checkpoint(path, fake_checkpoints)
    with pytest.raises(FileNotFoundError, match="audio_checkpoint=.*nowhere.pt.*--audio-checkpoint"):
        load_trained_agent(path, audio_checkpoint=str(tmp_path / "nowhere.pt"))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_trained_agent(tmp_path / "absent.pt")


def test_ksaven_evaluate_takes_a_checkpoint(tmp_path, fake_checkpoints, monkeypatch, capsys):
    from ksaven import cli

    _checkpoint(tmp_path / "last.pt", fake_checkpoints, "savi", stage=2, memory_size=3)
    monkeypatch.chdir(tmp_path)
    argv = [
        "evaluate",
        "--cache",
        str(tmp_path / "cache"),
        "--num-houses",
        "10",
        "--quiet",
        "--num-episodes",
        "3",
        "--split",
        "SH/HS",
        "--agent",
        "random",
        "--agent",
        str(tmp_path / "last.pt"),
        "--out",
        "res",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "| savi (stage 2) |" in out and "| random |" in out
    assert (tmp_path / "res" / "savi-stage2" / "sh_hs.jsonl").read_text().count("\n") == 3
    assert cli.main(argv) == 0  # a second run reads the results back instead of running them again


def test_labelled_checkpoints_of_one_variant_get_rows_of_their_own(tmp_path, fake_checkpoints, monkeypatch, capsys):
    from ksaven import cli

    _checkpoint(tmp_path / "a.pt", fake_checkpoints, "savi")
    _checkpoint(tmp_path / "b.pt", fake_checkpoints, "savi")
    monkeypatch.chdir(tmp_path)
    argv = [
        "evaluate",
        "--cache",
        str(tmp_path / "cache"),
        "--num-houses",
        "10",
        "--quiet",
        "--num-episodes",
        "2",
        "--split",
        "SH/HS",
        "--agent",
        f"savi strict={tmp_path / 'a.pt'}",
        "--agent",
        f"savi paper={tmp_path / 'b.pt'}",
        "--out",
        "res",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "| savi strict |" in out and "| savi paper |" in out
    assert sorted(p.name for p in (tmp_path / "res").iterdir() if p.is_dir()) == ["savi_paper", "savi_strict"]
    assert cli.main([*argv[:-4], "--agent", "a/b=x.pt", "--out", "res"]) == 2
    assert "must be non-empty and have no '/'" in capsys.readouterr().err


def test_a_muted_checkpoint_is_a_row_of_its_own_that_hears_nothing(tmp_path, fake_checkpoints, monkeypatch, capsys):
    from ksaven import cli
    from ksaven.evaluate.recipe import load_agent
    from ksaven.transforms import MuteAudio

    _checkpoint(tmp_path / "last.pt", fake_checkpoints, "savi")
    agent, row, folder, info = load_agent(f"mute:{tmp_path / 'last.pt'}")
    assert row == "savi (stage 1, audio zeroed)" and folder == "savi-stage1-mute" and info["muted"] is True
    assert isinstance(agent.transform(2)[0], MuteAudio)
    assert not isinstance(load_agent(str(tmp_path / "last.pt"))[0].transform(2)[0], MuteAudio)
    monkeypatch.chdir(tmp_path)
    argv = [
        "evaluate",
        "--cache",
        str(tmp_path / "cache"),
        "--num-houses",
        "10",
        "--quiet",
        "--num-episodes",
        "2",
        "--split",
        "SH/HS",
        "--agent",
        "last.pt",
        "--agent",
        "heard nothing=mute:last.pt",
        "--out",
        "res",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "| savi (stage 1) |" in out and "| heard nothing |" in out


def test_checkpoints_of_several_training_seeds_make_one_row(tmp_path, fake_checkpoints, monkeypatch, capsys):
    import json

    import numpy as np

    from ksaven import cli
    from ksaven.evaluate.figures import read_evaluation

    for k in range(2):  # two "training seeds": other weights, the same variant
        _checkpoint(tmp_path / f"s{k}.pt", fake_checkpoints, "savi", weights_seed=10 + k)
    monkeypatch.chdir(tmp_path)
    common = [
        "evaluate",
        "--cache",
        str(tmp_path / "cache"),
        "--num-houses",
        "10",
        "--quiet",
        "--num-episodes",
        "4",
        "--split",
        "SH/HS",
        "--out",
        "res",
    ]
    argv = [
        *common,
        "--agent",
        "random",
        "--agent",
        "savi=s0.pt,s1.pt",
        "--agent",
        "one=s0.pt",
        "--agent",
        "two=s1.pt",
        "--compare",
        "savi",
        "random",
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "| savi |" in out and "mean over its 2 training runs (s0.pt, s1.pt)" in out
    runs = read_evaluation(tmp_path / "res")
    assert {"savi/train0", "savi/train1", "one", "two", "random"} <= set(runs)
    # each training run of the row is that checkpoint evaluated on its own
    assert [r.path for r in runs["savi/train0"]["SH/HS"]] == [r.path for r in runs["one"]["SH/HS"]]
    assert [r.path for r in runs["savi/train1"]["SH/HS"]] == [r.path for r in runs["two"]["SH/HS"]]
    assert [r.path for r in runs["one"]["SH/HS"]] != [r.path for r in runs["two"]["SH/HS"]]
    saved = json.loads((tmp_path / "res" / "table.json").read_text())
    assert saved["training_runs"] == {"savi": ["s0.pt", "s1.pt"]}
    table = saved["table"]
    dtg = [np.mean([r.distance_to_goal for r in runs[k]["SH/HS"]]) for k in ("one", "two")]
    assert dtg[0] != pytest.approx(dtg[1])
    assert table["savi"]["SH/HS"]["DTG"] == pytest.approx(np.mean(dtg))  # the mean over the runs' means
    assert table["savi"]["SH/HS"]["DTG low"] < table["savi"]["SH/HS"]["DTG high"]
    assert "savi - random" in (tmp_path / "res" / "comparison.md").read_text()
    assert cli.main(argv) == 0  # resumed: every run's results are read back
    capsys.readouterr()

    for bad, message in (
        ("s0.pt,s1.pt", "need a label naming their row: LABEL=PATH1,PATH2"),
        ("savi=s0.pt,,s1.pt", "an empty checkpoint between commas"),
        ("savi=s0.pt,s0.pt", "given more than once"),
    ):
        assert cli.main([*common, "--agent", bad]) == 2
        assert message in capsys.readouterr().err
    _checkpoint(tmp_path / "k.pt", fake_checkpoints, "ksaven")
    assert cli.main([*common, "--agent", "mixed=s0.pt,k.pt", "--out", "res2"]) == 2
    assert "ksaven stage 1, savi stage 1" in capsys.readouterr().err
    assert not (tmp_path / "res2").exists()  # refused before anything ran


def test_the_knowledge_graph_trained_with_travels_in_the_checkpoint(tmp_path, fake_checkpoints):
    from ksaven.kg import KnowledgeGraph
    from ksaven.kg.triples import graph_triples, write_triples

    triples = write_triples(graph_triples(KnowledgeGraph.from_tables())[::2], tmp_path / "kg_half.csv")
    model = {**MODEL, "knowledge_graph": str(triples)}
    trained = _checkpoint(tmp_path / "last.pt", fake_checkpoints, model=model).entry.gen_v.adjacency
    paper = build_network("ksaven", **MODEL).entry.gen_v.adjacency
    assert not torch.equal(trained, paper)
    triples.unlink()  # evaluation reads the graph from the weights, not from the file
    agent = load_trained_agent(tmp_path / "last.pt")
    assert torch.equal(agent.net.entry.gen_v.adjacency, trained)
    assert agent.info["knowledge_graph"] == str(triples)


def test_a_temperature_below_one_samples_a_sharper_distribution(tmp_path, fake_checkpoints, small_world, test_episodes):
    """The actions are the inverse CDF of softmax(logits / T) at the same draws: T = 1 is the policy's own, a
    small T its argmax, and the sampled share of the most probable action grows as T falls."""
    audio, _ = fake_checkpoints
    torch.manual_seed(0)
    net = build_network("savi", **MODEL)
    torch.nn.init.normal_(net.actor.weight, std=0.3)
    episodes = dataclasses.replace(test_episodes["SH/HS"], episodes=test_episodes["SH/HS"].episodes[:4])

    def agreement(temperature):
        agent = TrainedAgent(net, audio_checkpoint=audio, temperature=temperature)
        seen = []

        def spy(td):
            agent(td)
            seen.append((td["logits"].argmax(-1) == td["action"]).float())
            return td

        spy.transform = agent.transform
        evaluate(spy, episodes, world=small_world, num_envs=4, max_steps=12, progress=False)
        return torch.cat(seen).mean().item()

    shares = [agreement(t) for t in (1.0, 0.5, 1e-4)]
    assert shares[0] < shares[1] < shares[2] == 1.0
    with pytest.raises(ValueError, match="temperature=0.0: it must be positive"):
        TrainedAgent(net, audio_checkpoint=audio, temperature=0.0)


def test_the_temperature_names_the_row_and_keeps_its_results_apart(tmp_path, fake_checkpoints, small_world):
    from ksaven.evaluate.recipe import evaluate_agents

    path = tmp_path / "last.pt"
    _checkpoint(path, fake_checkpoints)
    kwargs = dict(world=small_world, out=tmp_path / "eval", splits=["SH/HS"], num_episodes=3, progress=False)
    plain = evaluate_agents([str(path)], **kwargs)
    sharp = evaluate_agents([str(path)], temperature=0.5, **kwargs)
    assert list(plain.table) == ["ksaven (stage 1)"] and list(sharp.table) == ["ksaven (stage 1, temperature 0.5)"]
    assert (tmp_path / "eval" / "ksaven-stage1").is_dir() and (tmp_path / "eval" / "ksaven-stage1-t0.5").is_dir()
