"""Which rooms a view can see: the rooms a level sight line from the eye reaches through doors.

Each view draws only those rooms (and their objects): the others are hidden, which keeps a large house's
views as fast as a small one's.

The walk visits every cell a line passes through, where :func:`ksaven.world.camera.sight_lines_clear`
samples its segments every few centimetres: a room a line only clips at a corner may still fill pixels,
so the culling must not skip it, while the viewpoints the world's test decides must stay as they are.
Both walks take each step by the same rule, :func:`ksaven.world.camera.steps_open`.
"""

from __future__ import annotations

import math

import numpy as np

from ksaven.sensors.scene.dimensions import FAR
from ksaven.world import camera
from ksaven.world.navigation import HEADING_ANGLES

_RAYS_PER_VIEW = 512  # level sight lines cast to find the rooms a view may see (4 per pixel column)


def _visible_rooms(room_map, open_x, open_y, eye, heading: int, rays: int = _RAYS_PER_VIEW) -> np.ndarray:
    """bool [R]: the rooms some level sight line inside the view's horizontal field reaches.

    Every pixel of a column lies on one vertical plane through the eye, so the rooms a column can show are
    those its level line crosses before the first wall; a few lines per column, and a margin past the
    image edges, make the set safe. Lines are walked cell by cell (Amanatides-Woo), and each step obeys
    :func:`~ksaven.world.camera.steps_open`'s rule: one through a cell corner goes on if either way round
    the corner is open.
    """
    height, width = room_map.shape
    angle = HEADING_ANGLES[heading]
    forward = np.array([math.cos(angle), math.sin(angle)])
    right = np.array([math.sin(angle), -math.cos(angle)])
    tan_half = math.tan(math.radians(camera.HFOV_DEG) / 2)
    offsets = np.linspace(-1.04 * tan_half, 1.04 * tan_half, rays)
    dirs = forward[None] + offsets[:, None] * right[None]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    seen = np.zeros(int(room_map.max(initial=-1)) + 1, dtype=bool)
    cx = np.full(rays, int(math.floor(eye[0])))
    cy = np.full(rays, int(math.floor(eye[1])))
    seen[room_map[cy[0], cx[0]]] = True
    step_x = np.where(dirs[:, 0] > 0, 1, -1)
    step_y = np.where(dirs[:, 1] > 0, 1, -1)
    with np.errstate(divide="ignore"):
        delta_x = np.abs(1.0 / dirs[:, 0])
        delta_y = np.abs(1.0 / dirs[:, 1])
        next_x = np.where(dirs[:, 0] > 0, cx + 1 - eye[0], eye[0] - cx) * delta_x
        next_y = np.where(dirs[:, 1] > 0, cy + 1 - eye[1], eye[1] - cy) * delta_y
    next_x = np.nan_to_num(next_x, nan=np.inf)
    next_y = np.nan_to_num(next_y, nan=np.inf)
    alive = np.ones(rays, dtype=bool)
    cx, cy = cx.astype(np.int64), cy.astype(np.int64)
    max_distance = FAR * math.hypot(1.0, 1.04 * tan_half) + 1.0  # farthest level distance a pixel can show

    def open_step(x, y, to_x, to_y):  # the step stays in the grid and crosses only open boundaries
        inside = (to_x >= 0) & (to_x < width) & (to_y >= 0) & (to_y < height)
        to_x, to_y = np.clip(to_x, 0, width - 1), np.clip(to_y, 0, height - 1)
        return inside & camera.steps_open(open_x, open_y, x, y, to_x, to_y)

    for _ in range(2 * (width + height) + 4):
        i = np.nonzero(alive)[0]
        if not len(i):
            break
        x, y, sx, sy, tx, ty = cx[i], cy[i], step_x[i], step_y[i], next_x[i], next_y[i]
        corner = np.abs(tx - ty) < 1e-9
        go_x = (tx < ty) & ~corner
        go_y = (ty < tx) & ~corner
        # through a grid corner the step is diagonal: open if either way round is (camera.steps_open)
        ok = open_step(x, y, x + sx * (go_x | corner), y + sy * (go_y | corner))
        if corner.any():  # both cells beside the corner are seen where the step into them is open
            c = np.nonzero(corner)[0]
            xc, yc, sxc, syc = x[c], y[c], sx[c], sy[c]
            for xx, yy in ((xc + sxc, yc), (xc, yc + syc)):
                through = open_step(xc, yc, xx, yy)
                rooms = room_map[yy[through], xx[through]]
                seen[rooms[rooms >= 0]] = True
        ok &= np.minimum(tx, ty) < max_distance
        alive[i[~ok]] = False
        i, go_x, go_y, corner = i[ok], go_x[ok], go_y[ok], corner[ok]
        move_x, move_y = go_x | corner, go_y | corner
        cx[i[move_x]] += step_x[i[move_x]]
        next_x[i[move_x]] += delta_x[i[move_x]]
        cy[i[move_y]] += step_y[i[move_y]]
        next_y[i[move_y]] += delta_y[i[move_y]]
        rooms = room_map[cy[i], cx[i]]
        seen[rooms[rooms >= 0]] = True
    return seen
