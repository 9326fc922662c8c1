"""Builders of bathroom and kitchen fittings: sink, toilet, towel, shower, bathtub and counter."""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.object_frame import _ObjectFrame
from ksaven.sensors.scene.palettes import CERAMICS, DARKS, FABRICS, METALS, PAINTS, STONES, WOODS
from ksaven.sensors.scene.textures import _fill, _front_panel, _jitter, _noise, _pick, _rgb, _tiles


def _build_sink(obj: _ObjectFrame) -> None:
    rng = obj.rng
    vanity_color = obj.pick(WOODS, CERAMICS[:3], PAINTS["cool"], DARKS)
    ceramic = obj.pick(CERAMICS[:5])
    top_color = ceramic if rng.random() < 0.6 else obj.pick(STONES)
    handle, tap = obj.pick(METALS), obj.solid(obj.pick(METALS[:2], METALS[3:4]))
    top_z = obj.height - rng.uniform(0.12, 0.16)
    plinth = rng.uniform(0.0, 0.1)
    if rng.random() < 0.25:  # a pedestal basin instead of a vanity
        obj.prism(obj.width / 2, 0.45 * obj.depth, 0.12, 0.1, 0, top_z - 0.04, obj.solid(ceramic))
        obj.box(0.05, 0, top_z - 0.12, obj.width - 0.05, obj.depth, top_z, obj.solid(ceramic))
    else:
        doors = 2 if obj.width > 0.6 else 1
        front = obj.atlas.add(_front_panel(rng, obj.width, top_z - plinth, vanity_color, doors, 1, handle, "doors"))
        obj.box(0, 0, plinth, obj.width, obj.depth - 0.02, top_z - 0.03, obj.solid(vanity_color), {"front": front})
        obj.box(0, 0, top_z - 0.03, obj.width, obj.depth, top_z, obj.solid(top_color))
        if plinth > 0.02:
            obj.box(0.02, 0.02, 0, obj.width - 0.02, obj.depth - 0.06, plinth, obj.shade(vanity_color, 0.5))
    basin, inside = obj.solid(ceramic), obj.shade(ceramic, 0.78)
    ba0, ba1, bb0, bb1 = 0.18 * obj.width, 0.82 * obj.width, 0.22 * obj.depth, 0.9 * obj.depth
    rim, rim_top = 0.03, top_z + rng.uniform(0.05, 0.1)
    obj.box(ba0, bb0, top_z, ba1, bb1, top_z + 0.01, inside, skip=("bottom",))
    for box in (
        (ba0, bb0, ba0 + rim, bb1),
        (ba1 - rim, bb0, ba1, bb1),
        (ba0, bb0, ba1, bb0 + rim),
        (ba0, bb1 - rim, ba1, bb1),
    ):
        obj.box(box[0], box[1], top_z, box[2], box[3], rim_top, basin)
    obj.box(obj.width / 2 - 0.015, 0.04, top_z, obj.width / 2 + 0.015, 0.07, obj.height, tap)
    obj.box(obj.width / 2 - 0.012, 0.04, obj.height - 0.025, obj.width / 2 + 0.012, bb0 + 0.06, obj.height, tap)


def _build_toilet(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(CERAMICS) if rng.random() < 0.9 else obj.pick(CERAMICS[:1])
    body, seat = obj.solid(color), obj.solid(color if rng.random() < 0.7 else obj.pick(WOODS, DARKS))
    shadow = obj.shade(color, 0.8)
    tank_d = rng.uniform(0.17, 0.22)
    bowl_top = rng.uniform(0.37, 0.41)
    tank_bottom = bowl_top + rng.uniform(0.0, 0.06)
    obj.box(0.04 * obj.width, 0, tank_bottom, 0.96 * obj.width, tank_d, obj.height, body, skip=("bottom",))
    obj.box(0.03 * obj.width, 0, obj.height - 0.025, 0.97 * obj.width, tank_d + 0.01, obj.height, shadow)  # tank lid
    obj.box(0.3 * obj.width, 0, 0, 0.7 * obj.width, tank_d + 0.08, tank_bottom, body)  # trap and back
    cb = tank_d + (obj.depth - tank_d) * 0.5
    obj.prism(obj.width / 2, cb, 0.22 * obj.width, 0.28 * (obj.depth - tank_d), 0, bowl_top - 0.1, body)  # pedestal
    rb = (obj.depth - tank_d) * 0.5
    obj.prism(obj.width / 2, cb, 0.5 * obj.width, rb, bowl_top - 0.12, bowl_top, body, top=shadow)
    obj.prism(obj.width / 2, cb, 0.5 * obj.width, rb, bowl_top, bowl_top + 0.025, seat, top=seat)
    obj.box(
        0.35 * obj.width,
        tank_d * 0.3,
        obj.height - 0.01,
        0.45 * obj.width,
        tank_d * 0.5,
        obj.height,
        obj.solid(obj.pick(METALS[:2])),
    )


def _build_towel(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(CERAMICS[:4], FABRICS, PAINTS["cool"], PAINTS["warm"])
    rail = obj.solid(obj.pick(METALS[:4]))
    img = _noise(rng, _fill(32, 24, color), 0.05)
    if rng.random() < 0.5:  # woven bands near the hem
        band = np.clip(_pick(rng, FABRICS + CERAMICS[:2]), 0, 255)
        img[-7:-5], img[-3:-2] = band, band
    cloth = obj.atlas.add(img)
    obj.box(0, 0, obj.height - 0.03, obj.width, obj.depth, obj.height, rail, skip=())
    obj.box(
        0.04 * obj.width,
        0.1 * obj.depth,
        0,
        0.96 * obj.width,
        0.55 * obj.depth,
        obj.height - 0.03,
        obj.shade(color, 0.85),
    )
    obj.box(
        0.04 * obj.width,
        0.55 * obj.depth,
        rng.uniform(0.25, 0.45) * obj.height,
        0.96 * obj.width,
        obj.depth,
        obj.height - 0.02,
        obj.solid(color),
        {"front": cloth},
    )


def _build_shower(obj: _ObjectFrame) -> None:
    rng = obj.rng
    tray, metal = obj.solid(obj.pick(CERAMICS[:4])), obj.solid(obj.pick(METALS[:3]))
    glass_color = _jitter(rng, (196, 214, 220), 0.05)
    glass = obj.atlas.add(_noise(rng, _fill(16, 16, glass_color), 0.03))
    tile_color = obj.pick(CERAMICS, PAINTS["cool"], STONES[:3])
    tiles = obj.atlas.add(
        _tiles(rng, 120, 60, 6, (tile_color, tile_color), np.clip(_rgb(tile_color) * 0.75, 0, 255), False)
    )
    tray_h, glass_t = rng.uniform(0.04, 0.09), 0.012
    top = obj.height - 0.03
    obj.box(0, 0, 0, obj.width, obj.depth, tray_h, tray)
    obj.box(
        0.04,
        0.04,
        tray_h - 0.005,
        obj.width - 0.04,
        obj.depth - 0.04,
        tray_h + 0.002,
        obj.shade(_rgb((230, 230, 230)), 0.8),
    )
    # tiled lining on the sides against walls, glass on the open ones, the front half open
    sides = {
        "back": (0, 0, obj.width, 0.02),
        "left": (0, 0, 0.02, obj.depth),
        "right": (obj.width - 0.02, 0, obj.width, obj.depth),
        "front": (0, obj.depth - glass_t, obj.width, obj.depth),
    }
    for name, (a0, b0, a1, b1) in sides.items():
        if name in obj.touching or name == "back":
            obj.box(a0, b0, tray_h, a1, b1, top, tiles, {"front": tiles, "left": tiles, "right": tiles})
        elif name == "front":
            obj.box(0.45 * obj.width, b0, tray_h, obj.width, b1, top, glass, {"front": glass})
            obj.box(0.43 * obj.width, b0, tray_h, 0.45 * obj.width, b1, top, metal)
        else:
            obj.box(a0, b0 + 0.03, tray_h, a1, b1 - 0.03, top, glass, {"left": glass, "right": glass})
    obj.box(0, 0, top, obj.width, 0.03, obj.height, metal)
    obj.box(0, obj.depth - 0.03, top, obj.width, obj.depth, obj.height, metal)
    obj.box(obj.width / 2 - 0.015, 0.02, 1.0, obj.width / 2 + 0.015, 0.05, obj.height - 0.2, metal)  # riser
    obj.box(obj.width / 2 - 0.09, 0.03, obj.height - 0.24, obj.width / 2 + 0.09, 0.24, obj.height - 0.2, metal)  # head
    obj.box(obj.width / 2 - 0.05, 0.02, 1.05, obj.width / 2 + 0.05, 0.07, 1.15, metal)  # mixer


def _build_bathtub(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(CERAMICS)
    shell, inside = obj.solid(color), obj.shade(color, 0.82)
    panel_color = color if rng.random() < 0.6 else obj.pick(WOODS, PAINTS["cool"])
    wall = rng.uniform(0.07, 0.1)
    obj.box(0, obj.depth - wall, 0, obj.width, obj.depth, obj.height, obj.solid(panel_color), skip=("bottom", "back"))
    obj.box(0, 0, 0, obj.width, wall, obj.height, shell, skip=("bottom", "back"))
    for a0 in (0.0, obj.width - wall * 1.6):
        obj.box(a0, wall, 0, a0 + wall * 1.6, obj.depth - wall, obj.height, shell, skip=("bottom", "back", "front"))
    obj.box(wall * 1.6, wall, 0, obj.width - wall * 1.6, obj.depth - wall, 0.14, inside, skip=("bottom",))
    obj.box(
        wall * 1.6 + 0.1,
        obj.depth / 2 - 0.03,
        0.14,
        wall * 1.6 + 0.15,
        obj.depth / 2 + 0.03,
        0.145,
        obj.solid(METALS[1]),
    )  # drain
    obj.box(
        obj.width - wall * 1.4,
        obj.depth / 2 - 0.04,
        obj.height - 0.005,
        obj.width - wall * 0.4,
        obj.depth / 2 + 0.04,
        obj.height,
        obj.solid(obj.pick(METALS[:2])),
    )


def _build_counter(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(WOODS, CERAMICS[:3], PAINTS["cool"], PAINTS["deep"], DARKS[2:3])
    handle = obj.pick(METALS)
    worktop_color = obj.pick(STONES, WOODS[:3], CERAMICS[:2])
    plinth, top_t = rng.uniform(0.08, 0.12), rng.uniform(0.03, 0.05)
    units = max(1, int(round(obj.width / 0.6)))
    front = obj.atlas.add(_front_panel(rng, obj.width, obj.height - top_t - plinth, color, units, 2, handle, "counter"))
    obj.box(0, 0, plinth, obj.width, obj.depth - 0.03, obj.height - top_t, obj.solid(color), {"front": front})
    obj.box(0.02, 0, 0, obj.width - 0.02, obj.depth - 0.08, plinth, obj.shade(color, 0.4))
    top = _noise(rng, _fill(max(8, int(obj.depth * 48)), max(8, int(obj.width * 48)), worktop_color), 0.04)
    if rng.random() < 0.55:  # a hob
        hw, hd = int(0.6 * 48), int(0.5 * 48)
        h0 = int(rng.integers(0, max(1, top.shape[1] - hw)))
        d0 = (top.shape[0] - hd) // 2
        top[d0 : d0 + hd, h0 : h0 + hw] = (26, 26, 28)
        for dy, dx in ((0.28, 0.27), (0.28, 0.73), (0.72, 0.27), (0.72, 0.73)):
            y, x = d0 + int(dy * hd), h0 + int(dx * hw)
            top[y - 3 : y + 3, x - 3 : x + 3] = (70, 70, 74)
    obj.box(
        0,
        0,
        obj.height - top_t,
        obj.width,
        obj.depth,
        obj.height,
        obj.solid(worktop_color),
        {"top": obj.atlas.add(top)},
    )
