import numpy as np
import pytest
from scipy import stats

from ksaven import ontology
from ksaven.files import FileFormatError
from ksaven.world import EpisodeSampler, World, build_episode_set, load_episodes, save_episodes
from ksaven.world.episodes import (
    DURATION_MAX,
    DURATION_MIN,
    MAX_OFFSET,
    episode_set_path,
    load_or_build_episode_set,
    sound_duration,
)


def _check_episode(world, ep, split_name, object_split="default"):
    split = ontology.episode_split(split_name)
    house = world.house(ep.house)
    nav = house.nav
    vps = house.viewpoints(ep.goal_object)
    assert ep.house in world.house_indices(split.houses)
    assert ep.object_category in ontology.split_objects(split, ontology.object_split(object_split))
    assert house.objects[ep.goal_object].category == ep.object_category
    assert tuple(vps.tolist()) == ep.view_points and len(vps) > 0
    assert ep.start_node not in ep.view_points
    d0 = nav.distance_to(vps)[ep.start_node]
    assert ep.geodesic_distance == d0 > 4.0
    nearest = vps[np.argmin(nav.geodesic[ep.start_node, vps])]
    euclid = np.linalg.norm(nav.positions[ep.start_node] - nav.positions[nearest])
    assert d0 > 1.1 * euclid
    assert ep.clip in ontology.clip_indices(split.clips)
    assert 0 <= ep.offset < MAX_OFFSET and DURATION_MIN <= ep.duration <= DURATION_MAX
    assert ep.num_action >= d0 + 1  # at least the moves and the Stop
    assert ep.sound_id == f"{ep.object_category}/{ep.clip:02d}"


def test_every_sampled_episode_meets_the_rules(small_world, test_episodes):
    for split, episodes in test_episodes.items():
        for ep in episodes:
            _check_episode(small_world, ep, split)
    sampler = EpisodeSampler(small_world, "train", object_split="seeded-2", seed=4)
    for ep in sampler.episodes(60):
        _check_episode(small_world, ep, "train", "seeded-2")


def test_episode_k_does_not_depend_on_draw_order(small_world):
    a = EpisodeSampler(small_world, "UH/HS", seed=1)
    b = EpisodeSampler(small_world, "UH/HS", seed=1)
    forward = [a.episode(k) for k in range(10)]
    backward = [b.episode(k) for k in reversed(range(10))][::-1]
    assert forward == backward
    assert EpisodeSampler(small_world, "UH/HS", seed=2).episodes(10) != forward


def test_durations_follow_the_clipped_normal(small_world):
    rng = np.random.default_rng(0)
    draws = np.array([sound_duration(rng) for _ in range(20000)])
    values = np.arange(DURATION_MIN, 60)
    # P(round(clip(X, 5, 500)) = v) for X ~ N(15, 9)
    cdf = stats.norm(15, 9).cdf
    probs = cdf(values + 0.5) - cdf(values - 0.5)
    probs[0] = cdf(DURATION_MIN + 0.5)  # everything below 5 is clipped to 5
    observed = np.array([(draws == v).sum() for v in values])
    expected = probs / probs.sum() * observed.sum()
    assert stats.chisquare(observed, expected).pvalue > 1e-3
    a = (DURATION_MIN - 15) / 9  # the clipped normal's mean (the clip at 500 is negligible)
    clipped_mean = DURATION_MIN * stats.norm.cdf(a) + 15 * stats.norm.sf(a) + 9 * stats.norm.pdf(a)
    assert abs(draws.mean() - clipped_mean) < 0.2
    episodes = EpisodeSampler(small_world, "train", seed=9).episodes(1500)
    assert abs(np.mean([ep.duration for ep in episodes]) - clipped_mean) < 0.9  # four standard errors


def test_same_seed_gives_byte_identical_files(tmp_path):
    paths = []
    for name in ("a", "b"):
        world = World(num_houses=6, cache_dir=tmp_path / name)
        episodes = build_episode_set(world, "SH/HS", num_episodes=30, seed=3)
        paths.append(save_episodes(tmp_path / f"{name}.json.gz", episodes, world))
    assert paths[0].read_bytes() == paths[1].read_bytes()
    other = build_episode_set(World(num_houses=6, cache_dir=None), "SH/HS", num_episodes=30, seed=4)
    assert other.episodes != load_episodes(paths[0]).episodes


def test_files_round_trip_with_soundspaces_field_names(tmp_path, small_world, test_episodes):
    episodes = test_episodes["SH/US"]
    path = save_episodes(tmp_path / "e.json.gz", episodes, small_world)
    loaded = load_episodes(path)
    assert loaded.episodes == episodes.episodes and loaded.split == "SH/US"
    import gzip
    import json

    first = json.loads(gzip.decompress(path.read_bytes()))["episodes"][0]
    for field in (
        "episode_id",
        "scene_id",
        "start_position",
        "start_rotation",
        "goals",
        "object_category",
        "sound_id",
        "offset",
        "duration",
        "info",
    ):
        assert field in first
    assert {"geodesic_distance", "num_action"} <= set(first["info"])
    assert "view_points" in first["goals"][0]


def test_cached_sets_are_reused_and_stale_ones_rebuilt(tmp_path):
    world = World(num_houses=6, cache_dir=tmp_path)
    built = load_or_build_episode_set(world, "val", num_episodes=12)
    path = episode_set_path(world, "val")
    stamp = path.stat().st_mtime_ns
    assert load_or_build_episode_set(world, "val", num_episodes=12).episodes == built.episodes
    assert path.stat().st_mtime_ns == stamp
    path.write_bytes(b"garbage")
    with pytest.warns(UserWarning, match="rebuilding"):
        assert load_or_build_episode_set(world, "val", num_episodes=12).episodes == built.episodes


def test_bad_episode_files_and_splits(tmp_path, small_world):
    with pytest.raises(FileNotFoundError, match="episode file .*nope.json.gz does not exist"):
        load_episodes(tmp_path / "nope.json.gz")
    from ksaven.files import write_json_gz

    write_json_gz(tmp_path / "old.json.gz", {"kind": "ksaven-episodes", "format_version": 0})
    with pytest.raises(FileFormatError, match="format version 0"):
        load_episodes(tmp_path / "old.json.gz")
    write_json_gz(tmp_path / "other.json.gz", {"episodes": []})
    with pytest.raises(FileFormatError, match="not a ksaven episode file"):
        load_episodes(tmp_path / "other.json.gz")
    with pytest.raises(ValueError, match="unknown split 'US/HS'"):
        EpisodeSampler(small_world, "US/HS")
    with pytest.raises(ValueError, match="unknown object split 'none'"):
        EpisodeSampler(small_world, "val", object_split="none")


def test_a_start_distance_cap_keeps_the_rules_and_is_deterministic(small_world):
    capped = EpisodeSampler(small_world, "train", seed=3, max_geodesic=6.0)
    episodes = capped.episodes(30)
    for ep in episodes:
        _check_episode(small_world, ep, "train")
        assert ep.geodesic_distance <= 6.0
    assert EpisodeSampler(small_world, "train", seed=3, max_geodesic=6.0).episodes(30) == episodes
    free = EpisodeSampler(small_world, "train", seed=3).episodes(30)
    assert max(ep.geodesic_distance for ep in free) > 6.0  # the cap is what kept them near
    with pytest.raises(ValueError, match=r"max_geodesic=3.5 m leaves no valid start.*more than 4.0 m"):
        EpisodeSampler(small_world, "train", max_geodesic=3.5)
