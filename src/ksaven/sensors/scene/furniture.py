"""Builders of furniture and the like: one function per category, shaping its parts in the object's frame.

A bed is a frame, a mattress, a duvet, pillows and a headboard; a chair four legs, a seat and a back; ...
Colours and proportions vary per instance, drawn from the object's own generator.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.object_frame import _legs, _Part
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


def _build_chair(o: _Part) -> None:
    rng = o.rng
    frame_color = o.pick(WOODS, METALS[:3], PLASTICS[:2])
    frame = o.solid(frame_color)
    upholstered = rng.random() < 0.45
    seat_color = o.pick(FABRICS) if upholstered else frame_color
    seat = o.solid(seat_color)
    s = min(0.48, 0.55 * o.H) * rng.uniform(0.92, 1.0)
    t = rng.uniform(0.04, 0.07) if not upholstered else rng.uniform(0.07, 0.1)
    leg = rng.uniform(0.03, 0.05)
    _legs(o, 0.01, leg, s - t, frame)
    o.box(0, 0, s - t, o.W, o.D, s, seat)
    back_t = rng.uniform(0.03, 0.06)
    if upholstered or rng.random() < 0.4:  # solid back
        o.box(0.02, 0, s, o.W - 0.02, back_t, o.H, seat if upholstered else frame)
    else:  # posts and a top rail over slats
        for a in (0.01, o.W - 0.01 - leg):
            o.box(a, 0, s, a + leg, back_t, o.H, frame)
        o.box(0.01, 0, o.H - rng.uniform(0.08, 0.15), o.W - 0.01, back_t, o.H, frame)
        for k in range(int(rng.integers(2, 4))):
            a = o.W * (k + 1) / 4 if k < 3 else o.W / 2
            o.box(a - 0.015, 0.005, s, a + 0.015, back_t - 0.005, o.H, frame)


def _build_table(o: _Part) -> None:
    rng = o.rng
    style = rng.choice(["wood", "wood", "white", "glass", "dark"])
    top_color = {
        "wood": o.pick(WOODS),
        "white": o.pick(CERAMICS[:3]),
        "glass": _rgb((170, 196, 190)),
        "dark": o.pick(DARKS),
    }[style]
    leg_color = top_color if style in ("wood", "white") and rng.random() < 0.7 else o.pick(METALS, WOODS)
    top, legs = o.solid(top_color), o.solid(leg_color)
    t = rng.uniform(0.03, 0.05)
    o.box(0, 0, o.H - t, o.W, o.D, o.H, top, skip=())
    inset, size = rng.uniform(0.03, 0.1), rng.uniform(0.04, 0.08)
    if rng.random() < 0.2 and o.W < 1.2:  # pedestal
        o.prism(o.W / 2, o.D / 2, 0.07, 0.07, 0.03, o.H - t, legs)
        o.prism(o.W / 2, o.D / 2, 0.28 * o.W, 0.28 * o.D, 0, 0.03, legs, top=legs)
    else:
        _legs(o, inset, size, o.H - t, legs)
        if rng.random() < 0.6:  # apron under the top
            apron = o.shade(top_color, 0.85)
            o.box(inset, inset, o.H - t - 0.08, o.W - inset, o.D - inset, o.H - t, apron)


def _build_picture(o: _Part) -> None:
    frame = o.pick(WOODS, DARKS, METALS[:1], CERAMICS[:1])
    o.box(
        0, 0, 0, o.W, o.D, o.H, o.solid(frame), {"front": o.atlas.add(_canvas(o.rng, o.W, o.H, frame))}, skip=("back",)
    )


def _build_cabinet(o: _Part) -> None:
    rng = o.rng
    color = o.pick(WOODS, CERAMICS[:3], PAINTS["cool"], PAINTS["deep"])
    handle = o.pick(METALS)
    body = o.solid(color)
    plinth_h = rng.uniform(0.0, 0.1)
    doors = max(1, int(round(o.W / rng.uniform(0.4, 0.6))))
    rows = 2 if o.H > 1.5 and rng.random() < 0.6 else 1
    front = o.atlas.add(_front_panel(rng, o.W, o.H - plinth_h, color, doors, rows, handle, "doors"))
    top_t = 0.03 if rng.random() < 0.5 else 0.0
    o.box(0, 0, plinth_h, o.W, o.D - 0.015, o.H - top_t, body, {"front": front})
    if top_t:
        o.box(0, 0, o.H - top_t, o.W, o.D, o.H, o.shade(color, 0.9))
    if plinth_h > 0.02:
        o.box(0.03, 0.02, 0, o.W - 0.03, o.D - 0.06, plinth_h, o.shade(color, 0.45))


def _build_cushion(o: _Part) -> None:
    rng = o.rng
    color = o.pick(FABRICS, PLASTICS[2:6])
    side = o.solid(color)
    top = o.atlas.add(_fabric(rng, color, rng.random() < 0.35))
    o.box(0.05 * o.W, 0.05 * o.D, 0, 0.95 * o.W, 0.95 * o.D, o.H, side, {"top": top})
    o.box(0, 0, 0.2 * o.H, o.W, o.D, 0.75 * o.H, o.shade(color, 0.95))


def _build_sofa(o: _Part) -> None:
    rng = o.rng
    color = o.pick(FABRICS)
    main, cushion, dark = o.solid(color), o.shade(color, 1.08), o.solid(o.pick(DARKS, WOODS[2:5]))
    foot = rng.uniform(0.04, 0.12)
    base_top = rng.uniform(0.36, 0.42)
    arm = rng.uniform(0.1, 0.22)
    back_d = rng.uniform(0.16, 0.24)
    arm_h = min(o.H - 0.05, rng.uniform(0.55, 0.68))
    _legs(o, 0.04, 0.05, foot, dark)
    o.box(0, 0, foot, o.W, o.D, base_top, main)
    o.box(0, 0, foot, o.W, back_d, o.H, main)
    for a0 in (0.0, o.W - arm):
        o.box(a0, back_d, foot, a0 + arm, o.D, arm_h, main)
    seats = 3 if o.W - 2 * arm > 1.6 else 2
    width = (o.W - 2 * arm) / seats
    for k in range(seats):
        a0 = arm + k * width
        o.box(a0 + 0.005, back_d, base_top, a0 + width - 0.005, o.D - 0.02, base_top + rng.uniform(0.08, 0.12), cushion)
        if rng.random() < 0.7:  # back cushion
            o.box(a0 + 0.01, back_d, base_top + 0.1, a0 + width - 0.01, back_d + 0.12, o.H - 0.06, cushion)


def _build_bed(o: _Part) -> None:
    rng = o.rng
    k = o.H / 0.6  # heights below are for a 0.6 m bed
    frame_color = o.pick(WOODS, FABRICS[:4], CERAMICS[:1], DARKS)
    frame, sheet = o.solid(frame_color), o.solid(o.pick(CERAMICS[:4], PAINTS["neutral"]))
    duvet_color = o.pick(FABRICS, PAINTS["cool"], PAINTS["warm"])
    duvet = o.solid(duvet_color)
    duvet_top = o.atlas.add(_fabric(rng, duvet_color, rng.random() < 0.4))
    head_t = rng.uniform(0.04, 0.08)
    frame_top, mattress_top = 0.26 * k, 0.44 * k
    o.box(0, head_t, 0, o.W, o.D, frame_top, frame)
    o.box(0.03, head_t, frame_top, o.W - 0.03, o.D - 0.03, mattress_top, sheet)
    fold = rng.uniform(0.3, 0.42) * o.D
    o.box(0, fold, 0.2 * k, o.W, o.D, mattress_top + 0.04 * k, duvet, {"top": duvet_top})
    pillows = 2 if o.W > 1.3 else 1
    pillow = o.solid(o.pick(CERAMICS[:4], FABRICS)) if rng.random() < 0.5 else o.shade(duvet_color, 1.1)
    width = (o.W - 0.12) / pillows
    for j in range(pillows):
        a0 = 0.06 + j * width
        o.box(
            a0 + 0.02,
            head_t + 0.04,
            mattress_top,
            a0 + width - 0.02,
            head_t + 0.04 + rng.uniform(0.3, 0.38),
            o.H - 0.02 * k,
            pillow,
        )
    o.box(0, 0, 0, o.W, head_t, o.H, frame)


def _build_chest_of_drawers(o: _Part) -> None:
    rng = o.rng
    color = o.pick(WOODS, CERAMICS[:3], PAINTS["warm"], PAINTS["deep"])
    handle = o.pick(METALS, DARKS)
    legs = rng.uniform(0.04, 0.12)
    rows = int(np.clip(round((o.H - legs) / rng.uniform(0.2, 0.28)), 3, 6))
    columns = 2 if o.W > 1.0 and rng.random() < 0.6 else 1
    front = o.atlas.add(_front_panel(rng, o.W, o.H - legs - 0.03, color, columns, rows, handle, "drawers"))
    o.box(0, 0, legs, o.W, o.D - 0.02, o.H - 0.03, o.solid(color), {"front": front})
    o.box(0, 0, o.H - 0.03, o.W, o.D, o.H, o.shade(color, 0.88))
    _legs(o, 0.02, 0.05, legs, o.shade(color, 0.6))


def _build_plant(o: _Part) -> None:
    rng = o.rng
    pot_color = o.pick(POTS)
    pot_h = min(0.4, rng.uniform(0.25, 0.35) * o.H + 0.05)
    r = min(o.W, o.D) / 2
    pr = r * rng.uniform(0.5, 0.75)
    pot = o.solid(pot_color)
    o.prism(o.W / 2, o.D / 2, pr, pr, 0, pot_h, pot, top=o.solid((70, 52, 38)))
    o.prism(o.W / 2, o.D / 2, pr * 1.06, pr * 1.06, pot_h - 0.03, pot_h, o.shade(pot_color, 0.85))
    green = o.pick(FOLIAGE)
    shades = [o.shade(green, f) for f in (0.8, 1.0, 1.15, 0.9)]
    leaf_h = o.H - pot_h
    if leaf_h > 0.6:  # a tall plant: a stem and a crown of two or three clumps
        o.box(
            o.W / 2 - 0.015,
            o.D / 2 - 0.015,
            pot_h,
            o.W / 2 + 0.015,
            o.D / 2 + 0.015,
            o.H - 0.25 * leaf_h,
            o.solid((96, 72, 48)),
        )
        clumps = int(rng.integers(2, 4))
        for j in range(clumps):
            rz = min(0.3, leaf_h / (clumps + 0.5))
            cz = o.H - rz - j * 1.2 * rz
            shrink = 1.0 - 0.15 * j
            da, db = rng.uniform(-0.1, 0.1, 2) * r
            o.blob(o.W / 2 + da, o.D / 2 + db, cz, r * shrink - abs(da), r * shrink - abs(db), rz, shades[0], shades)
    else:
        rz = leaf_h / 2
        o.blob(o.W / 2, o.D / 2, pot_h + rz * 0.9, r, r, rz, shades[0], shades)


def _build_stool(o: _Part) -> None:
    rng = o.rng
    frame = o.solid(o.pick(WOODS, METALS))
    seat_color = o.pick(WOODS, FABRICS, PLASTICS)
    t = rng.uniform(0.04, 0.07)
    round_seat = rng.random() < 0.7
    if round_seat:
        o.prism(
            o.W / 2,
            o.D / 2,
            o.W / 2,
            o.D / 2,
            o.H - t,
            o.H,
            o.solid(seat_color),
            top=o.shade(seat_color, 1.05),
            bottom=frame,
        )
    else:
        o.box(0, 0, o.H - t, o.W, o.D, o.H, o.solid(seat_color), skip=())
    leg = rng.uniform(0.025, 0.04)
    if rng.random() < 0.2:  # one post on a round foot
        o.box(o.W / 2 - 0.025, o.D / 2 - 0.025, 0.02, o.W / 2 + 0.025, o.D / 2 + 0.025, o.H - t, frame)
        o.prism(o.W / 2, o.D / 2, 0.4 * o.W, 0.4 * o.D, 0, 0.02, frame, top=frame)
    else:
        _legs(o, 0.15 * o.W if round_seat else 0.01, leg, o.H - t, frame)
        if o.H > 0.6:  # a foot ring
            z = 0.3 * o.H
            i = 0.15 * o.W if round_seat else 0.01
            o.box(i, i, z, o.W - i, i + leg, z + 0.02, frame)
            o.box(i, o.D - i - leg, z, o.W - i, o.D - i, z + 0.02, frame)


def _build_tv_monitor(o: _Part) -> None:
    bezel = o.pick(DARKS, METALS[1:3])
    o.box(
        0,
        0,
        0,
        o.W,
        o.D,
        o.H,
        o.shade(bezel, 0.9),
        {"front": o.atlas.add(_screen(o.rng, o.W, o.H, bezel))},
        skip=("back",),
    )


def _build_fireplace(o: _Part) -> None:
    rng = o.rng
    surround_color = o.pick(STONES, CERAMICS[:2], WALL_EXTERIOR[:2], DARKS[2:3])
    if rng.random() < 0.35:
        surround = o.atlas.add(_bricks(rng, 72, 60, surround_color, _pick(rng, STONES[:2])))
    else:
        surround = o.atlas.add(_noise(rng, _fill(24, 24, surround_color), 0.05, scale=2))
    hearth = o.solid(o.pick(STONES))
    mantel = o.solid(o.pick(WOODS, STONES[:2]))
    soot = o.solid((24, 22, 22))
    hearth_h, mantel_h = rng.uniform(0.05, 0.1), rng.uniform(0.05, 0.09)
    body_d = rng.uniform(0.6, 0.8) * o.D
    ow = rng.uniform(0.4, 0.6) * o.W
    oh = rng.uniform(0.45, 0.65) * (o.H - hearth_h - mantel_h)
    a0, a1 = (o.W - ow) / 2, (o.W + ow) / 2
    body_top = o.H - mantel_h
    o.box(0, 0, 0, o.W, o.D, hearth_h, hearth)
    sides = {"front": surround, "left": surround, "right": surround}
    o.box(0, 0, hearth_h, a0, body_d, body_top, surround, sides)
    o.box(a1, 0, hearth_h, o.W, body_d, body_top, surround, sides)
    o.box(a0, 0, hearth_h + oh, a1, body_d, body_top, surround, {"front": surround}, skip=())
    o.box(a0, 0, hearth_h, a1, 0.3 * o.D, hearth_h + oh, soot)
    if rng.random() < 0.5:  # logs
        logs = o.solid(o.pick(((96, 60, 36), (60, 40, 28))))
        o.box(a0 + 0.1 * ow, 0.3 * o.D, hearth_h, a1 - 0.1 * ow, 0.3 * o.D + 0.12, hearth_h + 0.08, logs)
    o.box(0, 0, body_top, o.W, o.D, o.H, mantel, skip=())


def _build_gym_equipment(o: _Part) -> None:
    rng = o.rng
    frame, pad = o.solid(o.pick(DARKS, METALS[1:3])), o.solid(o.pick(DARKS, FABRICS[3:8], PLASTICS[2:4]))
    chrome, plate = o.solid(o.pick(METALS[:2])), o.solid(o.pick(DARKS, PLASTICS[2:4]))
    post = 0.05
    if o.H > 1.1:  # a rack with a loaded bar over a bench
        for a in (0.08 * o.W, 0.92 * o.W - post):
            o.box(a, 0.05, 0, a + post, 0.05 + post, o.H, frame)
            o.box(a - 0.05, 0.0, 0, a + post + 0.05, 0.3 * o.D, 0.04, frame)
        bar_z = 0.7 * o.H
        o.box(0, 0.08, bar_z, o.W, 0.11, bar_z + 0.03, chrome)
        for a in (0.0, o.W - 0.06):
            o.box(a, 0.0, bar_z - 0.2, a + 0.06, 0.2, bar_z + 0.23, plate)
        o.box(0.35 * o.W, 0.3 * o.D, 0.35, 0.65 * o.W, o.D, 0.45, pad, skip=())
        bench_legs = (
            (0.4 * o.W, 0.35 * o.D),
            (0.55 * o.W, 0.35 * o.D),
            (0.4 * o.W, o.D - 0.1),
            (0.55 * o.W, o.D - 0.1),
        )
        for a, b in bench_legs:
            o.box(a, b, 0, a + 0.05, b + 0.05, 0.35, frame)
    else:  # a bench beside a low rack of dumbbells
        bench_w = min(0.45 * o.W, 0.4)
        o.box(0.05, 0.1 * o.D, rng.uniform(0.38, 0.45), 0.05 + bench_w, 0.95 * o.D, min(o.H, 0.5), pad, skip=())
        for b in (0.15 * o.D, 0.8 * o.D):
            o.box(0.05 + bench_w / 2 - 0.03, b, 0, 0.05 + bench_w / 2 + 0.03, b + 0.06, 0.4, frame)
        a0 = 0.1 + bench_w
        o.box(a0, 0.05, 0, o.W, 0.4 * o.D, 0.04, frame)
        for shelf_z in (0.25, min(o.H - 0.1, 0.45)):
            o.box(a0, 0.05, shelf_z, o.W, 0.4 * o.D, shelf_z + 0.02, frame)
            for k, a in enumerate(np.arange(a0 + 0.04, o.W - 0.1, 0.14)):
                o.box(a, 0.08, shelf_z + 0.02, a + 0.1, 0.08 + 0.08, shelf_z + 0.1, plate if k % 2 else chrome)
        for a in (a0, o.W - 0.03):
            o.box(a, 0.05, 0, a + 0.03, 0.4 * o.D, min(o.H, 0.55), frame)


def _build_seating(o: _Part) -> None:
    rng = o.rng
    if o.W < 1.15 and o.H > 0.6:  # an armchair
        _build_sofa_like_armchair(o)
        return
    wood = o.pick(WOODS, METALS[2:3])
    frame = o.solid(wood)
    seat_z = min(o.H, rng.uniform(0.42, 0.47))
    _legs(o, 0.04, 0.05, seat_z - 0.05, frame)
    o.box(0, 0, seat_z - 0.05, o.W, o.D, seat_z, frame, skip=())
    if rng.random() < 0.5:
        pad = o.pick(FABRICS)
        o.box(0.02, 0.02, seat_z, o.W - 0.02, o.D - 0.02, min(o.H, seat_z + 0.06), o.solid(pad))
    if o.H > seat_z + 0.15:  # a backrest
        o.box(0, 0, seat_z, o.W, 0.05, o.H, frame)


def _build_sofa_like_armchair(o: _Part) -> None:
    rng = o.rng
    color = o.pick(FABRICS)
    main, cushion = o.solid(color), o.shade(color, 1.1)
    arm = rng.uniform(0.08, 0.15)
    seat_z = min(0.45, o.H * 0.55)
    _legs(o, 0.03, 0.05, 0.08, o.solid(o.pick(WOODS[2:5], DARKS)))
    o.box(0, 0, 0.08, o.W, o.D, seat_z - 0.08, main)
    o.box(arm, 0.12, seat_z - 0.08, o.W - arm, o.D, seat_z, cushion)
    o.box(0, 0, 0.08, o.W, 0.12, o.H, main)
    for a0 in (0.0, o.W - arm):
        o.box(a0, 0.12, 0.08, a0 + arm, o.D, min(o.H, seat_z + 0.18), main)


def _build_clothes(o: _Part) -> None:
    rng = o.rng
    metal = o.solid(o.pick(METALS))
    rail_z = o.H - 0.04
    o.box(0, 0.45 * o.D, rail_z, o.W, 0.52 * o.D, rail_z + 0.025, metal, skip=())
    for a in (0.0, o.W - 0.02):
        o.box(a, 0, rail_z - 0.03, a + 0.02, o.D * 0.55, o.H, metal)
    a = 0.04
    while a < o.W - 0.06:
        thick = rng.uniform(0.03, 0.06)
        length = min(rail_z - 0.02, rng.uniform(0.5, 1.1))
        garment = o.pick(FABRICS, PAINTS["neutral"], PAINTS["deep"])
        width = rng.uniform(0.75, 0.95) * o.D
        b0 = (o.D - width) / 2
        o.box(a, b0, rail_z - length, a + thick, b0 + width, rail_z - 0.02, o.solid(garment))
        a += thick + rng.uniform(0.0, 0.04)
