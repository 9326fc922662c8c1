"""Scene graphs from points.txt and graph.pkl, SoundSpaces' pose conventions, and the root's layout errors."""

import math

import numpy as np
import pytest

from ksaven.soundspaces import Layout, SoundSpacesScene, SoundSpacesWorld
from ksaven.soundspaces.fixture import GRID, ID_OFFSET, REMOVED_EDGE, write_grid_scene
from ksaven.soundspaces.metadata import heading_from_rotation, position_key, read_graph, rir_azimuth


def test_position_key_is_soundspaces_encoding():
    assert position_key([1.254, 0.0, -3.0]) == "1.25_0.00_-3.00"
    assert position_key([-0.001, 0.004, 2.0]) == "0.00_0.00_2.00"  # the sign of a rounded zero does not matter


@pytest.mark.parametrize("angle", [0, 90, 180, 270])
def test_rotation_quaternion_gives_heading_and_rir_azimuth(angle):
    half = math.radians(angle) / 2
    assert heading_from_rotation([0, math.sin(half), 0, math.cos(half)]) == angle // 90
    assert heading_from_rotation([0, -math.sin(half), 0, math.cos(half)]) == angle // 90  # axis sign ignored
    assert int(rir_azimuth(angle // 90)) == (-angle) % 360
    assert heading_from_rotation([0, math.sin(0.3), 0, math.cos(0.3)]) is None


def test_graph_nodes_positions_and_forward_moves(ss_world):
    scene = ss_world.house(0)
    graph = scene.graph
    assert graph.node_ids.tolist() == list(range(ID_OFFSET, ID_OFFSET + GRID[0] * GRID[1]))
    assert graph.num_points == GRID[0] * GRID[1] + ID_OFFSET  # points.txt rows outside the graph are read too
    for node in range(scene.nav.num_nodes):
        for h in range(4):
            ahead = scene.nav.neighbors[node, h]
            if ahead < 0:
                continue
            d = graph.points[ahead] - graph.points[node]
            direction = round(math.degrees(math.atan2(d[2], d[0]))) % 360
            assert direction == (270 - 90 * h) % 360  # SoundSpaces' MoveForward rule
            # ksaven's plane frame: heading 0 faces +x, heading 1 faces +y
            step = scene.nav.positions[ahead] - scene.nav.positions[node]
            assert np.allclose(step, [[1, 0], [0, 1], [-1, 0], [0, -1]][h])
    a, b = (ID_OFFSET + r * GRID[0] + c for c, r in REMOVED_EDGE)
    assert b - ID_OFFSET not in scene.nav.neighbors[a - ID_OFFSET]
    assert scene.nav.distance_to([0])[1] == 1.0


def test_a_scene_of_2000_nodes_reads_without_touching_rirs(tmp_path):
    cols, rows = 50, 40
    write_grid_scene(tmp_path / "data", "big", cols, rows)
    scene = SoundSpacesScene(Layout(tmp_path), "big")  # no binaural_rirs/ at all: nothing is read before it is heard
    assert scene.nav.num_nodes == 2000 and (scene.nav.neighbors >= 0).sum() == 2 * (
        (cols - 1) * rows + cols * (rows - 1)
    )
    assert scene.nav.distance_to([0])[-1] == cols - 1 + rows - 1


def test_missing_parts_of_a_root_are_named(tmp_path, fresh_root):
    with pytest.raises(FileNotFoundError, match="nowhere is not a folder"):
        Layout(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="empty/metadata is missing"):
        Layout(tmp_path / "empty")
    (fresh_root / "metadata" / "mp3d" / "scene_b" / "graph.pkl").unlink()
    with pytest.raises(FileNotFoundError, match="scene_b/graph.pkl"):
        SoundSpacesWorld(fresh_root)


def test_root_may_be_the_data_folder_or_its_parent(ss_root):
    assert Layout(ss_root).data == Layout(ss_root.parent).data == ss_root


def test_graph_nodes_outside_points_are_refused(tmp_path, ss_root):
    points = tmp_path / "points.txt"
    points.write_text("0\t0\t0\t1.5\n")
    with pytest.raises(ValueError, match="outside the 1 rows"):
        read_graph(points, ss_root / "metadata" / "mp3d" / "scene_a" / "graph.pkl")


def test_points_rows_with_or_without_an_index_column(tmp_path):
    from ksaven.soundspaces.metadata import read_points

    (tmp_path / "a.txt").write_text("0\t1.0\t2.0\t1.5\n1\t3.0\t4.0\t1.5\n")
    (tmp_path / "b.txt").write_text("1.0, 2.0, 1.5\n3.0, 4.0, 1.5\n")
    expected = [[1.0, 0.0, -2.0], [3.0, 0.0, -4.0]]  # habitat (X, Z - 1.5, -Y)
    assert np.allclose(read_points(tmp_path / "a.txt"), expected) and np.allclose(
        read_points(tmp_path / "b.txt"), expected
    )
    assert np.allclose(read_points(tmp_path / "a.txt", "replica")[:, 1], 1.5 - 1.5528907)
