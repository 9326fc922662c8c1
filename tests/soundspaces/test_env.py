"""ksaven's env, transforms, gym id, evaluator and command line over a SoundSpaces root."""

import gymnasium
import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import cli, keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.evaluate import evaluate, make_agent
from ksaven.transforms import BinauralSpectrogram
from ksaven.world.navigation import MOVE_FORWARD, TURN_LEFT


def test_check_env_specs_with_default_sensors_and_the_spectrogram(ss_world):
    env = SemanticAudioVisualNavEnv(3, world=ss_world)  # the world's sensors: views from files, SoundSpaces' audio
    check_env_specs(env)
    check_env_specs(TransformedEnv(SemanticAudioVisualNavEnv(2, world=ss_world, episodes="val"), BinauralSpectrogram()))
    td = env.reset()
    assert td[keys.RGB].shape == (3, 3, 128, 128) and td[keys.AUDIO].shape == (3, 2, 16000)


@pytest.mark.parametrize("split", ["train", "val"])
def test_the_oracle_scores_100_on_every_episode_and_the_random_walk_finishes(ss_world, split):
    episodes = ss_world.episode_set(split)
    results = evaluate(make_agent("oracle"), episodes, world=ss_world, num_envs=3, progress=False)
    assert [(r.success, r.spl, r.sna) for r in results] == [(1.0, 1.0, 1.0)] * len(episodes)
    assert all(r.distance_to_goal == 0.0 for r in results)
    walks = evaluate(make_agent("random", seed=1), episodes, world=ss_world, num_envs=3, progress=False)
    assert [r.episode_id for r in walks] == [e.episode_id for e in episodes]


def test_the_gym_id_takes_a_data_root(ss_root):
    env = gymnasium.make("ksaven/SemanticAudioNav-v0", data=f"soundspaces:{ss_root}", episodes="val")
    obs, info = env.reset(seed=0)
    assert obs["rgb"].shape == (3, 128, 128) and obs["audio"].shape == (2, 16000)
    obs, *_ = env.step(1)
    env.close()
    with pytest.raises(ValueError, match="unknown SoundSpaces dataset 'habitat'"):
        gymnasium.make("ksaven/SemanticAudioNav-v0", data=f"soundspaces/habitat:{ss_root}")


def test_ksaven_evaluate_on_a_root_prints_the_usual_table(ss_root, tmp_path, capsys):
    out = tmp_path / "res"
    argv = ["evaluate", "--data", f"soundspaces:{ss_root}", "--split", "train", "--agent", "oracle"]
    assert cli.main([*argv, "--agent", "random", "--out", str(out), "--quiet", "--num-envs", "4"]) == 0
    text = capsys.readouterr().out
    assert "| Method | train SR | train SPL | train SNA | train DTG | train SWS |" in text
    assert "| oracle | 100.0 | 100.0 | 100.0 | 0.00 |" in text and "| random |" in text
    assert (out / "oracle" / "train.jsonl").read_text().count("\n") == 8
    assert cli.main([*argv, "--split", "SH/HS", "--out", str(out)]) == 2
    assert "unknown split 'SH/HS'" in capsys.readouterr().err


def test_actions_move_on_the_graph(ss_world):
    env = SemanticAudioVisualNavEnv(1, world=ss_world, sensors=[])
    td = env.reset()
    for _ in range(6):
        node, heading = int(env.task.node[0]), int(env.task.heading[0])
        ahead = ss_world.house(env.task.house_index[0]).nav.neighbors[node, heading]
        td = env.step(td.set(keys.ACTION, torch.tensor([MOVE_FORWARD])))["next"]
        assert int(env.task.node[0]) == (node if ahead < 0 else ahead)
        td = env.step(td.set(keys.ACTION, torch.tensor([TURN_LEFT])))["next"]
        assert int(env.task.heading[0]) == (heading + 1) % 4


def test_snapshot_and_restore_resume_exactly(ss_world):
    env = SemanticAudioVisualNavEnv(2, world=ss_world, episodes="val")
    td = env.reset()
    actions = [torch.tensor([a, b]) for a, b in ((1, 2), (2, 1), (1, 1), (3, 1))]
    td = env.step(td.set(keys.ACTION, actions[0]))["next"]
    state = env.snapshot()
    after = [env.step(td.set(keys.ACTION, a))["next"][keys.AUDIO].clone() for a in actions[1:]]
    other = SemanticAudioVisualNavEnv(2, world=ss_world, episodes="val")
    td = other.restore(state)
    again = [other.step(td.set(keys.ACTION, a))["next"][keys.AUDIO].clone() for a in actions[1:]]
    assert all(torch.equal(x, y) for x, y in zip(after, again))


def test_the_evaluate_recipe_takes_data(ss_root, tmp_path):
    from ksaven.evaluate.recipe import EvaluateConfig, run_evaluate

    config = EvaluateConfig(
        out_dir=str(tmp_path), agents=["oracle"], splits=["val"], num_envs=2, data=f"soundspaces:{ss_root}"
    )
    evaluation = run_evaluate(config, progress=False)
    cell = evaluation.table["oracle"]["val"]
    assert (cell["SR"], cell["SPL"], cell["SNA"], cell["n"]) == (100.0, 100.0, 100.0, 4)


def test_an_episode_starting_on_a_view_point_is_a_perfect_oracle_episode(fresh_root):
    import gzip
    import json

    from ksaven.soundspaces import SoundSpacesWorld

    path = fresh_root / "datasets" / "semantic_audionav" / "mp3d" / "v1" / "val" / "content" / "scene_a.json.gz"
    data = json.loads(gzip.decompress(path.read_bytes()))
    data["episodes"][0]["start_position"] = data["episodes"][0]["goals"][0]["view_points"][0]
    path.write_bytes(gzip.compress(json.dumps(data).encode()))
    world = SoundSpacesWorld(fresh_root)
    episodes = world.episode_set("val")
    assert episodes[0].geodesic_distance == 0.0
    results = evaluate(make_agent("oracle"), episodes, world=world, num_envs=2, progress=False)
    assert [(r.success, r.spl, r.sna) for r in results] == [(1.0, 1.0, 1.0)] * len(episodes)
