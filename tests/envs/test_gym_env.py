"""The gymnasium front-end, checked by its real clients: gymnasium's and stable-baselines3's env checkers,
SB3's PPO, ``gymnasium.make_vec`` (sync and async) and TorchRL's ``GymEnv`` on the registered id.

Episodes come from one small house of the session's small world, so the whole file renders one house."""

import doctest
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import ksaven  # noqa: F401  (registers the gymnasium id)
from ksaven import keys
from ksaven.envs import gym_env
from ksaven.envs.gym_env import GYM_ID, SemanticAudioNavGymEnv
from ksaven.envs.sources import SampledEpisodes
from ksaven.sensors import OracleSensor, default_sensors
from ksaven.world import EpisodeSampler
from ksaven.world.episodes import MAX_STEPS
from ksaven.world.navigation import STOP

AGENT_KEYS = {keys.RGB, keys.DEPTH, keys.AUDIO, keys.POSE}
HOUSE = 7  # a small seen house of the small world (39 nodes)


@pytest.fixture(scope="module")
def env_kwargs(small_world):
    """Training episodes of one small house, short episodes."""
    episodes = SampledEpisodes(EpisodeSampler(small_world, "train", houses=(HOUSE,), seed=0))
    return {"world": small_world, "episodes": episodes, "max_steps": 50}


def recorded_warnings(run) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run()
    return [f"{w.category.__name__}: {w.message}" for w in caught if not str(w.filename).endswith("pybullet.py")]


def test_passes_gymnasiums_env_checker_without_warnings(env_kwargs):
    env = gymnasium.make(GYM_ID, render_mode="rgb_array", **env_kwargs)
    assert recorded_warnings(lambda: check_env(env.unwrapped)) == []  # the render check included


# SB3's advice about its own default feature extractors, which flatten a float image and a 2-D array: the
# sensors' layout is the TorchRL env's, kept as it is
SB3_ADVICE = (
    "Your observation audio has an unconventional shape",
    "your observation depth is an image but its `dtype` is (float32)",
    "your observation space depth is an image but the upper and lower bounds are not in [0, 255]",
)


def test_passes_stable_baselines3_check_env_without_other_warnings(env_kwargs):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gymnasium.make(GYM_ID, **env_kwargs)
    found = recorded_warnings(lambda: sb3_check_env(env))
    assert [w for w in found if not any(advice in w for advice in SB3_ADVICE)] == []


def test_default_observation_holds_no_ground_truth_and_info_does(env_kwargs):
    env = gymnasium.make(GYM_ID, sensors=default_sensors() + [OracleSensor()], **env_kwargs)
    hidden = {*keys.PRIVILEGED, keys.EPISODE_ID, keys.CATEGORY}
    assert set(env.observation_space) == AGENT_KEYS
    obs, info = env.reset(seed=0)
    assert set(obs) == AGENT_KEYS and obs[keys.POSE].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert {keys.GOAL_REL, keys.SOUND_ON, keys.DRR, keys.AT_VIEWPOINT, keys.ORACLE_ACTION, keys.EPISODE_ID} <= set(info)
    for _ in range(MAX_STEPS):  # the oracle, fed from info: ground truth is still there for it
        obs, reward, terminated, truncated, info = env.step(int(info[keys.ORACLE_ACTION]))
        assert not hidden & set(obs) and env.observation_space.contains(obs)
        if terminated or truncated:
            break
    assert terminated and reward > 9
    assert {k: info[k] for k in ("success", "spl", "sna", "distance_to_goal")} == {
        "success": 1.0,
        "spl": 1.0,
        "sna": 1.0,
        "distance_to_goal": 0.0,
    }
    assert {"sws", keys.GOAL_REL, keys.SOUND_ON, keys.DRR, keys.AT_VIEWPOINT, keys.EPISODE_ID} <= set(info)
    assert info[keys.AT_VIEWPOINT].tolist() == [True] and info[keys.GOAL_REL].shape == (2,)
    obs, _ = env.reset()
    _, _, terminated, _, info = env.step(STOP)
    assert terminated and info["success"] == 0.0


def test_privileged_opt_in_puts_ground_truth_back(env_kwargs):
    plain = gymnasium.make(GYM_ID, sensors=default_sensors() + [OracleSensor()], **env_kwargs)
    oracle = gymnasium.make(
        GYM_ID, sensors=default_sensors() + [OracleSensor()], privileged=True, category=True, **env_kwargs
    )
    expected = AGENT_KEYS | {
        keys.GOAL_REL,
        keys.SOUND_ON,
        keys.DRR,
        keys.AT_VIEWPOINT,
        keys.ORACLE_ACTION,
        keys.ORACLE_OPTIMAL,
        keys.EPISODE_ID,
        keys.CATEGORY,
    }
    assert set(oracle.observation_space) == expected
    assert oracle.observation_space[keys.SOUND_ON] == gymnasium.spaces.MultiBinary(1)
    (obs, _), (plain_obs, info) = oracle.reset(seed=5), plain.reset(seed=5)
    assert set(obs) == expected and oracle.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[keys.AUDIO], plain_obs[keys.AUDIO])  # the same episode
    np.testing.assert_array_equal(obs[keys.GOAL_REL], info[keys.GOAL_REL])
    assert obs[keys.SOUND_ON].tolist() == [1] and obs[keys.EPISODE_ID].tolist() == [info[keys.EPISODE_ID]]
    assert obs[keys.CATEGORY].sum() == 1.0 and info[keys.CATEGORY].sum() == 1.0


def test_spaces_are_honest_and_standard(env_kwargs):
    env = gymnasium.make(GYM_ID, **env_kwargs)
    space = env.observation_space
    assert (space[keys.AUDIO].low.min(), space[keys.AUDIO].high.max()) == (-1.0, 1.0)
    assert space[keys.POSE].low.tolist() == pytest.approx([-50, -50, -np.pi, 0])
    assert space[keys.POSE].high.tolist() == pytest.approx([50, 50, np.pi, 50])
    assert all(s.is_bounded() for s in space.values())


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_unseeded_vector_copies_differ_and_a_seeded_reset_is_reproducible(env_kwargs, mode):
    # async under fork (the platform's default without torchrl), from a process that ran the audio sensor's
    # FFT first: torch's thread pool does not survive a fork, and the workers' first FFT used to hang
    gymnasium.make(GYM_ID, **env_kwargs).reset(seed=0)
    vector_kwargs = {"context": "fork"} if mode == "async" else {}
    envs = gymnasium.make_vec(GYM_ID, 3, vectorization_mode=mode, vector_kwargs=vector_kwargs, **env_kwargs)
    wait = {"timeout": 120} if mode == "async" else None

    def reset(seed=None):
        if wait is None:
            return envs.reset(seed=seed)[0]
        envs.reset_async(seed=seed)
        return envs.reset_wait(**wait)[0]

    def step(actions):
        if wait is None:
            return envs.step(actions)[0]
        envs.step_async(actions)
        return envs.step_wait(**wait)[0]

    try:
        audio = reset()[keys.AUDIO]
        assert not any(np.array_equal(audio[i], audio[j]) for i, j in ((0, 1), (0, 2), (1, 2)))
        first = reset(seed=7)
        after_first = step(np.array([1, 2, 3]))
        again = reset(seed=7)
        after_again = step(np.array([1, 2, 3]))
        for key in AGENT_KEYS:
            np.testing.assert_array_equal(first[key], again[key])
            np.testing.assert_array_equal(after_first[key], after_again[key])
        assert not np.array_equal(first[keys.AUDIO][0], first[keys.AUDIO][1])  # seeds 7 and 8
    finally:
        envs.close(**({} if wait is None else {"terminate": True}))


def test_reset_with_a_seed_is_reproducible_and_a_constructor_seed_fixes_the_stream(env_kwargs):
    env = SemanticAudioNavGymEnv(**env_kwargs)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    c, _ = SemanticAudioNavGymEnv(seed=11, **env_kwargs).reset()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
        np.testing.assert_array_equal(a[key], c[key])


@pytest.mark.parametrize("privileged", [False, True])
def test_torchrl_gymenv_on_the_id_passes_check_env_specs(env_kwargs, privileged):
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(GYM_ID, privileged=privileged, **env_kwargs)
    check_env_specs(env, seed=0)
    ground_truth = {keys.GOAL_REL, keys.SOUND_ON, keys.DRR, keys.EPISODE_ID} if privileged else set()
    assert set(env.observation_spec.keys()) == AGENT_KEYS | ground_truth


@pytest.fixture
def one_torch_thread():
    """Tiny networks run faster on one thread, and far faster on a machine whose cores are busy."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_stable_baselines3_ppo_runs_on_what_an_agent_may_read(env_kwargs, one_torch_thread):
    from stable_baselines3 import PPO

    env = gymnasium.make(GYM_ID, **env_kwargs)
    policy_kwargs = {"net_arch": [8], "features_extractor_kwargs": {"cnn_output_dim": 8}}
    model = PPO(
        "MultiInputPolicy",
        env,
        n_steps=96,
        batch_size=48,
        n_epochs=1,
        policy_kwargs=policy_kwargs,
        device="cpu",
        seed=0,
    )
    model.learn(total_timesteps=192)
    assert model.num_timesteps == 192
    assert set(model.policy.features_extractor.extractors) == AGENT_KEYS


def test_render_returns_the_egocentric_view(env_kwargs):
    env = gymnasium.wrappers.RenderCollection(gymnasium.make(GYM_ID, render_mode="rgb_array", **env_kwargs))
    obs, _ = env.reset(seed=0)
    seen = [obs[keys.RGB]]
    for action in (2, 1, 3):
        seen.append(env.step(action)[0][keys.RGB])
    frames = env.render()
    assert len(frames) == 4 and frames[0].shape == (128, 128, 3) and frames[0].dtype == np.uint8
    for frame, rgb in zip(frames, seen):
        np.testing.assert_array_equal(frame, rgb.transpose(1, 2, 0))
    assert not np.array_equal(frames[0], frames[1])  # turning changes the view
    with pytest.raises(ValueError, match="render_mode='human' is not supported"):
        SemanticAudioNavGymEnv(render_mode="human", **env_kwargs)


def test_record_video_writes_a_video(env_kwargs, tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo writes with moviepy")
    env = gymnasium.make(GYM_ID, render_mode="rgb_array", **{**env_kwargs, "max_steps": 6})
    env = gymnasium.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda episode: True)
    env.reset(seed=0)
    truncated = False
    while not truncated:
        truncated = env.step(2)[3]
    env.close()
    assert [p.suffix for p in (tmp_path / "videos").iterdir()] == [".mp4"]


def test_bad_action_is_a_clear_error(env_kwargs):
    env = SemanticAudioNavGymEnv(**env_kwargs)
    env.reset()
    with pytest.raises(ValueError, match="action 7 is not in Discrete\\(4\\)"):
        env.step(7)
    for bad in (1.5, "1", True, float("nan"), np.array([1])):  # none is silently turned into an action
        with pytest.raises(ValueError, match="is not in Discrete"):
            env.step(bad)
    env.step(np.float64(2.0))  # an integral value of any numeric type is that action


def test_make_with_no_arguments_and_the_module_prefix():
    env = gymnasium.make("ksaven:ksaven/SemanticAudioNav-v0")  # imports ksaven itself; builds no house yet
    assert env.spec.max_episode_steps == MAX_STEPS and env.unwrapped.task.max_steps == MAX_STEPS
    assert set(env.observation_space) == AGENT_KEYS


def test_make_leaves_the_multiprocessing_start_method_as_it_was():
    # a fresh interpreter: here torchrl is imported already
    script = f"""
import multiprocessing, sys
import gymnasium, ksaven
from ksaven.world import World
assert "torchrl" not in sys.modules, "import ksaven imports torchrl"
before = multiprocessing.get_start_method(allow_none=True)
gymnasium.make({GYM_ID!r}, world=World(num_houses=6, cache_dir=None))
assert "torchrl" in sys.modules  # the import this test is about did happen
print(before, multiprocessing.get_start_method(allow_none=True))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["None", "None"]


def test_docstring_examples():
    assert doctest.testmod(gym_env, optionflags=doctest.ELLIPSIS).failed == 0
