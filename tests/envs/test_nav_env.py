import functools

import numpy as np
import pytest
import torch
from torchrl.envs import ParallelEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from ksaven import keys
from ksaven.cache import CACHE_ENV
from ksaven.envs import FixedEpisodes, SemanticAudioVisualNavEnv
from ksaven.evaluate import OracleAgent, RandomWalkAgent
from ksaven.sensors import AudioSensor, EpisodeIdSensor, GoalSensor, OracleSensor, PoseSensor, default_sensors
from ksaven.world import World
from ksaven.world.navigation import MOVE_FORWARD, STOP, TURN_LEFT


def make_env(num_envs=1, episodes=None, oracle=False, num_houses=6, **kwargs):
    sensors = default_sensors() + ([OracleSensor()] if oracle else [])
    world = World(num_houses=num_houses)  # cached in the session's cache root, shared with worker processes
    return SemanticAudioVisualNavEnv(num_envs, world=world, episodes=episodes, sensors=sensors, **kwargs)


@pytest.mark.parametrize("num_envs", [1, 4])
def test_check_env_specs(num_envs):
    check_env_specs(make_env(num_envs, oracle=True))


@pytest.mark.parametrize("num_envs", [1, 4])
def test_check_env_specs_in_parallel_env(num_envs):
    make_env(1).reset()  # build the houses once, before the workers start
    env = ParallelEnv(2, functools.partial(make_env, num_envs), mp_start_method="spawn")
    try:
        check_env_specs(env)
    finally:
        env.close()


def test_specs_shapes_and_privileged_keys():
    env = make_env(3, oracle=True)
    assert env.observation_spec.shape == env.batch_size == torch.Size([3])
    assert env.observation_spec[keys.POSE].shape == (3, 4)
    assert env.observation_spec[keys.METRICS, keys.SPL].shape == (3, 1)
    # every privileged field but the label maps, whose sensor is not among these
    assert set(env.privileged_keys) == set(keys.PRIVILEGED) - {keys.OBJECT_LABELS, keys.REGION_LABELS}


def test_partial_reset_only_touches_flagged_rows():
    env = make_env(4)
    td = env.reset()
    for _ in range(3):
        td = step_mdp(env.step(td.set(keys.ACTION, torch.full((4,), TURN_LEFT))))
    before = td.clone()
    mask = torch.tensor([[False], [True], [False], [False]])
    after = env.reset(td.clone().set(keys.RESET, mask))
    for row in (0, 2, 3):
        torch.testing.assert_close(after[row][keys.POSE], before[row][keys.POSE])
        assert after[row][keys.EPISODE_ID] == before[row][keys.EPISODE_ID]
    assert after[1][keys.EPISODE_ID] == 4  # the fifth episode of the stream
    assert after[1][keys.POSE].tolist() == [0.0, 0.0, 0.0, 0.0]


def test_turning_keeps_position_and_collisions_leave_the_agent_in_place():
    env = make_env(1)
    td = env.reset()
    task = env.task
    node = int(task.node[0])
    while task.neighbors[0, task.node[0], task.heading[0]] >= 0:  # walk to a wall
        td = step_mdp(env.step(td.set(keys.ACTION, torch.tensor([MOVE_FORWARD]))))
    node = int(task.node[0])
    out = env.step(td.set(keys.ACTION, torch.tensor([MOVE_FORWARD])))
    assert int(task.node[0]) == node and out["next", keys.POSE][0, 3] == td[keys.POSE][0, 3] + 1
    torch.testing.assert_close(out["next", keys.POSE][0, :2], td[keys.POSE][0, :2])
    out = env.step(step_mdp(out).set(keys.ACTION, torch.tensor([TURN_LEFT])))
    torch.testing.assert_close(out["next", keys.POSE][0, :2], td[keys.POSE][0, :2])


def test_oracle_rewards_add_up_to_the_distance_and_the_success_bonus():
    env = make_env(1, oracle=True)
    td = env.reset()
    d0, n_star = env.task.d0[0], env.task.n_star[0]
    total, steps = 0.0, 0
    while True:
        td = env.step(OracleAgent()(td))
        total += float(td["next", keys.REWARD])
        steps += 1
        if td["next", keys.DONE].item():
            break
        td = step_mdp(td)
    assert steps == n_star
    assert total == pytest.approx(d0 - 0.01 * steps + 10.0, abs=1e-4)
    m = td["next", keys.METRICS]
    assert (m[keys.SUCCESS].item(), m[keys.SPL].item(), m[keys.SNA].item()) == (1.0, 1.0, 1.0)
    assert td["next", keys.TERMINATED].item() and not td["next", keys.TRUNCATED].item()


def test_the_facing_oracle_stops_on_a_viewpoint_with_the_goal_in_view():
    sensors = [PoseSensor(), EpisodeIdSensor(), OracleSensor(face_goal=True)]  # no need to see or hear
    env = SemanticAudioVisualNavEnv(4, world=World(num_houses=6), sensors=sensors)
    td = env.reset()
    task, ended, plain_stops = env.task, 0, 0
    while ended < 24:
        at = td[keys.AT_VIEWPOINT].squeeze(-1)
        action = td[keys.ORACLE_ACTION]
        plain_stops += int((at & (action != STOP)).sum())  # on a viewpoint, turning to see the goal
        for row in torch.nonzero(action == STOP).flatten().tolist():
            house, ep = task.house(row), task.episodes[row]
            i = list(house.viewpoints(ep.goal_object)).index(int(task.node[row]))
            assert house.viewpoint_headings(ep.goal_object)[i, task.heading[row]]
        out, td = env.step_and_maybe_reset(td.set(keys.ACTION, action))
        done = out["next", keys.DONE].squeeze(-1)
        assert (out["next", keys.METRICS, keys.SUCCESS].squeeze(-1)[done] == 1).all()
        ended += int(done.sum())
    assert plain_stops > 0  # some episodes reach a viewpoint facing away: the plain plan would Stop there


def test_stop_off_a_viewpoint_fails_and_metrics_are_zero_until_done():
    env = make_env(2)
    td = env.reset()
    td = env.step(td.set(keys.ACTION, torch.tensor([TURN_LEFT, STOP])))
    m = td["next", keys.METRICS]
    assert td["next", keys.DONE].tolist() == [[False], [True]]
    assert m[keys.SUCCESS].tolist() == [[0.0], [0.0]]  # the start is never a viewpoint
    assert m[keys.NUM_ACTIONS].tolist() == [[0.0], [1.0]]
    assert m[keys.DISTANCE_TO_GOAL][1].item() == pytest.approx(env.task.d0[1])
    assert td["next", keys.REWARD][1].item() == pytest.approx(-0.01)


def test_episodes_are_truncated_at_max_steps():
    env = make_env(1, max_steps=7)
    td = env.reset()
    for i in range(7):
        td = env.step(td.set(keys.ACTION, torch.tensor([TURN_LEFT])))
        assert td["next", keys.TRUNCATED].item() == (i == 6)
        td = step_mdp(td)
    assert not td[keys.TERMINATED].item()


def test_bad_actions_are_clear_errors():
    env = make_env(2)
    td = env.reset()
    with pytest.raises(ValueError, match="action 4 is out of range; expected 0 \\(Stop\\)"):
        env.step(td.set(keys.ACTION, torch.tensor([1, 4])))
    with pytest.raises(ValueError, match="action has shape \\(3,\\)"):
        env.step(_with_action(td, torch.tensor([1, 1, 1])))
    with pytest.raises(ValueError, match="actions must be integers"):
        env.step(_with_action(td, torch.tensor([1.0, float("nan")])))
    for one_hot in (torch.zeros(2, 4), torch.full((2, 4), float("nan")), torch.ones(2, 4)):
        with pytest.raises(ValueError, match="a single 1 and 3 zeros"):  # not Stop, which argmax would give
            env.step(_with_action(td, one_hot))


def _with_action(td, action):
    out = td.clone()
    out._tensordict[keys.ACTION] = action  # bypass the batch-size check, as a wrong policy would not
    return out


def test_one_hot_actions_are_accepted():
    env = make_env(2)
    td = env.reset()
    one_hot = torch.nn.functional.one_hot(torch.tensor([TURN_LEFT, TURN_LEFT]), 4).bool()
    out = env.step(_with_action(td, one_hot))
    assert out["next", keys.POSE][:, 2].tolist() == pytest.approx([np.pi / 2] * 2)


def _play(env, agent, num_episodes):
    """Per-episode metrics (by id) of the first ``num_episodes`` episodes an env starts."""
    results = {}
    td = env.reset()
    while not all(k in results for k in range(num_episodes)):
        td = env.step(agent(td))
        done = td["next", keys.DONE].reshape(-1)
        for row in done.nonzero().reshape(-1).tolist():
            eid = int(td[row][keys.EPISODE_ID])
            results.setdefault(eid, td[row]["next", keys.METRICS].to_dict())
        td = env.maybe_reset(step_mdp(td))
    return {k: {m: float(v) for m, v in r.items()} for k, r in results.items() if k < num_episodes}


def test_an_episode_gives_the_same_result_in_any_batch_slot(test_episodes):
    episodes = test_episodes["SH/HS"]
    world = World(num_houses=10, cache_dir=None)
    agent = RandomWalkAgent(seed=3)
    sensors = [PoseSensor(), EpisodeIdSensor(), AudioSensor(), GoalSensor(), OracleSensor()]  # no need to see
    one = _play(SemanticAudioVisualNavEnv(1, world=world, episodes=FixedEpisodes(episodes), sensors=sensors), agent, 12)
    sensors = [PoseSensor(), EpisodeIdSensor(), AudioSensor(), GoalSensor(), OracleSensor()]
    five = _play(
        SemanticAudioVisualNavEnv(5, world=world, episodes=FixedEpisodes(episodes), sensors=sensors), agent, 12
    )
    assert len(one) == 12 and one == five


def test_snapshot_and_restore_resume_exactly():
    env = make_env(3, oracle=True)
    agent = RandomWalkAgent(seed=1)
    td = env.reset()
    for _ in range(40):
        _, td = env.step_and_maybe_reset(agent(td))
    state = env.snapshot()
    trace = []
    for _ in range(60):
        out, td = env.step_and_maybe_reset(agent(td))
        trace.append(out["next"].clone())
    restored_env = make_env(3, oracle=True)
    td = restored_env.restore(state)
    for expected in trace:
        out, td = restored_env.step_and_maybe_reset(agent(td))
        assert (out["next"] == expected).all()


def test_seeding_restarts_the_training_stream():
    env = make_env(2)
    env.set_seed(5)
    first = env.reset()[keys.POSE].clone(), env.task.episodes[:]
    env.set_seed(5)
    again = env.reset()[keys.POSE].clone(), env.task.episodes[:]
    env.set_seed(6)
    env.reset()
    assert first[1] == again[1] and env.task.episodes != first[1]
    torch.testing.assert_close(first[0], again[0])


def test_the_env_with_no_arguments_builds_the_default_world_lazily(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))  # an empty cache, as on a fresh install
    env = SemanticAudioVisualNavEnv()
    td = env.rollout(5)
    assert td.batch_size[0] == 1 and 1 <= td.batch_size[1] <= 5
    assert env.world.num_houses == 85 and env.world.directory.is_relative_to(tmp_path)
    built = list((env.world.directory / "houses").glob("*.json.gz"))
    assert 1 <= len(built) < 85  # only the houses the first episodes needed


def test_a_start_distance_cap_applies_to_new_episodes_survives_a_snapshot_and_lifts():
    env = make_env(4, seed=2)
    env.reset()
    assert env.max_start_distance is None
    env.limit_start_distance(5.0)
    env.reset()
    assert env.max_start_distance == 5.0 and all(ep.geodesic_distance <= 5.0 for ep in env.task.episodes)
    env.set_seed(2)  # a re-seeded stream keeps the cap
    env.reset()
    assert all(ep.geodesic_distance <= 5.0 for ep in env.task.episodes)
    restored = make_env(4, seed=2)
    restored.restore(env.snapshot())
    assert restored.max_start_distance == 5.0
    restored.limit_start_distance(None)
    seen = []
    for _ in range(4):
        restored.reset()
        seen += [ep.geodesic_distance for ep in restored.task.episodes]
    assert max(seen) > 5.0
    with pytest.raises(ValueError, match="a fixed episode set; only sampled training episodes"):
        make_env(2, episodes="SH/HS").limit_start_distance(6.0)
