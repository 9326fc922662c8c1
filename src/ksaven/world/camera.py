"""The agent's camera, defined once, and the geometric test of what it can see.

The constants are SoundSpaces' (habitat's) defaults: a 128 x 128 pinhole camera with a 90 degree field
of view, 1.25 m above the floor at the node centre, depth clipped at 10 m. The renderer
(``ksaven.sensors.scene``) uses these same constants, so "the object is in view" means the same thing to
the episode rules and to the images.

:func:`visible_headings` is the geometric test behind viewpoints: a sample point of an object's box is
seen from a node at a heading when it lies inside the view frustum and the straight sight line to it
crosses no wall (a cell boundary between rooms with no door, or the house's outside wall). Other objects
do not occlude in this test; the renderer's label maps are the finer truth. :func:`steps_open` is the rule
a grid sight line steps from cell to cell by, here and in the renderer's room culling.
"""

from __future__ import annotations

import math

import numpy as np

from ksaven.world.navigation import HEADING_ANGLES

CAMERA_HEIGHT = 1.25  # metres above the floor
HFOV_DEG = 90.0  # horizontal field of view; the image is square, so the vertical one is the same
RESOLUTION = 128  # pixels, width = height
NEAR = 0.05  # metres: the nearest depth the camera sees
DEPTH_MAX = 10.0  # metres: depth is clipped here and normalised by it
#: Largest horizontal distance (metres) from a viewpoint to its object's box.
VIEWPOINT_RADIUS = 1.0
_SIGHT_STEP = 0.05  # metres between samples of a sight line: well under a cell, so no wall is skipped


def box_points(box, counts=(4, 4, 3), inset: float = 0.01) -> np.ndarray:
    """float64 [P, 3]: a lattice of points inside an object's box ``(x0, y0, z0, x1, y1, z1)``."""
    x0, y0, z0, x1, y1, z1 = box
    axes = [
        np.linspace(lo + min(inset, (hi - lo) / 4), hi - min(inset, (hi - lo) / 4), n)
        for (lo, hi), n in zip(((x0, x1), (y0, y1), (z0, z1)), counts)
    ]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def in_frustum(eyes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """bool [M, P, 4]: point p inside the view of a camera at ``eyes[m]`` (x, y, metres) facing heading h."""
    delta = points[None, :, :2] - eyes[:, None, :]  # [M, P, 2]
    rise = points[None, :, 2] - CAMERA_HEIGHT  # [1, P]
    tan_half = math.tan(math.radians(HFOV_DEG) / 2)
    out = np.empty((*delta.shape[:2], len(HEADING_ANGLES)), dtype=bool)
    for h, angle in enumerate(HEADING_ANGLES):
        forward = delta[..., 0] * math.cos(angle) + delta[..., 1] * math.sin(angle)
        lateral = -delta[..., 0] * math.sin(angle) + delta[..., 1] * math.cos(angle)
        out[..., h] = (
            (forward > NEAR)
            & (forward < DEPTH_MAX)
            & (np.abs(lateral) <= forward * tan_half)
            & (np.abs(rise) <= forward * tan_half)
        )
    return out


def steps_open(open_x: np.ndarray, open_y: np.ndarray, from_x, from_y, to_x, to_y) -> np.ndarray:
    """bool, broadcast over the indices: the step from cell ``(from_x, from_y)`` to ``(to_x, to_y)`` crosses
    only open cell boundaries (``open_x``/``open_y`` as from ``navigation.open_boundaries``).

    Both cells lie in the grid, at most one cell apart along each axis. A step across a cell corner is open
    when either way round the corner is: along x then y, or along y then x. Every grid sight line applies
    this rule: :func:`sight_lines_clear`'s, and the renderer's (``ksaven.sensors.scene.visibility``).
    """
    x_then_y = _across_x(open_x, from_y, from_x, to_x) & _across_y(open_y, to_x, from_y, to_y)
    y_then_x = _across_y(open_y, from_x, from_y, to_y) & _across_x(open_x, to_y, from_x, to_x)
    return x_then_y | y_then_x


def _across_x(open_x: np.ndarray, row, xa, xb) -> np.ndarray:
    """bool: cells ``(xa, row)`` and ``(xb, row)``, ``|xa - xb| <= 1``, are one cell or share an open boundary."""
    if open_x.shape[1] == 0:  # a grid one cell wide has no boundary across x
        return np.asarray(xa == xb)
    # where xa == xb the boundary read is discarded; the clip keeps it inside the array on the last column
    return (xa == xb) | open_x[row, np.minimum(np.minimum(xa, xb), open_x.shape[1] - 1)]


def _across_y(open_y: np.ndarray, col, ya, yb) -> np.ndarray:
    """bool: cells ``(col, ya)`` and ``(col, yb)``, ``|ya - yb| <= 1``, are one cell or share an open boundary."""
    if open_y.shape[0] == 0:  # a grid one cell high has no boundary across y
        return np.asarray(ya == yb)
    return (ya == yb) | open_y[np.minimum(np.minimum(ya, yb), open_y.shape[0] - 1), col]


def sight_lines_clear(starts: np.ndarray, ends: np.ndarray, open_x: np.ndarray, open_y: np.ndarray) -> np.ndarray:
    """bool [R]: the straight 2-D segment from ``starts[r]`` to ``ends[r]`` crosses no closed cell boundary.

    The segment is sampled every few centimetres; where consecutive samples fall in different cells the
    step between them must be open (:func:`steps_open`: a step across a cell corner is clear when either
    way round the corner is).
    """
    length = np.linalg.norm(ends - starts, axis=1).max(initial=0.0)
    steps = max(2, int(math.ceil(length / _SIGHT_STEP)) + 1)
    t = np.linspace(0.0, 1.0, steps)
    samples = starts[:, None, :] + (ends - starts)[:, None, :] * t[None, :, None]  # [R, S, 2]
    cells = np.floor(samples).astype(np.int64)
    height, width = open_y.shape[0] + 1, open_x.shape[1] + 1
    cx = np.clip(cells[..., 0], 0, width - 1)
    cy = np.clip(cells[..., 1], 0, height - 1)
    return steps_open(open_x, open_y, cx[:, :-1], cy[:, :-1], cx[:, 1:], cy[:, 1:]).all(axis=1)


def visible_headings(
    eyes: np.ndarray, box, open_x: np.ndarray, open_y: np.ndarray, points: np.ndarray | None = None
) -> np.ndarray:
    """bool [M, 4]: some point of ``box`` is in view, unoccluded by walls, from ``eyes[m]`` at heading h."""
    points = box_points(box) if points is None else points
    frustum = in_frustum(eyes, points)  # [M, P, 4]
    candidates = frustum.any(axis=2)
    m_idx, p_idx = np.nonzero(candidates)
    clear = np.zeros(candidates.shape, dtype=bool)
    if len(m_idx):
        clear[m_idx, p_idx] = sight_lines_clear(eyes[m_idx], points[p_idx, :2], open_x, open_y)
    return (frustum & clear[..., None]).any(axis=1)


def footprint_distance(points: np.ndarray, box) -> np.ndarray:
    """float [M]: horizontal distance from 2-D ``points`` to the footprint rectangle of ``box`` (0 inside)."""
    x0, y0, _, x1, y1, _ = box
    dx = np.maximum(np.maximum(x0 - points[:, 0], points[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - points[:, 1], points[:, 1] - y1), 0.0)
    return np.hypot(dx, dy)
