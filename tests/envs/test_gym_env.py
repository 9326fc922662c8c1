import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ksaven  # noqa: F401  (registers the gymnasium id)
from ksaven import keys
from ksaven.envs.gym_env import GYM_ID, SemanticAudioNavGymEnv
from ksaven.sensors import OracleSensor, default_sensors
from ksaven.world import World
from ksaven.world.navigation import STOP


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value is:UserWarning")  # audio is unbounded
def test_passes_gymnasiums_env_checker():
    check_env(SemanticAudioNavGymEnv(world=World(num_houses=6)), skip_render_check=True)


def test_make_with_the_registered_id_and_episode_end_info(small_world):
    env = gymnasium.make(GYM_ID, world=small_world, episodes="SH/HS", sensors=default_sensors() + [OracleSensor()])
    obs, info = env.reset(seed=0)
    assert set(obs) >= {keys.POSE, keys.CATEGORY, keys.AT_VIEWPOINT} and keys.EPISODE_ID in info
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(int(obs[keys.ORACLE_ACTION]))
        if terminated or truncated:
            break
    assert terminated and reward > 9
    assert {k: info[k] for k in ("success", "spl", "sna", "distance_to_goal")} == {
        "success": 1.0, "spl": 1.0, "sna": 1.0, "distance_to_goal": 0.0
    }  # fmt: skip
    assert "sws" in info
    obs, _ = env.reset()
    _, _, terminated, _, info = env.step(STOP)
    assert terminated and info["success"] == 0.0


def test_reset_with_a_seed_is_reproducible():
    env = SemanticAudioNavGymEnv(world=World(num_houses=6))
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_bad_action_is_a_clear_error():
    env = SemanticAudioNavGymEnv(world=World(num_houses=6))
    env.reset()
    with pytest.raises(ValueError, match="action 7 is not in Discrete\\(4\\)"):
        env.step(7)


def test_make_with_no_arguments_and_the_module_prefix():
    env = gymnasium.make("ksaven:ksaven/SemanticAudioNav-v0")  # imports ksaven itself
    obs, _ = env.reset(seed=1)
    assert obs[keys.POSE].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert env.observation_space.contains(obs)
