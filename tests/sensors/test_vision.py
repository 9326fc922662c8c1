import multiprocessing as mp
import warnings

import numpy as np
import pytest
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.sensors import EpisodeIdSensor, PoseSensor
from ksaven.sensors.vision import ViewCache, VisionSensor
from ksaven.world import World
from ksaven.world.house import generate_house
from ksaven.world.plotting import plot_top_down


@pytest.fixture(scope="module")
def tiny():
    """A small fixture house (about 50 nodes): tests never render a whole world."""
    return generate_house(11, "tiny", size_class="small")


def test_views_are_rendered_once_then_memory_mapped(tmp_path, tiny):
    cache = ViewCache(tmp_path)
    views = cache.views(tiny)
    n = tiny.nav.num_nodes
    assert views.rgb.shape == (n, 4, 3, 128, 128) and views.depth.shape == (n, 4, 1, 128, 128)
    assert isinstance(views.rgb, np.memmap) and views.depth.dtype == np.float16
    labels = views.labels()
    assert {k: v.shape for k, v in labels.items()} == dict.fromkeys(
        ("objects", "regions", "instances"), (n, 4, 128, 128)
    )
    again = ViewCache(tmp_path).views(tiny)  # a new cache reads the files, rendering nothing
    np.testing.assert_array_equal(again.rgb, views.rgb)
    assert len(list(tmp_path.rglob("meta.json"))) == 1


def test_a_corrupt_view_directory_is_rebuilt_with_a_warning(tmp_path, tiny):
    cache = ViewCache(tmp_path)
    original = np.array(cache.views(tiny).rgb)
    directory = cache.directory(tiny)
    (directory / "rgb.npy").write_bytes(b"broken")
    with pytest.warns(UserWarning, match="rebuilding the views"):
        rebuilt = ViewCache(tmp_path).views(tiny)
    np.testing.assert_array_equal(rebuilt.rgb, original)


def test_an_unwritable_cache_keeps_views_in_memory_with_a_warning(tmp_path, tiny):
    root = tmp_path / "not_a_directory"
    root.write_text("a file where the cache should be")  # no one, root included, can create folders in it
    with pytest.warns(UserWarning, match="kept in memory only"):
        views = ViewCache(root).views(tiny)
    assert views.rgb.shape[0] == tiny.nav.num_nodes and views.labels()["objects"].shape[0] == tiny.nav.num_nodes


def _load(root, seed, queue):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nobody may see a half-written directory
        queue.put(ViewCache(root).views(generate_house(seed, "tiny", size_class="small")).rgb.sum())


def test_processes_rendering_the_same_house_at_once(tmp_path):
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_load, args=(tmp_path, 11, queue)) for _ in range(2)]
    for p in procs:
        p.start()
    sums = [queue.get(timeout=300) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert sums[0] == sums[1]
    assert len(list(tmp_path.rglob("meta.json"))) == 1


def test_the_sensor_serves_the_current_view(tmp_path, tiny):
    world = World(num_houses=6, cache_dir=None)
    cache = ViewCache(tmp_path)
    sensors = [PoseSensor(), EpisodeIdSensor(), VisionSensor(cache, labels=True)]
    env = SemanticAudioVisualNavEnv(2, world=world, sensors=sensors)
    check_env_specs(env)
    td = env.reset()
    task = env.task
    for row in range(2):
        views = cache.views(task.house(row))
        node, heading = task.node[row], task.heading[row]
        np.testing.assert_array_equal(td[keys.RGB][row].numpy(), views.rgb[node, heading])
        np.testing.assert_allclose(td[keys.DEPTH][row].numpy(), views.depth[node, heading].astype(np.float32))
        np.testing.assert_array_equal(td[keys.OBJECT_LABELS][row].numpy(), views.labels()["objects"][node, heading])
    assert {keys.OBJECT_LABELS, keys.REGION_LABELS} <= set(env.privileged_keys)
    assert td[keys.RGB].dtype.is_floating_point is False and 0 <= float(td[keys.DEPTH].min())


def test_top_down_map(tmp_path, tiny):
    path = plot_top_down(tiny, tmp_path / "map.png", agent_path=[0, 1, 2], oracle_path=[0, 1], goal=0, start=0)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000
