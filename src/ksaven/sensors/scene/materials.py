"""Materials by region: overlapping weights over the same kinds of floor and wall, and the floor and wall
textures drawn from them.

Materials come from distributions per region type that overlap (kitchens and bathrooms are often tiled,
bedrooms often carpeted or wooden, but not always), so no material marks one region alone.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.dimensions import WALL_HEIGHT
from ksaven.sensors.scene.palettes import CERAMICS, FABRICS, FOLIAGE, PAINTS, STONES, WALL_EXTERIOR, WOODS
from ksaven.sensors.scene.textures import (
    TEXELS_PER_METRE,
    _bricks,
    _fill,
    _jitter,
    _noise,
    _pick,
    _planks,
    _tiles,
)

_WET = ("bathroom", "toilet", "spa/sauna")
_SERVICE = ("kitchen", "laundryroom/mudroom", "utilityroom/toolroom")
_LIVING = ("living room", "familyroom/lounge", "lounge", "rec/game", "dining room")
_PASSAGE = ("hallway", "entryway/foyer/lobby", "stairs")
_OUTSIDE = ("outdoor", "porch/terrace/deck", "balcony")

_FLOORS_DEFAULT = {"wood": 0.35, "carpet": 0.25, "tile": 0.2, "plain": 0.2}
FLOORS = {
    "bathroom": {"tile": 0.65, "stone": 0.15, "plain": 0.12, "wood": 0.08},
    "toilet": {"tile": 0.55, "stone": 0.15, "plain": 0.15, "wood": 0.15},
    "spa/sauna": {"tile": 0.4, "wood": 0.4, "stone": 0.2},
    "kitchen": {"tile": 0.45, "stone": 0.15, "wood": 0.25, "plain": 0.15},
    "laundryroom/mudroom": {"tile": 0.4, "plain": 0.35, "stone": 0.15, "wood": 0.1},
    "utilityroom/toolroom": {"plain": 0.6, "tile": 0.25, "wood": 0.15},
    "bedroom": {"carpet": 0.4, "wood": 0.45, "plain": 0.1, "tile": 0.05},
    "closet": {"carpet": 0.4, "wood": 0.4, "plain": 0.15, "tile": 0.05},
    "living room": {"wood": 0.5, "carpet": 0.25, "tile": 0.12, "stone": 0.13},
    "familyroom/lounge": {"wood": 0.45, "carpet": 0.35, "tile": 0.1, "stone": 0.1},
    "lounge": {"wood": 0.45, "carpet": 0.35, "tile": 0.1, "stone": 0.1},
    "rec/game": {"wood": 0.4, "carpet": 0.4, "plain": 0.1, "tile": 0.1},
    "dining room": {"wood": 0.55, "tile": 0.2, "stone": 0.15, "carpet": 0.1},
    "office": {"carpet": 0.45, "wood": 0.4, "plain": 0.15},
    "meetingroom/conferenceroom": {"carpet": 0.5, "wood": 0.3, "plain": 0.2},
    "hallway": {"wood": 0.45, "tile": 0.3, "stone": 0.15, "carpet": 0.1},
    "entryway/foyer/lobby": {"wood": 0.35, "tile": 0.35, "stone": 0.25, "carpet": 0.05},
    "stairs": {"wood": 0.5, "carpet": 0.3, "stone": 0.1, "tile": 0.1},
    "workout/gym/exercise": {"plain": 0.5, "wood": 0.3, "carpet": 0.1, "tile": 0.1},
    "outdoor": {"grass": 0.5, "paving": 0.35, "decking": 0.15},
    "porch/terrace/deck": {"decking": 0.5, "paving": 0.35, "tile": 0.15},
    "balcony": {"decking": 0.4, "tile": 0.35, "paving": 0.25},
}
_WALLS_DEFAULT = {"paint": 0.6, "wallpaper": 0.15, "panel": 0.1, "concrete": 0.1, "brick": 0.05}
WALLS = {
    "bathroom": {"tile": 0.35, "wainscot": 0.35, "paint": 0.3},
    "toilet": {"wainscot": 0.35, "tile": 0.2, "paint": 0.35, "wallpaper": 0.1},
    "spa/sauna": {"panel": 0.45, "tile": 0.35, "paint": 0.2},
    "kitchen": {"wainscot": 0.3, "paint": 0.55, "tile": 0.15},
    "laundryroom/mudroom": {"paint": 0.6, "wainscot": 0.2, "tile": 0.1, "concrete": 0.1},
    "utilityroom/toolroom": {"paint": 0.55, "concrete": 0.25, "brick": 0.1, "wainscot": 0.1},
    "bedroom": {"paint": 0.6, "wallpaper": 0.3, "panel": 0.1},
    "closet": {"paint": 0.7, "wallpaper": 0.2, "panel": 0.1},
    "living room": {"paint": 0.6, "wallpaper": 0.2, "brick": 0.08, "panel": 0.12},
    "familyroom/lounge": {"paint": 0.6, "wallpaper": 0.2, "brick": 0.1, "panel": 0.1},
    "lounge": {"paint": 0.6, "wallpaper": 0.2, "brick": 0.1, "panel": 0.1},
    "rec/game": {"paint": 0.6, "wallpaper": 0.1, "brick": 0.15, "panel": 0.15},
    "dining room": {"paint": 0.5, "wallpaper": 0.25, "wainscot": 0.15, "panel": 0.1},
    "office": {"paint": 0.7, "panel": 0.2, "wallpaper": 0.1},
    "meetingroom/conferenceroom": {"paint": 0.75, "panel": 0.2, "concrete": 0.05},
    "hallway": {"paint": 0.65, "wainscot": 0.2, "wallpaper": 0.15},
    "entryway/foyer/lobby": {"paint": 0.6, "wainscot": 0.25, "wallpaper": 0.15},
    "stairs": {"paint": 0.7, "wainscot": 0.2, "wallpaper": 0.1},
    "outdoor": {"hedge": 0.3, "fence": 0.35, "brick": 0.2, "siding": 0.15},
    "porch/terrace/deck": {"siding": 0.4, "brick": 0.3, "paint": 0.2, "fence": 0.1},
    "balcony": {"paint": 0.35, "brick": 0.25, "siding": 0.2, "fence": 0.2},
}
_PAINT_DEFAULT = {"neutral": 0.4, "warm": 0.25, "cool": 0.25, "deep": 0.1}
PAINT_GROUPS = {
    **{r: {"neutral": 0.45, "cool": 0.4, "warm": 0.1, "deep": 0.05} for r in _WET},
    **{r: {"neutral": 0.45, "cool": 0.25, "warm": 0.25, "deep": 0.05} for r in _SERVICE},
    "bedroom": {"neutral": 0.3, "cool": 0.2, "warm": 0.35, "deep": 0.15},
    **{r: {"neutral": 0.35, "warm": 0.35, "cool": 0.15, "deep": 0.15} for r in _LIVING},
    "office": {"neutral": 0.5, "cool": 0.25, "warm": 0.1, "deep": 0.15},
    **{r: {"neutral": 0.55, "warm": 0.25, "cool": 0.15, "deep": 0.05} for r in _PASSAGE},
}
#: Probability that a room of the region has a ceiling (1 where not listed): yards are open to the sky.
CEILING_P = {"outdoor": 0.0, "balcony": 0.3, "porch/terrace/deck": 0.7}
#: Probability of a handrail along the walls.
HANDRAIL_P = {"stairs": 0.9, "hallway": 0.15, "entryway/foyer/lobby": 0.1, "balcony": 0.5, "porch/terrace/deck": 0.3}


def _choose(rng: np.random.Generator, weights: dict[str, float]) -> str:
    names = list(weights)
    w = np.asarray([weights[n] for n in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def _with_skirting(img: np.ndarray, color, texels=TEXELS_PER_METRE) -> np.ndarray:
    img[-max(2, int(0.08 * texels)) :] = color
    return img


def _floor_texture(rng: np.random.Generator, region: str) -> np.ndarray:
    """A 1 m x 1 m floor texture for a room of ``region``."""
    n = TEXELS_PER_METRE
    kind = _choose(rng, FLOORS.get(region, _FLOORS_DEFAULT))
    if kind in ("wood", "decking"):
        color = _pick(
            rng, WOODS if kind == "wood" else ((150, 120, 90), (130, 126, 118), (170, 130, 95), (110, 90, 70))
        )
        return _planks(rng, n, n, color, int(rng.choice([6, 10, 12, 15])), bool(rng.random() < 0.5))
    if kind in ("tile", "stone", "paving"):
        per_metre = {"tile": int(rng.choice([2, 3, 4, 5])), "stone": 2, "paving": int(rng.choice([2, 3]))}[kind]
        base = _pick(rng, STONES if kind != "tile" else STONES + CERAMICS + ((170, 96, 70), (180, 190, 196)))
        checker = kind == "tile" and rng.random() < 0.2
        second = _pick(rng, STONES) if checker else base
        grout = _jitter(rng, base, 0.05) * rng.choice([0.7, 1.15])
        img = _tiles(rng, n, n, per_metre, (base, second), np.clip(grout, 0, 255), checker)
        return _noise(rng, img, 0.06 if kind != "tile" else 0.02, scale=3)
    if kind == "carpet":
        img = _fill(n, n, _pick(rng, FABRICS + PAINTS["neutral"]))
        return _noise(rng, _noise(rng, img, 0.06), 0.04, scale=6)
    if kind == "grass":
        img = _fill(n, n, _pick(rng, FOLIAGE + ((96, 126, 60), (130, 140, 76))))
        return _noise(rng, _noise(rng, img, 0.14), 0.08, scale=5)
    plain = _pick(rng, STONES + PAINTS["neutral"] + ((60, 62, 66), (100, 90, 80)))  # vinyl, concrete, rubber
    return _noise(rng, _fill(n, n, plain), 0.05, scale=8)


def _wall_texture(rng: np.random.Generator, region: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 1 m wide, full-height wall texture; its plain colour (lintels); its trim colour (skirting, frames)."""
    n = TEXELS_PER_METRE
    h = int(round(WALL_HEIGHT * n))
    kind = _choose(rng, WALLS.get(region, _WALLS_DEFAULT))
    paint = _pick(rng, PAINTS[_choose(rng, PAINT_GROUPS.get(region, _PAINT_DEFAULT))])
    trim = _pick(rng, (PAINTS["neutral"][0], PAINTS["neutral"][1], *WOODS[:4], (80, 80, 84)))
    if kind == "paint":
        img = _noise(rng, _fill(h, n, paint), 0.015, scale=6)
    elif kind == "wallpaper":
        other = _jitter(rng, paint, 0.12) * rng.choice([0.82, 1.1])
        img = _fill(h, n, paint)
        stripe = int(rng.choice([5, 6, 10, 15]))
        if rng.random() < 0.6:
            for x in range(0, n, 2 * stripe):
                img[:, x : x + stripe] = np.clip(other, 0, 255)
        else:  # small motif
            step = int(rng.choice([10, 12, 15]))
            for y in range(step // 2, h, step):
                for x in range((y // step % 2) * step // 2, n, step):
                    img[y : y + 3, x : x + 3] = np.clip(other, 0, 255)
        img = _noise(rng, img, 0.015, scale=3)
    elif kind in ("tile", "wainscot"):
        tiles_color = _pick(rng, CERAMICS + PAINTS["cool"] + STONES[:2])
        grout = np.clip(_jitter(rng, tiles_color, 0.04) * 0.8, 0, 255)
        per_metre = int(rng.choice([3, 4, 5, 6]))
        tiled = _tiles(rng, h, n, per_metre, (tiles_color, tiles_color), grout, False)
        if kind == "tile":
            img = tiled
        else:
            img = _noise(rng, _fill(h, n, paint), 0.015, scale=6)
            band = int(rng.uniform(1.0, 1.4) * n)
            lower = (
                tiled[-band:]
                if region in _WET + _SERVICE or rng.random() < 0.3
                else _planks(
                    rng, band, n, _pick(rng, WOODS + PAINTS["neutral"]), int(rng.choice([10, 12, 15])), False, 0.8
                )
            )
            img[-band:] = lower
            img[-band - 2 : -band] = trim
    elif kind == "panel":
        img = _planks(rng, h, n, _pick(rng, WOODS), int(rng.choice([10, 12, 15, 20])), False, 0.8)
    elif kind == "brick":
        img = _bricks(rng, h, n, _pick(rng, WALL_EXTERIOR[:3] + ((196, 150, 110),)), _pick(rng, STONES[:2]))
    elif kind == "siding":
        img = _planks(rng, h, n, _pick(rng, WALL_EXTERIOR + PAINTS["cool"]), 8, True, 0.7)
    elif kind == "fence":
        img = _planks(rng, h, n, _pick(rng, WOODS[:6] + ((130, 126, 118),)), int(rng.choice([8, 10, 12])), False, 0.55)
    elif kind == "hedge":
        img = _noise(rng, _noise(rng, _fill(h, n, _pick(rng, FOLIAGE)), 0.2, scale=2), 0.12, scale=7)
    else:  # concrete
        img = _noise(rng, _noise(rng, _fill(h, n, _pick(rng, STONES[:3])), 0.04), 0.05, scale=10)
    if kind in ("paint", "wallpaper", "wainscot", "panel"):
        img = _with_skirting(img, trim)
    plain = img[int(0.1 * h) : int(0.25 * h)].reshape(-1, 3).mean(axis=0)
    return img, plain, trim
