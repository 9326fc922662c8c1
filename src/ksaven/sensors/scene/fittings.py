"""Builders of bathroom and kitchen fittings: sink, toilet, towel, shower, bathtub and counter."""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.object_frame import _Part
from ksaven.sensors.scene.palettes import CERAMICS, DARKS, FABRICS, METALS, PAINTS, STONES, WOODS
from ksaven.sensors.scene.textures import _fill, _front_panel, _jitter, _noise, _pick, _rgb, _tiles


def _build_sink(o: _Part) -> None:
    rng = o.rng
    vanity_color = o.pick(WOODS, CERAMICS[:3], PAINTS["cool"], DARKS)
    ceramic = o.pick(CERAMICS[:5])
    top_color = ceramic if rng.random() < 0.6 else o.pick(STONES)
    handle, tap = o.pick(METALS), o.solid(o.pick(METALS[:2], METALS[3:4]))
    top_z = o.H - rng.uniform(0.12, 0.16)
    plinth = rng.uniform(0.0, 0.1)
    if rng.random() < 0.25:  # a pedestal basin instead of a vanity
        o.prism(o.W / 2, 0.45 * o.D, 0.12, 0.1, 0, top_z - 0.04, o.solid(ceramic))
        o.box(0.05, 0, top_z - 0.12, o.W - 0.05, o.D, top_z, o.solid(ceramic))
    else:
        doors = 2 if o.W > 0.6 else 1
        front = o.atlas.add(_front_panel(rng, o.W, top_z - plinth, vanity_color, doors, 1, handle, "doors"))
        o.box(0, 0, plinth, o.W, o.D - 0.02, top_z - 0.03, o.solid(vanity_color), {"front": front})
        o.box(0, 0, top_z - 0.03, o.W, o.D, top_z, o.solid(top_color))
        if plinth > 0.02:
            o.box(0.02, 0.02, 0, o.W - 0.02, o.D - 0.06, plinth, o.shade(vanity_color, 0.5))
    basin, inside = o.solid(ceramic), o.shade(ceramic, 0.78)
    ba0, ba1, bb0, bb1 = 0.18 * o.W, 0.82 * o.W, 0.22 * o.D, 0.9 * o.D
    rim, rim_top = 0.03, top_z + rng.uniform(0.05, 0.1)
    o.box(ba0, bb0, top_z, ba1, bb1, top_z + 0.01, inside, skip=("bottom",))
    for box in (
        (ba0, bb0, ba0 + rim, bb1),
        (ba1 - rim, bb0, ba1, bb1),
        (ba0, bb0, ba1, bb0 + rim),
        (ba0, bb1 - rim, ba1, bb1),
    ):
        o.box(box[0], box[1], top_z, box[2], box[3], rim_top, basin)
    o.box(o.W / 2 - 0.015, 0.04, top_z, o.W / 2 + 0.015, 0.07, o.H, tap)
    o.box(o.W / 2 - 0.012, 0.04, o.H - 0.025, o.W / 2 + 0.012, bb0 + 0.06, o.H, tap)


def _build_toilet(o: _Part) -> None:
    rng = o.rng
    color = o.pick(CERAMICS) if rng.random() < 0.9 else o.pick(CERAMICS[:1])
    body, seat = o.solid(color), o.solid(color if rng.random() < 0.7 else o.pick(WOODS, DARKS))
    shadow = o.shade(color, 0.8)
    tank_d = rng.uniform(0.17, 0.22)
    bowl_top = rng.uniform(0.37, 0.41)
    tank_bottom = bowl_top + rng.uniform(0.0, 0.06)
    o.box(0.04 * o.W, 0, tank_bottom, 0.96 * o.W, tank_d, o.H, body, skip=("bottom",))
    o.box(0.03 * o.W, 0, o.H - 0.025, 0.97 * o.W, tank_d + 0.01, o.H, shadow)  # tank lid
    o.box(0.3 * o.W, 0, 0, 0.7 * o.W, tank_d + 0.08, tank_bottom, body)  # trap and back
    cb = tank_d + (o.D - tank_d) * 0.5
    o.prism(o.W / 2, cb, 0.22 * o.W, 0.28 * (o.D - tank_d), 0, bowl_top - 0.1, body)  # pedestal
    rb = (o.D - tank_d) * 0.5
    o.prism(o.W / 2, cb, 0.5 * o.W, rb, bowl_top - 0.12, bowl_top, body, top=shadow)
    o.prism(o.W / 2, cb, 0.5 * o.W, rb, bowl_top, bowl_top + 0.025, seat, top=seat)
    o.box(0.35 * o.W, tank_d * 0.3, o.H - 0.01, 0.45 * o.W, tank_d * 0.5, o.H, o.solid(o.pick(METALS[:2])))


def _build_towel(o: _Part) -> None:
    rng = o.rng
    color = o.pick(CERAMICS[:4], FABRICS, PAINTS["cool"], PAINTS["warm"])
    rail = o.solid(o.pick(METALS[:4]))
    img = _noise(rng, _fill(32, 24, color), 0.05)
    if rng.random() < 0.5:  # woven bands near the hem
        band = np.clip(_pick(rng, FABRICS + CERAMICS[:2]), 0, 255)
        img[-7:-5], img[-3:-2] = band, band
    cloth = o.atlas.add(img)
    o.box(0, 0, o.H - 0.03, o.W, o.D, o.H, rail, skip=())
    o.box(0.04 * o.W, 0.1 * o.D, 0, 0.96 * o.W, 0.55 * o.D, o.H - 0.03, o.shade(color, 0.85))
    o.box(
        0.04 * o.W,
        0.55 * o.D,
        rng.uniform(0.25, 0.45) * o.H,
        0.96 * o.W,
        o.D,
        o.H - 0.02,
        o.solid(color),
        {"front": cloth},
    )


def _build_shower(o: _Part) -> None:
    rng = o.rng
    tray, metal = o.solid(o.pick(CERAMICS[:4])), o.solid(o.pick(METALS[:3]))
    glass_color = _jitter(rng, (196, 214, 220), 0.05)
    glass = o.atlas.add(_noise(rng, _fill(16, 16, glass_color), 0.03))
    tile_color = o.pick(CERAMICS, PAINTS["cool"], STONES[:3])
    tiles = o.atlas.add(
        _tiles(rng, 120, 60, 6, (tile_color, tile_color), np.clip(_rgb(tile_color) * 0.75, 0, 255), False)
    )
    tray_h, g = rng.uniform(0.04, 0.09), 0.012
    top = o.H - 0.03
    o.box(0, 0, 0, o.W, o.D, tray_h, tray)
    o.box(0.04, 0.04, tray_h - 0.005, o.W - 0.04, o.D - 0.04, tray_h + 0.002, o.shade(_rgb((230, 230, 230)), 0.8))
    # tiled lining on the sides against walls, glass on the open ones, the front half open
    sides = {
        "back": (0, 0, o.W, 0.02),
        "left": (0, 0, 0.02, o.D),
        "right": (o.W - 0.02, 0, o.W, o.D),
        "front": (0, o.D - g, o.W, o.D),
    }
    for name, (a0, b0, a1, b1) in sides.items():
        if name in o.touching or name == "back":
            o.box(a0, b0, tray_h, a1, b1, top, tiles, {"front": tiles, "left": tiles, "right": tiles})
        elif name == "front":
            o.box(0.45 * o.W, b0, tray_h, o.W, b1, top, glass, {"front": glass})
            o.box(0.43 * o.W, b0, tray_h, 0.45 * o.W, b1, top, metal)
        else:
            o.box(a0, b0 + 0.03, tray_h, a1, b1 - 0.03, top, glass, {"left": glass, "right": glass})
    o.box(0, 0, top, o.W, 0.03, o.H, metal)
    o.box(0, o.D - 0.03, top, o.W, o.D, o.H, metal)
    o.box(o.W / 2 - 0.015, 0.02, 1.0, o.W / 2 + 0.015, 0.05, o.H - 0.2, metal)  # riser
    o.box(o.W / 2 - 0.09, 0.03, o.H - 0.24, o.W / 2 + 0.09, 0.24, o.H - 0.2, metal)  # head
    o.box(o.W / 2 - 0.05, 0.02, 1.05, o.W / 2 + 0.05, 0.07, 1.15, metal)  # mixer


def _build_bathtub(o: _Part) -> None:
    rng = o.rng
    color = o.pick(CERAMICS)
    shell, inside = o.solid(color), o.shade(color, 0.82)
    panel_color = color if rng.random() < 0.6 else o.pick(WOODS, PAINTS["cool"])
    wall = rng.uniform(0.07, 0.1)
    o.box(0, o.D - wall, 0, o.W, o.D, o.H, o.solid(panel_color), skip=("bottom", "back"))
    o.box(0, 0, 0, o.W, wall, o.H, shell, skip=("bottom", "back"))
    for a0 in (0.0, o.W - wall * 1.6):
        o.box(a0, wall, 0, a0 + wall * 1.6, o.D - wall, o.H, shell, skip=("bottom", "back", "front"))
    o.box(wall * 1.6, wall, 0, o.W - wall * 1.6, o.D - wall, 0.14, inside, skip=("bottom",))
    o.box(wall * 1.6 + 0.1, o.D / 2 - 0.03, 0.14, wall * 1.6 + 0.15, o.D / 2 + 0.03, 0.145, o.solid(METALS[1]))  # drain
    o.box(
        o.W - wall * 1.4,
        o.D / 2 - 0.04,
        o.H - 0.005,
        o.W - wall * 0.4,
        o.D / 2 + 0.04,
        o.H,
        o.solid(o.pick(METALS[:2])),
    )


def _build_counter(o: _Part) -> None:
    rng = o.rng
    color = o.pick(WOODS, CERAMICS[:3], PAINTS["cool"], PAINTS["deep"], DARKS[2:3])
    handle = o.pick(METALS)
    worktop_color = o.pick(STONES, WOODS[:3], CERAMICS[:2])
    plinth, t = rng.uniform(0.08, 0.12), rng.uniform(0.03, 0.05)
    units = max(1, int(round(o.W / 0.6)))
    front = o.atlas.add(_front_panel(rng, o.W, o.H - t - plinth, color, units, 2, handle, "counter"))
    o.box(0, 0, plinth, o.W, o.D - 0.03, o.H - t, o.solid(color), {"front": front})
    o.box(0.02, 0, 0, o.W - 0.02, o.D - 0.08, plinth, o.shade(color, 0.4))
    top = _noise(rng, _fill(max(8, int(o.D * 48)), max(8, int(o.W * 48)), worktop_color), 0.04)
    if rng.random() < 0.55:  # a hob
        hw, hd = int(0.6 * 48), int(0.5 * 48)
        h0 = int(rng.integers(0, max(1, top.shape[1] - hw)))
        d0 = (top.shape[0] - hd) // 2
        top[d0 : d0 + hd, h0 : h0 + hw] = (26, 26, 28)
        for dy, dx in ((0.28, 0.27), (0.28, 0.73), (0.72, 0.27), (0.72, 0.73)):
            y, x = d0 + int(dy * hd), h0 + int(dx * hw)
            top[y - 3 : y + 3, x - 3 : x + 3] = (70, 70, 74)
    o.box(0, 0, o.H - t, o.W, o.D, o.H, o.solid(worktop_color), {"top": o.atlas.add(top)})
