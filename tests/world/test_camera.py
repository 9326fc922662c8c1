import numpy as np

from ksaven.world import camera
from ksaven.world.navigation import open_boundaries

EYE = np.array([[0.5, 0.5]])


def test_frustum_follows_heading_and_vertical_field_of_view():
    ahead = np.array([[2.5, 0.5, camera.CAMERA_HEIGHT]])
    assert camera.in_frustum(EYE, ahead)[0, 0].tolist() == [True, False, False, False]
    left = np.array([[0.5, 2.5, camera.CAMERA_HEIGHT]])
    assert camera.in_frustum(EYE, left)[0, 0].tolist() == [False, True, False, False]
    beyond_half_fov = np.array([[1.5, 2.6, camera.CAMERA_HEIGHT]])  # 65 degrees off +x
    assert not camera.in_frustum(EYE, beyond_half_fov)[0, 0, 0]
    floor_near = np.array([[1.0, 0.5, 0.0]])  # 0.5 m ahead on the floor: below the 45 degree half-fov
    assert not camera.in_frustum(EYE, floor_near)[0, 0].any()
    floor_far = np.array([[2.0, 0.5, 0.0]])  # 1.5 m ahead: 1.25 m below the lens, within view
    assert camera.in_frustum(EYE, floor_far)[0, 0, 0]


def test_walls_block_sight_lines_and_doors_do_not():
    room_map = np.array([[0, 0, 1, 1]], dtype=np.int16)  # two rooms side by side, a wall at x = 2
    closed_x, closed_y = open_boundaries(room_map, [], outside_open=True)
    door_x, door_y = open_boundaries(room_map, [(1, 0, 2, 0)], outside_open=True)
    start, end = np.array([[0.5, 0.5]]), np.array([[3.5, 0.5]])
    assert not camera.sight_lines_clear(start, end, closed_x, closed_y)[0]
    assert camera.sight_lines_clear(start, end, door_x, door_y)[0]
    inside = np.array([[1.5, 0.4]])
    assert camera.sight_lines_clear(start, inside, closed_x, closed_y)[0]


def test_footprint_distance():
    box = (1.0, 1.0, 0.0, 2.0, 2.0, 1.0)
    points = np.array([[1.5, 1.5], [3.0, 1.5], [3.0, 3.0]])
    np.testing.assert_allclose(camera.footprint_distance(points, box), [0.0, 1.0, np.sqrt(2)])
