"""A room as one body: its floor, ceiling and walls, with gaps for its doors.

A room's walls are thin slabs just inside the room, so a wall between two rooms is two slabs back to back
and each side shows, and is labelled with, the room it faces. Doors (``house.doors``) are gaps in both
slabs under a lintel, with a frame round single doors.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.dimensions import FRAME_DEPTH, FRAME_WIDTH, LINTEL_HEIGHT, WALL_HEIGHT, WALL_THICKNESS
from ksaven.sensors.scene.materials import CEILING_P, HANDRAIL_P, _floor_texture, _wall_texture
from ksaven.sensors.scene.meshes import _FACES, _UP, _Mesh
from ksaven.sensors.scene.palettes import METALS, PAINTS, WOODS
from ksaven.sensors.scene.textures import TEXELS_PER_METRE, _Atlas, _fill, _noise, _pick, _planks
from ksaven.world.house import HouseWorld


def _wall_runs(closed: list[bool]) -> list[tuple[int, int, bool]]:
    """Maximal runs ``(start, stop, is_wall)`` of equal values along a side."""
    runs, start = [], 0
    for k in range(1, len(closed) + 1):
        if k == len(closed) or closed[k] != closed[start]:
            runs.append((start, k, closed[start]))
            start = k
    return runs


def _slab(axis: int, line: float, inward: float, a0, a1, z0, z1, depth: float, offset: float):
    """Corners ``(lo, hi)`` of a box on the grid line ``line`` (normal along ``axis``): ``offset`` to
    ``offset + depth`` into the room (``inward`` is +1 or -1), ``a0..a1`` along the line, ``z0..z1`` up."""
    lo, hi = np.zeros(3), np.zeros(3)
    near, far = line + inward * offset, line + inward * (offset + depth)
    lo[axis], hi[axis] = min(near, far), max(near, far)
    lo[1 - axis], hi[1 - axis] = a0, a1
    lo[2], hi[2] = z0, z1
    return lo, hi


def _build_room(mesh: _Mesh, atlas: _Atlas, house: HouseWorld, index: int, open_x, open_y, rng) -> None:
    """Floor and ceiling quads per cell, one wall slab per run of wall along each side, lintels, frames."""
    room = house.rooms[index]
    floor = atlas.add(_floor_texture(rng, room.region))
    wall_img, plain, trim_color = _wall_texture(rng, room.region)
    wall, lintel, trim = atlas.add(wall_img), atlas.solid(plain), atlas.solid(trim_color)
    has_ceiling = rng.random() < CEILING_P.get(room.region, 1.0)
    ceiling_color = _pick(rng, PAINTS["neutral"][:3])
    if rng.random() < (0.8 if room.region == "spa/sauna" else 0.06):
        ceiling = atlas.add(_planks(rng, TEXELS_PER_METRE, TEXELS_PER_METRE, _pick(rng, WOODS), 12, True))
    else:
        ceiling = atlas.add(_noise(rng, _fill(8, 8, ceiling_color * 0.92), 0.01))
    handrail = rng.random() < HANDRAIL_P.get(room.region, 0.0)
    rail = atlas.solid(_pick(rng, WOODS + METALS[:3]))
    ys, xs = np.nonzero(house.room_map == index)
    for x, y in zip(xs, ys, strict=True):
        mesh.quad((x + 0.5, y + 0.5, 0.0), (0.5, 0, 0), (0, 0.5, 0), floor, textured=True)
        if has_ceiling:
            # lit as if facing up: a ceiling lit only by ambient light reads as a dark lid
            mesh.quad((x + 0.5, y + 0.5, WALL_HEIGHT), (0.5, 0, 0), (0, -0.5, 0), ceiling, textured=True, shading=_UP)
    height, width = house.room_map.shape
    t = WALL_THICKNESS
    # each side: its name, the grid line it lies on, its first cell along the line, which unit segments are walls
    sides = []
    sides_of_room = (
        ("-x", room.x0, range(room.y0, room.y1)),
        ("+x", room.x1, range(room.y0, room.y1)),
        ("-y", room.y0, range(room.x0, room.x1)),
        ("+y", room.y1, range(room.x0, room.x1)),
    )
    for side, fixed, along in sides_of_room:
        boundary = fixed - 1  # index of the boundary on the line ``fixed`` in open_x / open_y
        if side in ("-x", "+x"):
            closed = [not (0 <= boundary < width - 1 and open_x[k, boundary]) for k in along]
        else:
            closed = [not (0 <= boundary < height - 1 and open_y[boundary, k]) for k in along]
        sides.append((side, fixed, along.start, closed))
    for side, fixed, start, closed in sides:
        axis = 0 if side in ("-x", "+x") else 1  # the axis the wall's normal lies on
        inward = 1.0 if side[0] == "-" else -1.0
        face = ("+" if inward > 0 else "-") + "xy"[axis]  # the slab's face towards the room
        runs = _wall_runs(closed)

        def slab(a0, a1, z0, z1, depth=t, offset=0.0, axis=axis, fixed=fixed, inward=inward):
            return _slab(axis, fixed, inward, a0, a1, z0, z1, depth, offset)

        for a0, a1, is_wall in runs:
            a0, a1 = start + a0, start + a1
            if is_wall:
                lo, hi = slab(a0, a1, 0.0, WALL_HEIGHT)
                along_faces = ("+y", "-y") if axis == 0 else ("+x", "-x")
                mesh.box(lo, hi, {f: lintel for f in along_faces})  # ends: jambs of doors
                for k in range(a0, a1):  # the room side, a textured quad per metre
                    lo_k, hi_k = slab(k, k + 1, 0.0, WALL_HEIGHT)
                    mesh.box(lo_k, hi_k, {face: wall}, frozenset({face}))
                if handrail:
                    lo, hi = slab(a0, a1, 0.88, 0.93, depth=0.05, offset=t + 0.02)
                    back = ("-" if face[0] == "+" else "+") + face[1]
                    mesh.box(lo, hi, {f: rail for f in _FACES if f not in ("-z", back)})
            else:
                lo, hi = slab(a0, a1, LINTEL_HEIGHT, WALL_HEIGHT)
                mesh.box(lo, hi, {face: lintel, "-z": lintel})
                if a1 - a0 == 1:  # a single door gets a frame on this side, where wall flanks it
                    frame_faces = {f: trim for f in _FACES if f != "-z"}
                    top0, top1 = float(a0), float(a1)
                    for k, left in ((a0 - 1, a0 - FRAME_WIDTH), (a1, float(a1))):
                        if 0 <= k - start < len(closed) and closed[k - start]:
                            lo, hi = slab(left, left + FRAME_WIDTH, 0.0, LINTEL_HEIGHT, depth=FRAME_DEPTH, offset=t)
                            mesh.box(lo, hi, frame_faces)
                            top0, top1 = min(top0, left), max(top1, left + FRAME_WIDTH)
                    lo, hi = slab(top0, top1, LINTEL_HEIGHT, LINTEL_HEIGHT + FRAME_WIDTH, depth=FRAME_DEPTH, offset=t)
                    mesh.box(lo, hi, {**frame_faces, "-z": trim})
