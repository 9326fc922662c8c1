"""Which builder makes each object category, and which side of each object's box is its back."""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.fittings import (
    _build_bathtub,
    _build_counter,
    _build_shower,
    _build_sink,
    _build_toilet,
    _build_towel,
)
from ksaven.sensors.scene.furniture import (
    _build_bed,
    _build_cabinet,
    _build_chair,
    _build_chest_of_drawers,
    _build_clothes,
    _build_cushion,
    _build_fireplace,
    _build_gym_equipment,
    _build_picture,
    _build_plant,
    _build_seating,
    _build_sofa,
    _build_stool,
    _build_table,
    _build_tv_monitor,
)
from ksaven.world import camera
from ksaven.world.furnishing import SHAPES
from ksaven.world.house import HouseWorld

_BUILDERS = {
    "chair": _build_chair,
    "table": _build_table,
    "picture": _build_picture,
    "cabinet": _build_cabinet,
    "cushion": _build_cushion,
    "sofa": _build_sofa,
    "bed": _build_bed,
    "chest_of_drawers": _build_chest_of_drawers,
    "plant": _build_plant,
    "sink": _build_sink,
    "toilet": _build_toilet,
    "stool": _build_stool,
    "towel": _build_towel,
    "tv_monitor": _build_tv_monitor,
    "shower": _build_shower,
    "bathtub": _build_bathtub,
    "counter": _build_counter,
    "fireplace": _build_fireplace,
    "gym_equipment": _build_gym_equipment,
    "seating": _build_seating,
    "clothes": _build_clothes,
}

_FACES_HOST = {"chair": ("table", "counter"), "stool": ("counter", "table")}


def _orientation(house: HouseWorld, index: int) -> tuple[str, tuple[str, ...]]:
    """The side of object ``index``'s box that is its back, and the sides touching its room's walls."""
    obj = house.objects[index]
    room = house.rooms[obj.room]
    x0, y0, _, x1, y1, _ = obj.box
    gaps = {"-x": x0 - room.x0, "+x": room.x1 - x1, "-y": y0 - room.y0, "+y": room.y1 - y1}
    touching = tuple(s for s, g in gaps.items() if g < 0.02)
    hosts = [o for o in house.objects if o.category in _FACES_HOST.get(obj.category, ()) and o.room == obj.room]
    if hosts:  # the seat faces the nearest host: its back is the side away from it
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        host = min(hosts, key=lambda h: camera.footprint_distance(np.array([[cx, cy]]), h.box)[0])
        hx, hy = (host.box[0] + host.box[3]) / 2, (host.box[1] + host.box[4]) / 2
        dx, dy = hx - cx, hy - cy
        if abs(dx) >= abs(dy):
            return ("-x" if dx > 0 else "+x"), touching
        return ("-y" if dy > 0 else "+y"), touching
    shape = SHAPES[obj.category]

    def fits_depth(side: str) -> bool:  # the box's extent away from that wall is the category's depth
        depth = (x1 - x0) if side in ("-x", "+x") else (y1 - y0)
        return shape.depth[0] - 0.02 <= depth <= shape.depth[1] + 0.02

    candidates = sorted(gaps, key=lambda s: (gaps[s] > 0.02, not fits_depth(s), gaps[s]))
    return candidates[0], touching
