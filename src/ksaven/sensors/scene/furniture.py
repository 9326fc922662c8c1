"""Builders of furniture, decor and equipment (all but bathroom and kitchen fittings): one function per
category, shaping its parts in the object's frame.

A bed is a frame, a mattress, a duvet, pillows and a headboard; a chair four legs, a seat and a back; ...
Colours and proportions vary per instance, drawn from the object's own generator.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.object_frame import _legs, _ObjectFrame
from ksaven.sensors.scene.palettes import (
    CERAMICS,
    DARKS,
    FABRICS,
    FOLIAGE,
    METALS,
    PAINTS,
    PLASTICS,
    POTS,
    STONES,
    WALL_EXTERIOR,
    WOODS,
)
from ksaven.sensors.scene.textures import _bricks, _canvas, _fabric, _fill, _front_panel, _noise, _pick, _rgb, _screen


def _build_chair(obj: _ObjectFrame) -> None:
    rng = obj.rng
    frame_color = obj.pick(WOODS, METALS[:3], PLASTICS[:2])
    frame = obj.solid(frame_color)
    upholstered = rng.random() < 0.45
    seat_color = obj.pick(FABRICS) if upholstered else frame_color
    seat = obj.solid(seat_color)
    seat_z = min(0.48, 0.55 * obj.height) * rng.uniform(0.92, 1.0)
    seat_t = rng.uniform(0.04, 0.07) if not upholstered else rng.uniform(0.07, 0.1)
    leg = rng.uniform(0.03, 0.05)
    _legs(obj, 0.01, leg, seat_z - seat_t, frame)
    obj.box(0, 0, seat_z - seat_t, obj.width, obj.depth, seat_z, seat)
    back_t = rng.uniform(0.03, 0.06)
    if upholstered or rng.random() < 0.4:  # solid back
        obj.box(0.02, 0, seat_z, obj.width - 0.02, back_t, obj.height, seat if upholstered else frame)
    else:  # posts and a top rail over slats
        for a in (0.01, obj.width - 0.01 - leg):
            obj.box(a, 0, seat_z, a + leg, back_t, obj.height, frame)
        obj.box(0.01, 0, obj.height - rng.uniform(0.08, 0.15), obj.width - 0.01, back_t, obj.height, frame)
        for k in range(int(rng.integers(2, 4))):
            a = obj.width * (k + 1) / 4 if k < 3 else obj.width / 2
            obj.box(a - 0.015, 0.005, seat_z, a + 0.015, back_t - 0.005, obj.height, frame)


def _build_table(obj: _ObjectFrame) -> None:
    rng = obj.rng
    style = rng.choice(["wood", "wood", "white", "glass", "dark"])
    top_color = {
        "wood": obj.pick(WOODS),
        "white": obj.pick(CERAMICS[:3]),
        "glass": _rgb((170, 196, 190)),
        "dark": obj.pick(DARKS),
    }[style]
    leg_color = top_color if style in ("wood", "white") and rng.random() < 0.7 else obj.pick(METALS, WOODS)
    top, legs = obj.solid(top_color), obj.solid(leg_color)
    top_t = rng.uniform(0.03, 0.05)
    obj.box(0, 0, obj.height - top_t, obj.width, obj.depth, obj.height, top, skip=())
    inset, size = rng.uniform(0.03, 0.1), rng.uniform(0.04, 0.08)
    if rng.random() < 0.2 and obj.width < 1.2:  # pedestal
        obj.prism(obj.width / 2, obj.depth / 2, 0.07, 0.07, 0.03, obj.height - top_t, legs)
        obj.prism(obj.width / 2, obj.depth / 2, 0.28 * obj.width, 0.28 * obj.depth, 0, 0.03, legs, top=legs)
    else:
        _legs(obj, inset, size, obj.height - top_t, legs)
        if rng.random() < 0.6:  # apron under the top
            apron = obj.shade(top_color, 0.85)
            obj.box(
                inset, inset, obj.height - top_t - 0.08, obj.width - inset, obj.depth - inset, obj.height - top_t, apron
            )


def _build_picture(obj: _ObjectFrame) -> None:
    frame = obj.pick(WOODS, DARKS, METALS[:1], CERAMICS[:1])
    obj.box(
        0,
        0,
        0,
        obj.width,
        obj.depth,
        obj.height,
        obj.solid(frame),
        {"front": obj.atlas.add(_canvas(obj.rng, obj.width, obj.height, frame))},
        skip=("back",),
    )


def _build_cabinet(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(WOODS, CERAMICS[:3], PAINTS["cool"], PAINTS["deep"])
    handle = obj.pick(METALS)
    body = obj.solid(color)
    plinth_h = rng.uniform(0.0, 0.1)
    doors = max(1, int(round(obj.width / rng.uniform(0.4, 0.6))))
    rows = 2 if obj.height > 1.5 and rng.random() < 0.6 else 1
    front = obj.atlas.add(_front_panel(rng, obj.width, obj.height - plinth_h, color, doors, rows, handle, "doors"))
    top_t = 0.03 if rng.random() < 0.5 else 0.0
    obj.box(0, 0, plinth_h, obj.width, obj.depth - 0.015, obj.height - top_t, body, {"front": front})
    if top_t:
        obj.box(0, 0, obj.height - top_t, obj.width, obj.depth, obj.height, obj.shade(color, 0.9))
    if plinth_h > 0.02:
        obj.box(0.03, 0.02, 0, obj.width - 0.03, obj.depth - 0.06, plinth_h, obj.shade(color, 0.45))


def _build_cushion(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(FABRICS, PLASTICS[2:6])
    side = obj.solid(color)
    top = obj.atlas.add(_fabric(rng, color, rng.random() < 0.35))
    obj.box(0.05 * obj.width, 0.05 * obj.depth, 0, 0.95 * obj.width, 0.95 * obj.depth, obj.height, side, {"top": top})
    obj.box(0, 0, 0.2 * obj.height, obj.width, obj.depth, 0.75 * obj.height, obj.shade(color, 0.95))


def _build_sofa(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(FABRICS)
    main, cushion, dark = obj.solid(color), obj.shade(color, 1.08), obj.solid(obj.pick(DARKS, WOODS[2:5]))
    foot = rng.uniform(0.04, 0.12)
    base_top = rng.uniform(0.36, 0.42)
    arm = rng.uniform(0.1, 0.22)
    back_d = rng.uniform(0.16, 0.24)
    arm_h = min(obj.height - 0.05, rng.uniform(0.55, 0.68))
    _legs(obj, 0.04, 0.05, foot, dark)
    obj.box(0, 0, foot, obj.width, obj.depth, base_top, main)
    obj.box(0, 0, foot, obj.width, back_d, obj.height, main)
    for a0 in (0.0, obj.width - arm):
        obj.box(a0, back_d, foot, a0 + arm, obj.depth, arm_h, main)
    seats = 3 if obj.width - 2 * arm > 1.6 else 2
    seat_width = (obj.width - 2 * arm) / seats
    for k in range(seats):
        a0 = arm + k * seat_width
        obj.box(
            a0 + 0.005,
            back_d,
            base_top,
            a0 + seat_width - 0.005,
            obj.depth - 0.02,
            base_top + rng.uniform(0.08, 0.12),
            cushion,
        )
        if rng.random() < 0.7:  # back cushion
            obj.box(
                a0 + 0.01, back_d, base_top + 0.1, a0 + seat_width - 0.01, back_d + 0.12, obj.height - 0.06, cushion
            )


def _build_bed(obj: _ObjectFrame) -> None:
    rng = obj.rng
    scale = obj.height / 0.6  # heights below are for a 0.6 m bed
    frame_color = obj.pick(WOODS, FABRICS[:4], CERAMICS[:1], DARKS)
    frame, sheet = obj.solid(frame_color), obj.solid(obj.pick(CERAMICS[:4], PAINTS["neutral"]))
    duvet_color = obj.pick(FABRICS, PAINTS["cool"], PAINTS["warm"])
    duvet = obj.solid(duvet_color)
    duvet_top = obj.atlas.add(_fabric(rng, duvet_color, rng.random() < 0.4))
    head_t = rng.uniform(0.04, 0.08)
    frame_top, mattress_top = 0.26 * scale, 0.44 * scale
    obj.box(0, head_t, 0, obj.width, obj.depth, frame_top, frame)
    obj.box(0.03, head_t, frame_top, obj.width - 0.03, obj.depth - 0.03, mattress_top, sheet)
    fold = rng.uniform(0.3, 0.42) * obj.depth
    obj.box(0, fold, 0.2 * scale, obj.width, obj.depth, mattress_top + 0.04 * scale, duvet, {"top": duvet_top})
    pillows = 2 if obj.width > 1.3 else 1
    pillow = obj.solid(obj.pick(CERAMICS[:4], FABRICS)) if rng.random() < 0.5 else obj.shade(duvet_color, 1.1)
    pillow_width = (obj.width - 0.12) / pillows
    for j in range(pillows):
        a0 = 0.06 + j * pillow_width
        obj.box(
            a0 + 0.02,
            head_t + 0.04,
            mattress_top,
            a0 + pillow_width - 0.02,
            head_t + 0.04 + rng.uniform(0.3, 0.38),
            obj.height - 0.02 * scale,
            pillow,
        )
    obj.box(0, 0, 0, obj.width, head_t, obj.height, frame)


def _build_chest_of_drawers(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(WOODS, CERAMICS[:3], PAINTS["warm"], PAINTS["deep"])
    handle = obj.pick(METALS, DARKS)
    legs = rng.uniform(0.04, 0.12)
    rows = int(np.clip(round((obj.height - legs) / rng.uniform(0.2, 0.28)), 3, 6))
    columns = 2 if obj.width > 1.0 and rng.random() < 0.6 else 1
    front = obj.atlas.add(
        _front_panel(rng, obj.width, obj.height - legs - 0.03, color, columns, rows, handle, "drawers")
    )
    obj.box(0, 0, legs, obj.width, obj.depth - 0.02, obj.height - 0.03, obj.solid(color), {"front": front})
    obj.box(0, 0, obj.height - 0.03, obj.width, obj.depth, obj.height, obj.shade(color, 0.88))
    _legs(obj, 0.02, 0.05, legs, obj.shade(color, 0.6))


def _build_plant(obj: _ObjectFrame) -> None:
    rng = obj.rng
    pot_color = obj.pick(POTS)
    pot_h = min(0.4, rng.uniform(0.25, 0.35) * obj.height + 0.05)
    radius = min(obj.width, obj.depth) / 2
    pot_radius = radius * rng.uniform(0.5, 0.75)
    pot = obj.solid(pot_color)
    obj.prism(obj.width / 2, obj.depth / 2, pot_radius, pot_radius, 0, pot_h, pot, top=obj.solid((70, 52, 38)))
    obj.prism(
        obj.width / 2,
        obj.depth / 2,
        pot_radius * 1.06,
        pot_radius * 1.06,
        pot_h - 0.03,
        pot_h,
        obj.shade(pot_color, 0.85),
    )
    green = obj.pick(FOLIAGE)
    shades = [obj.shade(green, f) for f in (0.8, 1.0, 1.15, 0.9)]
    leaf_h = obj.height - pot_h
    if leaf_h > 0.6:  # a tall plant: a stem and a crown of two or three clumps
        obj.box(
            obj.width / 2 - 0.015,
            obj.depth / 2 - 0.015,
            pot_h,
            obj.width / 2 + 0.015,
            obj.depth / 2 + 0.015,
            obj.height - 0.25 * leaf_h,
            obj.solid((96, 72, 48)),
        )
        clumps = int(rng.integers(2, 4))
        for j in range(clumps):
            rz = min(0.3, leaf_h / (clumps + 0.5))
            cz = obj.height - rz - j * 1.2 * rz
            shrink = 1.0 - 0.15 * j
            da, db = rng.uniform(-0.1, 0.1, 2) * radius
            obj.blob(
                obj.width / 2 + da,
                obj.depth / 2 + db,
                cz,
                radius * shrink - abs(da),
                radius * shrink - abs(db),
                rz,
                shades[0],
                shades,
            )
    else:
        rz = leaf_h / 2
        obj.blob(obj.width / 2, obj.depth / 2, pot_h + rz * 0.9, radius, radius, rz, shades[0], shades)


def _build_stool(obj: _ObjectFrame) -> None:
    rng = obj.rng
    frame = obj.solid(obj.pick(WOODS, METALS))
    seat_color = obj.pick(WOODS, FABRICS, PLASTICS)
    seat_t = rng.uniform(0.04, 0.07)
    round_seat = rng.random() < 0.7
    if round_seat:
        obj.prism(
            obj.width / 2,
            obj.depth / 2,
            obj.width / 2,
            obj.depth / 2,
            obj.height - seat_t,
            obj.height,
            obj.solid(seat_color),
            top=obj.shade(seat_color, 1.05),
            bottom=frame,
        )
    else:
        obj.box(0, 0, obj.height - seat_t, obj.width, obj.depth, obj.height, obj.solid(seat_color), skip=())
    leg = rng.uniform(0.025, 0.04)
    if rng.random() < 0.2:  # one post on a round foot
        obj.box(
            obj.width / 2 - 0.025,
            obj.depth / 2 - 0.025,
            0.02,
            obj.width / 2 + 0.025,
            obj.depth / 2 + 0.025,
            obj.height - seat_t,
            frame,
        )
        obj.prism(obj.width / 2, obj.depth / 2, 0.4 * obj.width, 0.4 * obj.depth, 0, 0.02, frame, top=frame)
    else:
        _legs(obj, 0.15 * obj.width if round_seat else 0.01, leg, obj.height - seat_t, frame)
        if obj.height > 0.6:  # a foot ring
            z = 0.3 * obj.height
            ring_inset = 0.15 * obj.width if round_seat else 0.01
            obj.box(ring_inset, ring_inset, z, obj.width - ring_inset, ring_inset + leg, z + 0.02, frame)
            obj.box(
                ring_inset,
                obj.depth - ring_inset - leg,
                z,
                obj.width - ring_inset,
                obj.depth - ring_inset,
                z + 0.02,
                frame,
            )


def _build_tv_monitor(obj: _ObjectFrame) -> None:
    bezel = obj.pick(DARKS, METALS[1:3])
    obj.box(
        0,
        0,
        0,
        obj.width,
        obj.depth,
        obj.height,
        obj.shade(bezel, 0.9),
        {"front": obj.atlas.add(_screen(obj.rng, obj.width, obj.height, bezel))},
        skip=("back",),
    )


def _build_fireplace(obj: _ObjectFrame) -> None:
    rng = obj.rng
    surround_color = obj.pick(STONES, CERAMICS[:2], WALL_EXTERIOR[:2], DARKS[2:3])
    if rng.random() < 0.35:
        surround = obj.atlas.add(_bricks(rng, 72, 60, surround_color, _pick(rng, STONES[:2])))
    else:
        surround = obj.atlas.add(_noise(rng, _fill(24, 24, surround_color), 0.05, scale=2))
    hearth = obj.solid(obj.pick(STONES))
    mantel = obj.solid(obj.pick(WOODS, STONES[:2]))
    soot = obj.solid((24, 22, 22))
    hearth_h, mantel_h = rng.uniform(0.05, 0.1), rng.uniform(0.05, 0.09)
    body_d = rng.uniform(0.6, 0.8) * obj.depth
    ow = rng.uniform(0.4, 0.6) * obj.width
    oh = rng.uniform(0.45, 0.65) * (obj.height - hearth_h - mantel_h)
    a0, a1 = (obj.width - ow) / 2, (obj.width + ow) / 2
    body_top = obj.height - mantel_h
    obj.box(0, 0, 0, obj.width, obj.depth, hearth_h, hearth)
    sides = {"front": surround, "left": surround, "right": surround}
    obj.box(0, 0, hearth_h, a0, body_d, body_top, surround, sides)
    obj.box(a1, 0, hearth_h, obj.width, body_d, body_top, surround, sides)
    obj.box(a0, 0, hearth_h + oh, a1, body_d, body_top, surround, {"front": surround}, skip=())
    obj.box(a0, 0, hearth_h, a1, 0.3 * obj.depth, hearth_h + oh, soot)
    if rng.random() < 0.5:  # logs
        logs = obj.solid(obj.pick(((96, 60, 36), (60, 40, 28))))
        obj.box(a0 + 0.1 * ow, 0.3 * obj.depth, hearth_h, a1 - 0.1 * ow, 0.3 * obj.depth + 0.12, hearth_h + 0.08, logs)
    obj.box(0, 0, body_top, obj.width, obj.depth, obj.height, mantel, skip=())


def _build_gym_equipment(obj: _ObjectFrame) -> None:
    rng = obj.rng
    frame, pad = obj.solid(obj.pick(DARKS, METALS[1:3])), obj.solid(obj.pick(DARKS, FABRICS[3:8], PLASTICS[2:4]))
    chrome, plate = obj.solid(obj.pick(METALS[:2])), obj.solid(obj.pick(DARKS, PLASTICS[2:4]))
    post = 0.05
    if obj.height > 1.1:  # a rack with a loaded bar over a bench
        for a in (0.08 * obj.width, 0.92 * obj.width - post):
            obj.box(a, 0.05, 0, a + post, 0.05 + post, obj.height, frame)
            obj.box(a - 0.05, 0.0, 0, a + post + 0.05, 0.3 * obj.depth, 0.04, frame)
        bar_z = 0.7 * obj.height
        obj.box(0, 0.08, bar_z, obj.width, 0.11, bar_z + 0.03, chrome)
        for a in (0.0, obj.width - 0.06):
            obj.box(a, 0.0, bar_z - 0.2, a + 0.06, 0.2, bar_z + 0.23, plate)
        obj.box(0.35 * obj.width, 0.3 * obj.depth, 0.35, 0.65 * obj.width, obj.depth, 0.45, pad, skip=())
        bench_legs = (
            (0.4 * obj.width, 0.35 * obj.depth),
            (0.55 * obj.width, 0.35 * obj.depth),
            (0.4 * obj.width, obj.depth - 0.1),
            (0.55 * obj.width, obj.depth - 0.1),
        )
        for a, b in bench_legs:
            obj.box(a, b, 0, a + 0.05, b + 0.05, 0.35, frame)
    else:  # a bench beside a low rack of dumbbells
        bench_w = min(0.45 * obj.width, 0.4)
        obj.box(
            0.05,
            0.1 * obj.depth,
            rng.uniform(0.38, 0.45),
            0.05 + bench_w,
            0.95 * obj.depth,
            min(obj.height, 0.5),
            pad,
            skip=(),
        )
        for b in (0.15 * obj.depth, 0.8 * obj.depth):
            obj.box(0.05 + bench_w / 2 - 0.03, b, 0, 0.05 + bench_w / 2 + 0.03, b + 0.06, 0.4, frame)
        a0 = 0.1 + bench_w
        obj.box(a0, 0.05, 0, obj.width, 0.4 * obj.depth, 0.04, frame)
        for shelf_z in (0.25, min(obj.height - 0.1, 0.45)):
            obj.box(a0, 0.05, shelf_z, obj.width, 0.4 * obj.depth, shelf_z + 0.02, frame)
            for k, a in enumerate(np.arange(a0 + 0.04, obj.width - 0.1, 0.14)):
                obj.box(a, 0.08, shelf_z + 0.02, a + 0.1, 0.08 + 0.08, shelf_z + 0.1, plate if k % 2 else chrome)
        for a in (a0, obj.width - 0.03):
            obj.box(a, 0.05, 0, a + 0.03, 0.4 * obj.depth, min(obj.height, 0.55), frame)


def _build_seating(obj: _ObjectFrame) -> None:
    rng = obj.rng
    if obj.width < 1.15 and obj.height > 0.6:  # an armchair
        _build_sofa_like_armchair(obj)
        return
    wood = obj.pick(WOODS, METALS[2:3])
    frame = obj.solid(wood)
    seat_z = min(obj.height, rng.uniform(0.42, 0.47))
    _legs(obj, 0.04, 0.05, seat_z - 0.05, frame)
    obj.box(0, 0, seat_z - 0.05, obj.width, obj.depth, seat_z, frame, skip=())
    if rng.random() < 0.5:
        pad = obj.pick(FABRICS)
        obj.box(0.02, 0.02, seat_z, obj.width - 0.02, obj.depth - 0.02, min(obj.height, seat_z + 0.06), obj.solid(pad))
    if obj.height > seat_z + 0.15:  # a backrest
        obj.box(0, 0, seat_z, obj.width, 0.05, obj.height, frame)


def _build_sofa_like_armchair(obj: _ObjectFrame) -> None:
    rng = obj.rng
    color = obj.pick(FABRICS)
    main, cushion = obj.solid(color), obj.shade(color, 1.1)
    arm = rng.uniform(0.08, 0.15)
    seat_z = min(0.45, obj.height * 0.55)
    _legs(obj, 0.03, 0.05, 0.08, obj.solid(obj.pick(WOODS[2:5], DARKS)))
    obj.box(0, 0, 0.08, obj.width, obj.depth, seat_z - 0.08, main)
    obj.box(arm, 0.12, seat_z - 0.08, obj.width - arm, obj.depth, seat_z, cushion)
    obj.box(0, 0, 0.08, obj.width, 0.12, obj.height, main)
    for a0 in (0.0, obj.width - arm):
        obj.box(a0, 0.12, 0.08, a0 + arm, obj.depth, min(obj.height, seat_z + 0.18), main)


def _build_clothes(obj: _ObjectFrame) -> None:
    rng = obj.rng
    metal = obj.solid(obj.pick(METALS))
    rail_z = obj.height - 0.04
    obj.box(0, 0.45 * obj.depth, rail_z, obj.width, 0.52 * obj.depth, rail_z + 0.025, metal, skip=())
    for a in (0.0, obj.width - 0.02):
        obj.box(a, 0, rail_z - 0.03, a + 0.02, obj.depth * 0.55, obj.height, metal)
    a = 0.04
    while a < obj.width - 0.06:
        thick = rng.uniform(0.03, 0.06)
        length = min(rail_z - 0.02, rng.uniform(0.5, 1.1))
        garment = obj.pick(FABRICS, PAINTS["neutral"], PAINTS["deep"])
        span = rng.uniform(0.75, 0.95) * obj.depth
        b0 = (obj.depth - span) / 2
        obj.box(a, b0, rail_z - length, a + thick, b0 + span, rail_z - 0.02, obj.solid(garment))
        a += thick + rng.uniform(0.0, 0.04)
