"""Both scene-observation writers read into ksaven's view format, and served by the vision sensor."""

import numpy as np
import pytest
import torch

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.sensors import VisionSensor
from ksaven.soundspaces import SoundSpacesWorld
from ksaven.soundspaces.fixture import view_colour
from ksaven.soundspaces.observations import SceneViewCache
from ksaven.world.navigation import MOVE_FORWARD, TURN_LEFT


@pytest.mark.parametrize("house", [0, 1])  # scene_a: raw RGBA and metres at 128; scene_b: Observations at 64
def test_views_of_both_writers(ss_world, house):
    scene = ss_world.house(house)
    views = scene.views()
    assert views.rgb.shape == (12, 4, 3, 128, 128) and views.depth.shape == (12, 4, 1, 128, 128)
    for node, node_id in enumerate(scene.node_ids):
        for h in range(4):
            assert (views.rgb[node, h].reshape(3, -1) == np.array(view_colour(node_id, 90 * h))[:, None]).all()
            assert np.allclose(views.depth[node, h], (node_id + 1) / 20, atol=1e-3)


def test_the_vision_sensor_serves_the_view_of_node_and_heading(ss_world):
    env = SemanticAudioVisualNavEnv(2, world=ss_world, sensors=[VisionSensor(SceneViewCache())])
    td = env.reset()
    for action in (TURN_LEFT, MOVE_FORWARD, TURN_LEFT, MOVE_FORWARD):
        for row in range(2):
            scene = ss_world.house(env.task.house_index[row])
            node_id, h = scene.node_ids[env.task.node[row]], int(env.task.heading[row])
            assert td[keys.RGB][row, :, 0, 0].tolist() == list(view_colour(node_id, 90 * h))
        td = env.step(td.set(keys.ACTION, torch.tensor([action, action])))["next"]


def test_a_missing_observation_file_is_named_when_vision_needs_it(fresh_root):
    path = fresh_root / "scene_observations" / "mp3d" / "scene_a.pkl"
    path.unlink()
    world = SoundSpacesWorld(fresh_root)  # the oracle and the random walk need no views
    with pytest.raises(FileNotFoundError, match=str(path)):
        world.house(0).views()
