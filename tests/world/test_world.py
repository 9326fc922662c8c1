import multiprocessing as mp
import warnings

import pytest

from ksaven.world import World
from ksaven.world.house import HouseWorld


def test_lazy_build_writes_files_that_a_new_world_reads(tmp_path):
    world = World(num_houses=5, cache_dir=tmp_path)
    assert not any(tmp_path.rglob("*.json.gz"))
    house = world.house(2)
    assert world.house_path(2).exists() and len(list(tmp_path.rglob("*.json.gz"))) == 1
    assert World(num_houses=5, cache_dir=tmp_path).house(2) == house
    assert World(num_houses=5, cache_dir=None).house(2) == house  # files hold exactly what is generated


def test_corrupt_cached_house_is_rebuilt_with_a_warning(tmp_path):
    world = World(num_houses=3, cache_dir=tmp_path)
    original = world.house(1)
    world.house_path(1).write_bytes(b"not gzip at all")
    with pytest.warns(UserWarning, match="rebuilding .*house_001.json.gz"):
        rebuilt = World(num_houses=3, cache_dir=tmp_path).house(1)
    assert rebuilt == original
    assert HouseWorld.load(world.house_path(1)) == original


def test_another_houses_file_in_its_place_is_rebuilt(tmp_path):
    world = World(num_houses=3, cache_dir=tmp_path)
    original, other = world.house(1), world.house(2)
    world.house_path(1).write_bytes(world.house_path(2).read_bytes())
    with pytest.warns(UserWarning, match="holds house_002 of seed \\[0, 2\\], not house_001"):
        rebuilt = World(num_houses=3, cache_dir=tmp_path).house(1)
    assert rebuilt == original != other and HouseWorld.load(world.house_path(1)) == original


def test_bad_house_index(tmp_path):
    with pytest.raises(IndexError, match="house index 7 is out of range for a world of 3 houses"):
        World(num_houses=3, cache_dir=None).house(7)
    with pytest.raises(ValueError, match="num_houses must be at least 1"):
        World(num_houses=0)


def _build(directory, index, queue):
    world = World(num_houses=4, cache_dir=directory)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no process may see a half-written file
        queue.put(world.house(index).to_dict())


def test_processes_building_the_same_house_at_once(tmp_path):
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_build, args=(tmp_path, 3, queue)) for _ in range(3)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert all(r == results[0] for r in results)
    assert HouseWorld.load(World(num_houses=4, cache_dir=tmp_path).house_path(3)).to_dict() == results[0]
