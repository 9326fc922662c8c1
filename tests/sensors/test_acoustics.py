import numpy as np
import pytest
from scipy import stats

from ksaven.sensors.acoustics import (
    RIR_LENGTH,
    SAMPLE_RATE,
    AcousticModel,
    SpectrumCache,
    drr,
    interaural,
)
from ksaven.world import World
from ksaven.world.floorplan import Room
from ksaven.world.furnishing import SceneObject
from ksaven.world.house import HouseWorld


def two_rooms(door_y: int) -> HouseWorld:
    """Rooms x in [0, 4) and [4, 8), y in [0, 6), joined by one door in the wall x = 4 at row ``door_y``;
    a source object near the wall at (3.7, 1.5)."""
    room_map = np.zeros((6, 8), dtype=np.int16)
    room_map[:, 4:] = 1
    rooms = [Room("living room", 0, 0, 4, 6), Room("kitchen", 4, 0, 8, 6)]
    source = SceneObject("chair", 0, (3.5, 1.3, 0.0, 3.9, 1.7, 0.9))
    return HouseWorld("two_rooms", room_map, rooms, [(3, door_y, 4, door_y)], [source], seed=(1,))


def _energy(rir):
    return float(np.square(rir.astype(np.float64)).sum())


def test_a_wall_between_is_quieter_than_a_door_between():
    receiver = (5, 1)  # the cell just across the wall from the source
    closed, open_ = two_rooms(door_y=5), two_rooms(door_y=1)
    e_closed = _energy(AcousticModel(closed).rir(0, closed.nav.node_index[receiver[1], receiver[0]], 0))
    e_open = _energy(AcousticModel(open_).rir(0, open_.nav.node_index[receiver[1], receiver[0]], 0))
    assert e_open > 2 * e_closed


def test_a_source_to_the_left_is_louder_and_earlier_in_the_left_ear():
    house = two_rooms(door_y=5)
    node = house.nav.node_index[1, 1]  # (1.5, 1.5) in the source's room: the source lies along +x
    model = AcousticModel(house)
    facing_minus_y = model.rir(0, node, 3)  # heading 3 faces -y, so +x is to the agent's left
    left, right = facing_minus_y
    assert _energy(left[None]) > _energy(right[None])
    assert np.argmax(np.abs(left)) < np.argmax(np.abs(right))
    turned = model.rir(0, node, 1)  # 180 degrees later the ears swap, exactly
    np.testing.assert_array_equal(turned, facing_minus_y[::-1])
    ahead = model.rir(0, node, 0)  # facing the source: both ears alike, up to the diffuse tail
    assert np.argmax(np.abs(ahead[0])) == np.argmax(np.abs(ahead[1]))


def test_interaural_cues():
    itd, ild = interaural(np.array([1.0, 0.0, -1.0]))
    assert itd[0] == pytest.approx(0.000656, abs=2e-5) and itd[1] == 0 and itd[2] == -itd[0]
    assert ild[0] > 0 > ild[2]


def test_drr_definition():
    impulse = np.zeros((2, RIR_LENGTH), dtype=np.float32)
    impulse[:, 100] = 1.0
    assert drr(impulse) == 1.0
    tail = impulse.copy()
    tail[:, 400:] = 0.05
    window = int(0.010 * SAMPLE_RATE)  # 160 samples after the peak: only the impulse, the tail starts at 400
    assert drr(tail) == pytest.approx(2.0 / (2.0 + 2 * 0.05**2 * (RIR_LENGTH - 400)), rel=1e-6)
    assert window == 160
    assert drr(np.zeros((2, RIR_LENGTH))) == 0.0


@pytest.fixture(scope="module")
def pairs():
    """(geodesic distance source->receiver node, energy in dB, DRR) over many sources and receivers."""
    world = World(num_houses=20, cache_dir=None)
    rng = np.random.default_rng(0)
    rows = []
    for index in range(20):
        house = world.house(index)
        model = AcousticModel(house)
        for obj in rng.choice(len(house.objects), 3, replace=False):
            centre = np.array(house.objects[obj].center[:2])
            nearest = int(np.argmin(np.hypot(*(house.nav.positions - centre).T)))
            for node in rng.choice(house.nav.num_nodes, 20):
                rir = model.rir(int(obj), int(node), int(rng.integers(4)))
                rows.append((house.nav.geodesic[nearest, node], 10 * np.log10(_energy(rir)), drr(rir)))
    return np.array(rows)


def _bin_means(pairs, column, edges=(0, 2, 4, 7, 12, 40)):
    return [pairs[(pairs[:, 0] >= lo) & (pairs[:, 0] < hi), column].mean() for lo, hi in zip(edges[:-1], edges[1:])]


def test_received_energy_falls_with_distance(pairs):
    means = _bin_means(pairs, 1)
    assert all(a > b for a, b in zip(means, means[1:])), means
    assert stats.spearmanr(pairs[:, 0], pairs[:, 1])[0] < -0.7


def test_drr_lies_in_0_1_and_falls_with_distance(pairs):
    assert (pairs[:, 2] >= 0).all() and (pairs[:, 2] <= 1).all()
    means = _bin_means(pairs, 2, edges=(0, 3, 8, 40))  # near, next rooms, far
    assert all(a > b for a, b in zip(means, means[1:])), means
    assert stats.spearmanr(pairs[:, 0], pairs[:, 2])[0] < -0.2


def test_responses_are_reproducible_and_finite():
    house = World(num_houses=3, cache_dir=None).house(1)
    a = AcousticModel(house).rir(2, 7, 1)
    b = AcousticModel(house).rir(2, 7, 1)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (2, RIR_LENGTH) and np.isfinite(a).all() and np.abs(a).max() > 0


def test_spectrum_cache_evicts_the_least_recently_used_by_bytes():
    cache = SpectrumCache(max_bytes=300)
    for key in "abc":
        cache.put(key, key.upper(), nbytes=100)
    assert cache.get("a") == "A"  # now "b" is the least recently used
    cache.put("d", "D", nbytes=100)
    assert cache.get("b") is None and cache.get("c") == "C" and cache.get("d") == "D"
    assert cache.bytes == 300 and len(cache) == 3
