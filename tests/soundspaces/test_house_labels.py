"""Vision labels of a SoundSpaces root from its scenes' ``.house`` files, and the vision classifier trained on them.

The root is ``independent_root``'s (its ``.house`` files in niessner/Matterport's layout, mesh frame Z up); what a
view should show is read from that writer's scene description, not from ksaven's reader.
"""

import json

import numpy as np
import pytest

from ksaven import cli, ontology
from ksaven.files import FileFormatError
from ksaven.pretrain.vision import VisionDataConfig, VisionPretrainConfig, train_vision_classifier
from ksaven.pretrain.vision_dataset import VisionDataset, label_targets
from ksaven.soundspaces import SoundSpacesWorld
from ksaven.soundspaces.house_file import read_house
from ksaven.soundspaces.labels import (
    LABEL_RESOLUTION,
    box_depths,
    camera_rays,
    habitat_to_mesh,
    in_view,
    mesh_to_ksaven,
    node_regions,
    scene_label_maps,
)
from ksaven.world import camera
from tests.soundspaces import independent_root as other

SOFA, TV = ontology.OBJECT_INDEX["sofa"], ontology.OBJECT_INDEX["tv_monitor"]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return other.write_root(tmp_path_factory.mktemp("independent"))


@pytest.fixture(scope="module")
def world(root):
    return SoundSpacesWorld(root)


@pytest.fixture(scope="module")
def twin(root, world):
    """twin_rooms' scene description (its cells numbered as the root's points.txt numbers them) and scene."""
    spec = next(s for s in other._scenes() if s.name == "twin_rooms")
    rows = np.loadtxt(root / "metadata" / "mp3d" / "twin_rooms" / "points.txt", delimiter="\t")
    spec.cells = {(round(x - spec.x0), round(y - spec.y0)): int(i) for i, x, y, _ in rows}
    return spec, world.house(world.scene_index["twin_rooms"])


def node_at(scene, spec, cell):
    return int(np.nonzero(scene.node_ids == spec.cells[cell])[0][0])


def test_the_house_file_gives_regions_categories_and_boxes(root):
    house = read_house(root / "scene_datasets" / "mp3d" / "twin_rooms" / "twin_rooms.house")
    assert [(r.label, r.category) for r in house.regions] == [
        ("b", ontology.REGION_INDEX["bedroom"]),
        ("l", ontology.REGION_INDEX["living room"]),
        ("c", ontology.REGION_INDEX["closet"]),
    ]
    assert [len(r.polygons) for r in house.regions] == [1, 1, 0]  # the closet has no surface: its box is its extent
    sofa = house.objects[3]
    assert (sofa.mpcat40, sofa.category, sofa.region) == ("sofa", SOFA, 1)  # category_mapping_name is "couch"
    assert np.allclose(sofa.centre, [-2.37 + 5.0, 4.81 + 3.5, 0.07 + 0.4]) and np.allclose(sofa.radii, [0.9, 0.3, 0.4])
    tv = house.objects[4]
    assert np.allclose(tv.axes, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], atol=1e-6)  # a0 rotated 90 degrees; a2 = a0 x a1
    assert [(o.mpcat40, o.category) for o in house.objects[6:]] == [
        ("lighting", -1),
        ("wall", -1),
        ("floor", -1),
        ("", -1),
    ]


def test_the_mesh_frame_maps_onto_ksavens_frame_of_the_scene(root, twin):
    spec, scene = twin
    # graph points (habitat) through the mesh frame land on ksaven's node positions
    plane = mesh_to_ksaven(habitat_to_mesh(scene.graph.points))[:, :2]
    assert np.allclose(plane, scene.nav.positions, atol=1e-5)
    # each object's nearest node in ksaven's frame is the node the writer chose in the mesh frame
    _, graph = other.load_metadata(root / "metadata" / "mp3d" / "twin_rooms")
    house = read_house(root / "scene_datasets" / "mp3d" / "twin_rooms" / "twin_rooms.house")
    for k in range(len(spec.things)):
        position = other.goal_record(spec, graph, k)["position"]
        centre = mesh_to_ksaven(house.objects[k].centre)[:2]
        distance = np.linalg.norm(scene.nav.positions - centre, axis=1)
        assert np.isclose(distance[scene.graph.node_of(position)], distance.min()), spec.things[k]  # ties: corners


def test_a_view_facing_a_known_box_gets_its_label_and_a_view_facing_away_does_not(twin):
    spec, scene = twin
    maps = scene_label_maps(scene)
    assert maps["objects"].shape == (scene.nav.num_nodes, 4, LABEL_RESOLUTION, LABEL_RESOLUTION)
    node = node_at(scene, spec, (5, 2))  # the sofa stands 1.2 to 1.8 m towards mesh +Y, i.e. at angle 0
    facing, away = maps["objects"][node, 0], maps["objects"][node, 2]
    assert (facing == SOFA).any() and not (away == SOFA).any()
    rows, _ = np.nonzero(facing == SOFA)
    assert rows.min() >= LABEL_RESOLUTION // 2  # below eye height: the lower half of the image
    targets, dropped = label_targets(facing, maps["regions"][node, 0])
    assert dropped is None and targets[SOFA] and targets[ontology.NUM_OBJECTS + ontology.REGION_INDEX["living room"]]
    # at angle 270 (facing mesh +X) the television on the east wall is ahead and to the right (mesh -Y)
    _, cols = np.nonzero(maps["objects"][node, 3] == TV)
    assert len(cols) and cols.min() >= LABEL_RESOLUTION // 2
    # facing the wall (angle 90, mesh -X), the bedroom's chair and bed behind it are in the frustum but in another
    # region: not labelled
    beyond = maps["objects"][node_at(scene, spec, (4, 2)), 1]
    assert not np.isin(beyond, [ontology.OBJECT_INDEX["chair"], ontology.OBJECT_INDEX["bed"]]).any()


def test_the_region_of_a_node_is_its_r_record(root, world):
    for spec in other._scenes():
        rows = np.loadtxt(root / "metadata" / "mp3d" / spec.name / "points.txt", delimiter="\t")
        cell_of = {int(i): (round(x - spec.x0), round(y - spec.y0)) for i, x, y, _ in rows}
        scene = world.house(world.scene_index[spec.name])
        house = read_house(root / "scene_datasets" / "mp3d" / spec.name / f"{spec.name}.house")
        regions = node_regions(scene.graph.points, house)
        expected = [other._region_of(spec, cell_of[int(n)]) for n in scene.node_ids]
        assert regions.tolist() == expected, spec.name
        names = [ontology.REGIONS[r] for r in scene_label_maps(scene)["regions"][:, 0, 0, 0]]
        assert names == [spec.regions[r].name for r in expected]


def test_a_missing_house_file_is_named(tmp_path):
    data = other.write_root(tmp_path)
    missing = data / "scene_datasets" / "mp3d" / "l_corridor" / "l_corridor.house"
    missing.unlink()
    config = VisionPretrainConfig(out_dir=str(tmp_path / "run"), data=VisionDataConfig(world=f"soundspaces:{data}"))
    with pytest.raises(FileNotFoundError, match=f"{missing} is missing: the vision classifier cannot be trained"):
        train_vision_classifier(config, progress=False)
    with pytest.raises(FileNotFoundError, match=str(missing)):
        scene_label_maps(SoundSpacesWorld(data).house(0))


def test_ksaven_pretrain_vision_trains_on_the_root(root, tmp_path, capsys):
    argv = [
        "pretrain",
        "vision",
        f"data.world=soundspaces:{root}",
        f"out_dir={tmp_path / 'run'}",
        f"data_dir={tmp_path / 'data'}",
        "model.width=4",
        "train.epochs=1",
        "train.batch_size=32",
        "train.logger=''",
    ]
    assert cli.main(argv) == 0
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report["train_images"] > 0 and report["test_images"] > 0 and (tmp_path / "run" / "best.pt").exists()
    data = VisionDataset.load(tmp_path / "data" / "vision_soundspaces_train.npz")
    assert data.meta["house_split"] == "train" and set(data.house.tolist()) == {0, 1}
    shown = {ontology.OBJECTS[k] for k in np.nonzero(data.targets[:, : ontology.NUM_OBJECTS].any(0))[0]}
    assert {"sofa", "bed", "toilet", "table"} <= shown
    assert "test views of the scenes of the root's val split" in capsys.readouterr().out


def test_the_rays_see_what_ksavens_camera_model_sees():
    """On lone boxes, a view's rays hit a box exactly when ``camera.in_frustum`` has a lattice point of it in view
    (they differ only where a box grazes the frustum between samples), and the cull never drops a box a ray hits."""
    rng = np.random.default_rng(1)
    eye = np.array([0.0, 0.0, camera.CAMERA_HEIGHT])
    agree, total = 0, 0
    for _ in range(200):
        centre, radii = rng.uniform([-6, -6, 0.1], [6, 6, 2.4]), rng.uniform(0.15, 0.6, 3)
        box = (*(centre - radii), *(centre + radii))
        in_frustum = camera.in_frustum(np.zeros((1, 2)), camera.box_points(box, counts=(12, 12, 12)))[0].any(axis=0)
        for h in range(4):
            seen = np.isfinite(box_depths(eye, camera_rays(64)[h], centre[None], np.eye(3)[None], radii[None])).any()
            assert in_view(eye, h, centre[None], np.linalg.norm(radii)[None])[0] or not seen
            agree, total = agree + (seen == in_frustum[h]), total + 1
    assert agree >= 0.98 * total


def test_a_malformed_house_record_is_named_with_its_line(root, tmp_path):
    lines = (root / "scene_datasets" / "mp3d" / "twin_rooms" / "twin_rooms.house").read_text().splitlines()
    number = next(i for i, line in enumerate(lines, start=1) if line.startswith("O "))
    bad = tmp_path / "bad.house"
    bad.write_text("\n".join(lines[: number - 1] + [" ".join(lines[number - 1].split()[:9])] + lines[number:]))
    with pytest.raises(FileFormatError, match=f"bad.house:{number}: O record .* has 9 fields, expected at least 16"):
        read_house(bad)
    bad.write_text("\n".join(lines[: number - 1] + [lines[number - 1].replace("O 0 0", "O 0 0 x", 1)] + lines[number:]))
    with pytest.raises(FileFormatError, match=f"bad.house:{number}: O record .* has a bad number"):
        read_house(bad)
