"""The pybullet scene of a house: views differ by heading, agree with the world's viewpoints and geometry,
label maps are consistent, rendering is deterministic, and bad input fails clearly."""

from __future__ import annotations

import doctest
import importlib
import math
import pkgutil

import numpy as np
import pytest

from ksaven import ontology
from ksaven.sensors import scene as scene_module
from ksaven.sensors.scene import WALL_THICKNESS, HouseScene
from ksaven.world import camera
from ksaven.world.floorplan import Room
from ksaven.world.furnishing import SHAPES, SceneObject
from ksaven.world.house import HouseWorld, generate_house
from ksaven.world.navigation import HEADING_VECTORS, NUM_HEADINGS, open_boundaries

SMALL_SEEDS = (2, 3, 8)  # small houses: 35-42 nodes each
#: Viewpoints the renderer may miss although the world's test sees the object: the world samples the
#: object's box, the renderer draws the object's parts (a chair's box corner above its seat holds nothing),
#: and the world ignores occlusion by other objects.
AGREEMENT_TOLERANCE = 0.02


@pytest.fixture(scope="module")
def houses():
    return {seed: generate_house(seed, f"small_{seed}") for seed in SMALL_SEEDS}


@pytest.fixture(scope="module")
def scenes(houses):
    built = {seed: HouseScene(house) for seed, house in houses.items()}
    yield built
    for s in built.values():
        s.close()


def test_docstring_examples():
    """The package's docstring and those of every module in it (doctest reads one module at a time)."""
    names = [scene_module.__name__] + [
        f"{scene_module.__name__}.{m.name}" for m in pkgutil.iter_modules(scene_module.__path__)
    ]
    results = {name: doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS) for name in names}
    assert sum(r.attempted for r in results.values()) > 0
    assert not [name for name, r in results.items() if r.failed], results


def test_views_differ_across_headings(scenes):
    s = scenes[3]
    for node in (0, s.house.nav.num_nodes // 2):
        views = [s.render(node, h).rgb for h in range(NUM_HEADINGS)]
        for a in range(NUM_HEADINGS):
            for b in range(a + 1, NUM_HEADINGS):
                assert not np.array_equal(views[a], views[b]), f"node {node}: headings {a} and {b} render the same"


def test_instances_agree_with_world_viewpoints(houses, scenes):
    checked, missed = 0, []
    for seed, house in houses.items():
        s, rendered = scenes[seed], {}
        for i in range(len(house.objects)):
            for node, seen in zip(house.viewpoints(i), house.viewpoint_headings(i), strict=True):
                checked += 1
                found = False
                for h in np.nonzero(seen)[0]:
                    key = (int(node), int(h))
                    if key not in rendered:
                        rendered[key] = s.render(*key).instances
                    if (rendered[key] == i).any():
                        found = True
                        break
                if not found:
                    missed.append((house.house_id, i, house.objects[i].category, int(node)))
    print(f"viewpoints checked: {checked}, the render shows the object from {checked - len(missed)}; missed: {missed}")
    assert checked > 100
    assert len(missed) <= AGREEMENT_TOLERANCE * checked, missed


def _wall_distance(house: HouseWorld, node: int, heading: int) -> float:
    """Metres from the node's centre to the first closed cell boundary straight ahead (through doors)."""
    open_x, open_y = open_boundaries(house.room_map, house.doors)
    height, width = house.room_map.shape
    x, y = (int(v) for v in house.nav.cells[node])
    dx, dy = (int(v) for v in HEADING_VECTORS[heading])
    steps = 0
    while True:
        nx, ny = x + dx, y + dy
        if not (0 <= nx < width and 0 <= ny < height):
            break
        crossing = open_x[y, min(x, nx)] if dx else open_y[min(y, ny), x]
        if not crossing:
            break
        x, y, steps = nx, ny, steps + 1
    return steps + 0.5


def _objects_on_ray(house: HouseWorld, node: int, heading: int, length: float) -> bool:
    """Whether some object's box meets the level line ahead at camera height (or just beside it)."""
    ex, ey = house.nav.positions[node].astype(np.float64)
    dx, dy = HEADING_VECTORS[heading]
    margin = 0.05
    for obj in house.objects:
        x0, y0, z0, x1, y1, z1 = obj.box
        if not z0 - margin <= camera.CAMERA_HEIGHT <= z1 + margin:
            continue
        if dx:  # the line y = ey, x from ex towards dx * length
            lo, hi = sorted((ex, ex + dx * length))
            if y0 - margin <= ey <= y1 + margin and x1 >= lo and x0 <= hi:
                return True
        else:
            lo, hi = sorted((ey, ey + dy * length))
            if x0 - margin <= ex <= x1 + margin and y1 >= lo and y0 <= hi:
                return True
    return False


def test_depth_matches_distance_to_wall(houses, scenes):
    centre = camera.RESOLUTION // 2
    compared = 0
    for seed, house in houses.items():
        for node in range(0, house.nav.num_nodes, 2):
            for h in range(NUM_HEADINGS):
                expected = _wall_distance(house, node, h) - WALL_THICKNESS
                if _objects_on_ray(house, node, h, expected + 0.1):
                    continue
                view = scenes[seed].render(node, h)
                assert view.instances[centre - 1 : centre + 1, centre - 1 : centre + 1].max() == -1
                got = view.depth[0, centre - 1 : centre + 1, centre - 1 : centre + 1] * camera.DEPTH_MAX
                want = min(expected, camera.DEPTH_MAX)
                assert np.abs(got - want).max() < 0.03, f"{house.house_id} node {node} heading {h}: {got} vs {want}"
                compared += 1
    assert compared > 50


def test_label_maps_are_consistent(houses, scenes):
    category = {seed: np.array([ontology.OBJECT_INDEX[o.category] for o in h.objects]) for seed, h in houses.items()}
    object_region = {
        seed: np.array([ontology.REGION_INDEX[h.rooms[o.room].region] for o in h.objects]) for seed, h in houses.items()
    }
    for seed, house in houses.items():
        room_regions = {ontology.REGION_INDEX[r.region] for r in house.rooms}
        for node in range(0, house.nav.num_nodes, 3):
            for h in range(NUM_HEADINGS):
                view = scenes[seed].render(node, h)
                inst, objs, regs = view.instances, view.objects, view.regions
                assert ((objs >= -1) & (objs < ontology.NUM_OBJECTS)).all()
                assert np.array_equal(objs == -1, inst == -1)
                seen = inst >= 0
                assert (inst < len(house.objects)).all()
                assert np.array_equal(objs[seen], category[seed][inst[seen]])
                assert np.array_equal(regs[seen], object_region[seed][inst[seen]]), "an object takes its room's region"
                assert set(np.unique(regs).tolist()) <= room_regions | {-1}
                # every room has walls and a floor: below the horizon something is always seen
                assert (regs[camera.RESOLUTION // 2 + 1 :] >= 0).all(), f"{house.house_id} node {node} heading {h}"


def test_floor_in_front_belongs_to_own_room(houses, scenes):
    """The bottom-centre pixel looks 45 degrees down, at the floor about 1.25 m ahead: inside the agent's
    room when the next cell ahead is in it and nothing stands in between."""
    checked = 0
    for seed, house in houses.items():
        rooms = house.room_of_node(np.arange(house.nav.num_nodes))
        for node in range(house.nav.num_nodes):
            for h in range(NUM_HEADINGS):
                ahead = house.nav.neighbors[node, h]
                if ahead < 0 or rooms[ahead] != rooms[node] or _floor_blocked(house, node, h):
                    continue
                view = scenes[seed].render(node, h)
                pixel = view.regions[-1, camera.RESOLUTION // 2]
                assert pixel == ontology.REGION_INDEX[house.rooms[rooms[node]].region], (house.house_id, node, h)
                assert view.instances[-1, camera.RESOLUTION // 2] == -1
                checked += 1
    assert checked > 50


def _floor_blocked(house: HouseWorld, node: int, heading: int) -> bool:
    """Whether an object's footprint meets the strip up to 1.4 m ahead of the node."""
    ex, ey = house.nav.positions[node].astype(np.float64)
    dx, dy = HEADING_VECTORS[heading]
    x0, x1 = sorted((ex, ex + dx * 1.4))
    y0, y1 = sorted((ey, ey + dy * 1.4))
    for obj in house.objects:
        bx0, by0, _, bx1, by1, _ = obj.box
        if bx1 >= x0 - 0.1 and bx0 <= x1 + 0.1 and by1 >= y0 - 0.1 and by0 <= y1 + 0.1:
            return True
    return False


def test_every_category_renders_inside_its_box():
    """A showroom: one object of each category against the north wall, 3 m apart, each seen from 2.5 m in
    front. Its pixels must lie within the box's projection and between its front and back (the parts stay
    inside the box) and span a good part of the box's front (the parts fill it)."""
    spacing, depth = 3, 4
    rng = np.random.default_rng(0)
    objects = []
    for k, name in enumerate(ontology.OBJECTS):
        shape = SHAPES[name]
        w, d, h = (float(rng.uniform(*r)) for r in (shape.width, shape.depth, shape.height))
        z0 = float(rng.uniform(*shape.elevation)) if shape.placement == "hung" or name == "clothes" else 0.0
        x0 = spacing * k + 1.5 - w / 2
        objects.append(SceneObject(name, 0, (x0, depth - d, z0, x0 + w, depth, z0 + h)))
    width = spacing * len(objects)
    room = Room("living room", 0, 0, width, depth)
    house = HouseWorld("showroom", np.zeros((depth, width), np.int16), [room], [], objects, seed=(5,))
    focal = camera.RESOLUTION / 2 / math.tan(math.radians(camera.HFOV_DEG) / 2)  # pixels per unit tangent
    with HouseScene(house) as s:
        for i, obj in enumerate(objects):
            node = int(house.nav.node_index[1, spacing * i + 1])
            eye = house.nav.positions[node].astype(np.float64)
            view = s.render(node, 1)
            mine = view.instances == i
            assert mine.sum() > 30, f"{obj.category}: {mine.sum()} pixels"
            assert (view.objects[mine] == ontology.OBJECT_INDEX[obj.category]).all()
            x0, y0, z0, x1, y1, z1 = obj.box
            seen_depth = view.depth[0][mine] * camera.DEPTH_MAX
            assert seen_depth.min() >= y0 - eye[1] - 1e-3 and seen_depth.max() <= y1 - eye[1] + 1e-3, obj.category
            rows, cols = np.nonzero(mine)
            corners = np.array([(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])
            ahead = corners[:, 1] - eye[1]
            corner_cols = camera.RESOLUTION / 2 + focal * (corners[:, 0] - eye[0]) / ahead
            corner_rows = camera.RESOLUTION / 2 - focal * (corners[:, 2] - camera.CAMERA_HEIGHT) / ahead
            assert corner_cols.min() - 1 <= cols.min() and cols.max() <= corner_cols.max() + 1, obj.category
            assert corner_rows.min() - 1 <= rows.min() and rows.max() <= corner_rows.max() + 1, obj.category
            front = y0 - eye[1]
            box_cols = focal * (x1 - x0) / front
            box_rows = focal * (z1 - z0) / front
            assert np.ptp(cols) + 1 >= 0.5 * box_cols, f"{obj.category}: {np.ptp(cols) + 1} of {box_cols:.0f} columns"
            assert np.ptp(rows) + 1 >= 0.3 * box_rows, f"{obj.category}: {np.ptp(rows) + 1} of {box_rows:.0f} rows"


def test_rendering_is_deterministic(houses, scenes):
    house = houses[8]
    first = scenes[8].render(4, 1)
    again = scenes[8].render(4, 1)
    with HouseScene(house) as fresh:
        other = fresh.render(4, 1)
    for field in ("rgb", "depth", "objects", "regions", "instances"):
        assert np.array_equal(getattr(first, field), getattr(again, field)), field
        assert np.array_equal(getattr(first, field), getattr(other, field)), field


def test_render_and_render_all_shapes(scenes):
    s = scenes[3]
    n, res = s.house.nav.num_nodes, camera.RESOLUTION
    view = s.render(0, 0)
    assert view.rgb.shape == (3, res, res) and view.rgb.dtype == np.uint8
    assert view.depth.shape == (1, res, res) and view.depth.dtype == np.float32
    assert 0.0 <= view.depth.min() and view.depth.max() <= 1.0
    for field in (view.objects, view.regions, view.instances):
        assert field.shape == (res, res) and field.dtype == np.int16
    out = s.render_all()
    assert out["rgb"].shape == (n, 4, 3, res, res) and out["rgb"].dtype == np.uint8
    assert out["depth"].shape == (n, 4, 1, res, res) and out["depth"].dtype == np.float32
    for key in ("objects", "regions", "instances"):
        assert out[key].shape == (n, 4, res, res) and out[key].dtype == np.int16
    assert np.array_equal(out["rgb"][0, 0], view.rgb) and np.array_equal(out["instances"][0, 0], view.instances)
    assert np.array_equal(out["depth"][n - 1, 3], s.render(n - 1, 3).depth)


def test_bad_nodes_and_headings_raise(scenes):
    s = scenes[3]
    n = s.house.nav.num_nodes
    for bad in (-1, n, 2.5, "0"):
        with pytest.raises(ValueError, match=f"node {bad!r}"):
            s.render(bad, 0)
    with pytest.raises(ValueError, match="heading 4"):
        s.render(0, 4)


def _one_room_house(objects, blocked=None) -> HouseWorld:
    house = HouseWorld("one_room", np.zeros((2, 3), np.int16), [Room("bedroom", 0, 0, 3, 2)], [], objects, seed=(1,))
    if blocked is not None:  # pretend the grid missed an object, so a node stands inside it
        house.__dict__["blocked"] = blocked
    return house


def test_house_without_free_node_raises():
    bed = SceneObject("bed", 0, (0.0, 0.0, 0.0, 3.0, 2.0, 0.6))
    with pytest.raises(ValueError, match="'one_room' has no free node"):
        HouseScene(_one_room_house([bed]))


def test_camera_inside_an_object_raises():
    cabinet = SceneObject("cabinet", 0, (0.2, 0.2, 0.0, 0.8, 0.8, 2.0))
    house = _one_room_house([cabinet], blocked=np.zeros((2, 3), bool))
    with HouseScene(house) as s:
        node = int(house.nav.node_index[0, 0])
        with pytest.raises(ValueError, match=f"node {node}'s camera .* inside object 0"):
            s.render(node, 0)
        with pytest.raises(ValueError, match=f"node {node}"):
            s.render_all()
        assert s.render(int(house.nav.node_index[1, 2]), 2).regions.max() == ontology.REGION_INDEX["bedroom"]


def test_close_is_idempotent_and_refuses_rendering(houses):
    s = HouseScene(houses[3])
    s.close()
    s.close()
    with pytest.raises(RuntimeError, match="closed"):
        s.render(0, 0)
    assert "closed" in repr(s)
