import gzip
import json
from collections import Counter

import numpy as np
import pytest

from ksaven import ontology
from ksaven.files import FileFormatError
from ksaven.world import camera
from ksaven.world.furnishing import SHAPES, presence_probabilities
from ksaven.world.house import FORMAT_VERSION, HouseFormatError, HouseWorld, generate_house


@pytest.fixture(scope="module")
def houses():
    return [generate_house((0, i), f"house_{i:03d}") for i in range(40)]


def test_same_seed_same_house():
    assert generate_house(5, "a") == generate_house(5, "a")
    assert generate_house(5, "a") != generate_house(6, "a")


def test_node_counts_range_like_real_homes(houses):
    nodes = np.array([h.nav.num_nodes for h in houses])
    assert nodes.min() >= 30 and nodes.max() <= 300
    assert (nodes < 80).any() and (nodes > 150).any()


def test_objects_stand_inside_their_rooms_and_do_not_collide(houses):
    for house in houses:
        for i, obj in enumerate(house.objects):
            room = house.rooms[obj.room]
            x0, y0, z0, x1, y1, z1 = obj.box
            assert room.x0 - 1e-6 <= x0 < x1 <= room.x1 + 1e-6 and room.y0 - 1e-6 <= y0 < y1 <= room.y1 + 1e-6
            assert 0.0 <= z0 < z1
            for other in house.objects[i + 1 :]:
                a, b = obj.box, other.box
                if all(a[k] < b[k + 3] and b[k] < a[k + 3] for k in range(3)):
                    # only something resting on its host may touch it (a cushion on a sofa)
                    assert "cushion" in (obj.category, other.category)


def test_doors_stay_free_and_every_room_has_a_node(houses):
    for house in houses:
        for ax, ay, bx, by in house.doors:
            assert house.nav.node_index[ay, ax] >= 0 and house.nav.node_index[by, bx] >= 0
        rooms_with_nodes = set(house.room_of_node(np.arange(house.nav.num_nodes)).tolist())
        assert rooms_with_nodes == set(range(len(house.rooms)))
        assert house.nav.num_components() == 1


def test_counts_follow_the_tables_priors(houses):
    where = Counter((o.category, house.rooms[o.room].region) for house in houses for o in house.objects)
    in_bathrooms = sum(n for (c, r), n in where.items() if c == "toilet" and r in ("bathroom", "toilet"))
    toilets = sum(n for (c, _), n in where.items() if c == "toilet")
    assert in_bathrooms / toilets > 0.85
    counts = Counter(o.category for house in houses for o in house.objects)
    assert counts["chair"] > counts["fireplace"] and counts["picture"] > counts["bathtub"]
    assert counts["chair"] > 2 * len(houses) and counts["fireplace"] < len(houses)


def test_a_share_of_objects_sits_against_the_priors(houses):
    objects = [(h, o) for h in houses for o in h.objects]
    odd = [(h, o) for h, o in objects if o.against_prior]
    assert 0.01 < len(odd) / len(objects) < 0.1
    for h, o in odd:
        assert o.category not in presence_probabilities(h.rooms[o.room].region)
    assert not any(o.against_prior for o in generate_house(3, "x", against_prior_share=0.0).objects)


def test_every_category_has_a_shape():
    assert set(SHAPES) == set(ontology.OBJECTS)


def _reference_visible(house, node, box) -> bool:
    """An independent visibility test: exact segment-against-wall intersection, no sampling."""
    walls = []
    room_map = house.room_map
    height, width = room_map.shape
    doors = {frozenset(((d[0], d[1]), (d[2], d[3]))) for d in house.doors}
    for y in range(height):
        for x in range(width):
            for dx, dy in ((1, 0), (0, 1)):
                nx, ny = x + dx, y + dy
                a = room_map[y, x]
                b = room_map[ny, nx] if nx < width and ny < height else -1
                if a == b or frozenset(((x, y), (nx, ny))) in doors:
                    continue
                walls.append(((x + 1, y), (x + 1, y + 1)) if dx else ((x, y + 1), (x + 1, y + 1)))
    eye = house.nav.positions[node].astype(float)
    points = camera.box_points(box)
    frustum = camera.in_frustum(eye[None], points)[0].any(axis=1)

    def crosses(p, q, w):
        (ax, ay), (bx, by) = w

        def orient(o, a, b):
            return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

        d1, d2 = orient(p, q, (ax, ay)), orient(p, q, (bx, by))
        d3, d4 = orient((ax, ay), (bx, by), p), orient((ax, ay), (bx, by), q)
        return d1 * d2 < 0 and d3 * d4 < 0

    for point, in_view in zip(points, frustum):
        if in_view and not any(crosses(eye, point[:2], w) for w in walls):
            return True
    return False


def test_viewpoints_agree_with_an_independent_visibility_test(houses):
    agree = total = 0
    for house in houses[:6]:
        positions = house.nav.positions.astype(float)
        for i, obj in enumerate(house.objects):
            vps = set(house.viewpoints(i).tolist())
            near = np.nonzero(camera.footprint_distance(positions, obj.box) <= camera.VIEWPOINT_RADIUS)[0]
            assert vps <= set(near.tolist())
            for node in near:
                total += 1
                agree += _reference_visible(house, node, obj.box) == (node in vps)
    assert total > 200 and agree / total > 0.98


def test_save_and_load_give_the_same_house(tmp_path, houses):
    house = houses[7]
    path = house.save(tmp_path / "h.json.gz")
    loaded = HouseWorld.load(path)
    assert loaded == house
    np.testing.assert_array_equal(loaded.nav.neighbors, house.nav.neighbors)
    for i in range(len(house.objects)):
        np.testing.assert_array_equal(loaded.viewpoints(i), house.viewpoints(i))
    assert house.save(tmp_path / "again.json.gz").read_bytes() == path.read_bytes()


def test_bad_house_files_are_clear_errors(tmp_path, houses):
    data = houses[0].to_dict()
    with pytest.raises(HouseFormatError, match=f"format version 99, this ksaven reads version {FORMAT_VERSION}"):
        HouseWorld.from_dict({**data, "format_version": 99}, source="x")
    with pytest.raises(HouseFormatError, match="not a ksaven house file"):
        HouseWorld.from_dict({"kind": "something else"})
    with pytest.raises(HouseFormatError, match="unknown region category 'garage'"):
        HouseWorld.from_dict({**data, "rooms": [["garage", 0, 0, 1, 1]]})
    broken = tmp_path / "broken.json.gz"
    broken.write_bytes(gzip.compress(b'{"kind": "ksaven-house", "form')[:-5])
    with pytest.raises(FileFormatError, match="corrupt"):
        HouseWorld.load(broken)
    with pytest.raises(FileNotFoundError, match="missing.json.gz does not exist"):
        HouseWorld.load(tmp_path / "missing.json.gz")
    assert json.loads(json.dumps(data)) == data  # plain JSON data
