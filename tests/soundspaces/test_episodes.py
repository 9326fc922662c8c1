"""SoundSpaces episodes as ksaven episodes, and their errors."""

import gzip
import json

import numpy as np
import pytest

from ksaven.soundspaces import SoundSpacesWorld
from ksaven.soundspaces.fixture import ID_OFFSET, SCENES
from ksaven.world import load_or_build_episode_set


def test_episodes_match_nodes_and_keep_soundspaces_fields(ss_world):
    episodes = load_or_build_episode_set(ss_world, "train")
    assert len(episodes) == 8 and [e.episode_id for e in episodes] == [0, 1, 2, 3, 10, 11, 12, 13]
    first = episodes[0]
    scene = ss_world.house(first.house)
    assert (first.scene_id, first.start_heading, first.sound_id) == ("scene_a", 0, "train/chair.wav")
    c, r = SCENES["scene_a"]["chair"]
    assert scene.node_ids[first.goal_object] == ID_OFFSET + r * 4 + c  # the source is goals[0].position's node
    assert first.goal_object in first.view_points
    for e in episodes:
        nav = ss_world.house(e.house).nav
        assert e.geodesic_distance == nav.distance_to(np.asarray(e.view_points))[e.start_node] > 0
        # the file counts moves only; n* is the plan's moves, turns and Stop where that is larger
        assert e.num_action > e.geodesic_distance
    assert (
        load_or_build_episode_set(ss_world, "val", num_episodes=3).episodes == ss_world.episode_set("val").episodes[:3]
    )
    distractors = [e for e in ss_world.episode_set("val") if e.distractor_sound_id]
    assert len(distractors) == 2  # one a scene, at the chair
    for e in distractors:
        c, r = SCENES[e.scene_id]["chair"]
        assert e.distractor_node_id == ID_OFFSET + r * 4 + c


def _rewrite(root, split, scene, change):
    path = root / "datasets" / "semantic_audionav" / "mp3d" / "v1" / split / "content" / f"{scene}.json.gz"
    data = json.loads(gzip.decompress(path.read_bytes()))
    change(data["episodes"][1])
    path.write_bytes(gzip.compress(json.dumps(data).encode()))
    return path


def test_a_position_that_is_no_node_names_the_file_episode_and_position(fresh_root):
    path = _rewrite(fresh_root, "train", "scene_b", lambda e: e.update(start_position=[9.5, 0.0, 9.5]))
    with pytest.raises(ValueError, match=rf"{path}: episode 11: start_position \[9.5, 0.0, 9.5\] matches no node"):
        SoundSpacesWorld(fresh_root).episode_set("train")


def test_a_view_point_that_is_no_node_is_named_too(fresh_root):
    path = _rewrite(fresh_root, "val", "scene_a", lambda e: e["goals"][0]["view_points"].append([0.1, 0.0, 0.1]))
    with pytest.raises(ValueError, match=rf"{path}: episode 1: a view point of goal 0 \[0.1, 0.0, 0.1\]"):
        SoundSpacesWorld(fresh_root).episode_set("val")


def test_unknown_split_and_bad_rotation_are_named(fresh_root):
    world = SoundSpacesWorld(fresh_root)
    with pytest.raises(ValueError, match="unknown split 'SH/HS'.*test, train, val"):
        world.episode_set("SH/HS")
    _rewrite(fresh_root, "val", "scene_a", lambda e: e.update(start_rotation=[0, 0.3, 0, 0.95]))
    with pytest.raises(ValueError, match="episode 1: start_rotation"):
        SoundSpacesWorld(fresh_root).episode_set("val")
