"""Which rooms a view can see: the rooms a level sight line from the eye reaches through doors.

Each view draws only those rooms (and their objects): the others are hidden, which keeps a large house's
views as fast as a small one's.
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
    image edges, make the set safe. Lines are walked cell by cell (Amanatides-Woo); one through a cell
    corner goes on if either way round the corner is open.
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
    pad_x = np.pad(open_x, ((0, 0), (0, 1)))
    pad_y = np.pad(open_y, ((0, 1), (0, 0)))

    def crossing_x(x, y, sx):  # open boundary from cell (x, y) to (x + sx, y)
        nx = x + sx
        inside = (nx >= 0) & (nx < width)
        return inside & pad_x[y, np.clip(np.minimum(x, nx), 0, width - 1)]

    def crossing_y(x, y, sy):
        ny = y + sy
        inside = (ny >= 0) & (ny < height)
        return inside & pad_y[np.clip(np.minimum(y, ny), 0, height - 1), x]

    for _ in range(2 * (width + height) + 4):
        i = np.nonzero(alive)[0]
        if not len(i):
            break
        x, y, sx, sy, tx, ty = cx[i], cy[i], step_x[i], step_y[i], next_x[i], next_y[i]
        corner = np.abs(tx - ty) < 1e-9
        go_x = (tx < ty) & ~corner
        go_y = (ty < tx) & ~corner
        ok = np.where(go_x, crossing_x(x, y, sx), crossing_y(x, y, sy))
        if corner.any():  # through a grid corner: open if either way round is; both side cells are seen
            c = np.nonzero(corner)[0]
            xc, yc, sxc, syc = x[c], y[c], sx[c], sy[c]
            first_x, first_y = crossing_x(xc, yc, sxc), crossing_y(xc, yc, syc)
            via_x = first_x & crossing_y(np.clip(xc + sxc, 0, width - 1), yc, syc)
            via_y = first_y & crossing_x(xc, np.clip(yc + syc, 0, height - 1), sxc)
            ok[c] = via_x | via_y
            for through, xx, yy in ((first_x, xc + sxc, yc), (first_y, xc, yc + syc)):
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
