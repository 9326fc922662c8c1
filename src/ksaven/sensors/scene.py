"""A house as a pybullet scene, and the agent's views of it: RGB, depth and per-pixel labels.

:class:`HouseScene` turns a :class:`~ksaven.world.house.HouseWorld` into geometry for pybullet's
TinyRenderer (a CPU rasteriser; DIRECT mode, no window, no GPU), one physics client per scene:

* every room is one body: its floor, ceiling and walls (2.5 m high). A room's walls are thin slabs just
  inside the room, so a wall between two rooms is two slabs back to back and each side shows, and is
  labelled with, the room it faces. Doors (``house.doors``) are gaps in both slabs under a lintel, with
  a frame round single doors.
* every object is one body: a compound of boxes, prisms and blobs shaped like its category (a bed is a
  frame, a mattress, a duvet, pillows and a headboard; a chair four legs, a seat and a back; ...) that
  fills its box. Colours and proportions vary per instance.
* materials come from distributions per region type that overlap (kitchens and bathrooms are often
  tiled, bedrooms often carpeted or wooden, but not always); no colour or texture belongs to one
  category or region alone, so a viewer tells rooms and objects apart by shape and context.

All colours, patterns and proportions are drawn from generators seeded by the house's seed and the
room's or object's index, so a house always renders the same. Textures are one procedural atlas per
house, written to a temporary file only while pybullet loads it.

The camera is :mod:`ksaven.world.camera`'s: at a node's centre, :data:`~ksaven.world.camera.CAMERA_HEIGHT`
above the floor, looking level along the heading, square, 90 degrees both ways. Depth is the planar
distance along the view axis, clipped at :data:`~ksaven.world.camera.DEPTH_MAX` and divided by it (as
habitat's ``NORMALIZE_DEPTH``). Label maps come from pybullet's segmentation mask through a body table.

Each view draws only the rooms a level sight line from the eye can reach through doors (and their
objects): the others are hidden, which keeps a large house's views as fast as a small one's.

Left out: transparency (glass is frosted, opaque), shadows, lamps (one fixed directional light plus
ambient), wall thickness (objects stand flush with room boundaries, so walls are 2 cm), stairs' steps
(the world is one floor; a stairwell shows a handrail), doors' leaves (openings are always open), and
anything outside the house (pixels that see nothing get a fixed sky gradient and no labels).

Examples:
    >>> from ksaven.world.house import generate_house
    >>> from ksaven.sensors.scene import HouseScene
    >>> with HouseScene(generate_house(3, "tiny")) as scene:
    ...     view = scene.render(0, 1)
    >>> view.rgb.shape, view.depth.dtype.name, view.regions.shape
    ((3, 128, 128), 'float32', (128, 128))
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import zlib

import numpy as np
import pybullet as p

from ksaven import keys, ontology
from ksaven.world import camera
from ksaven.world.furnishing import SHAPES
from ksaven.world.house import HouseWorld
from ksaven.world.navigation import HEADING_ANGLES, NUM_HEADINGS, open_boundaries

#: Bump whenever a change alters any rendered pixel or label; view caches key on it.
RENDERER_VERSION = 1

WALL_HEIGHT = 2.5  # metres, floor to ceiling
WALL_THICKNESS = 0.01  # metres: each room's slab; two back to back make a 2 cm wall
LINTEL_HEIGHT = 2.05  # metres: top of a door opening
FRAME_WIDTH, FRAME_DEPTH = 0.07, 0.015  # metres: the door frame round single doors
FAR = camera.DEPTH_MAX + 2.0  # metres: the far plane lies beyond the depth clip, so clipping is ours
#: One fixed light: direction towards it, and TinyRenderer's ambient / diffuse / specular coefficients.
LIGHT_DIRECTION = (0.45, 0.7, 1.0)
LIGHT_AMBIENT, LIGHT_DIFFUSE, LIGHT_SPECULAR = 0.64, 0.36, 0.02
SKY_TOP, SKY_HORIZON = (118, 160, 214), (205, 222, 236)  # colour of pixels that see nothing
TEXELS_PER_METRE = 60  # floor and wall textures; divisible by the tile counts below
_ATLAS_WIDTH = 1024
_SOLID = 4  # texels of a one-colour swatch
_RAYS_PER_VIEW = 512  # level sight lines cast to find the rooms a view may see (4 per pixel column)

# --------------------------------------------------------------------------------------------------
# Palettes (RGB, 0-255). Shared between categories and regions on purpose: see the module docstring.
# --------------------------------------------------------------------------------------------------

WOODS = (
    (196, 160, 110),
    (214, 180, 135),
    (110, 75, 50),
    (150, 88, 55),
    (72, 52, 38),
    (222, 192, 142),
    (160, 150, 138),
    (226, 214, 196),
    (128, 96, 64),
)
FABRICS = (
    (130, 130, 136),
    (72, 74, 80),
    (200, 186, 160),
    (52, 62, 102),
    (42, 110, 116),
    (200, 160, 52),
    (170, 82, 52),
    (120, 120, 62),
    (122, 42, 52),
    (226, 216, 196),
    (72, 112, 170),
    (82, 132, 92),
    (210, 152, 162),
    (122, 78, 48),
    (44, 42, 42),
    (160, 130, 175),
    (235, 235, 232),
)
CERAMICS = ((246, 246, 243), (236, 233, 226), (212, 214, 216), (230, 222, 206), (214, 226, 236), (60, 60, 62))
METALS = ((200, 205, 210), (160, 165, 170), (44, 44, 46), (190, 160, 92), (92, 94, 98))
DARKS = ((22, 22, 24), (36, 36, 40), (54, 55, 60), (30, 32, 40))
PLASTICS = (
    (236, 236, 232),
    (44, 44, 46),
    (200, 70, 60),
    (60, 110, 170),
    (240, 200, 60),
    (120, 160, 90),
    (150, 150, 155),
)
FOLIAGE = ((60, 110, 50), (82, 132, 62), (42, 92, 46), (102, 142, 72), (52, 102, 72), (122, 150, 82))
POTS = ((182, 96, 62), (236, 236, 230), (122, 122, 122), (46, 46, 46), (62, 92, 132), (182, 152, 102))
STONES = ((232, 230, 224), (200, 196, 188), (120, 118, 116), (60, 60, 62), (214, 200, 176), (176, 150, 120))
PAINTS = {
    "neutral": ((240, 238, 232), (242, 234, 218), (214, 214, 210), (226, 220, 208), (200, 196, 188)),
    "cool": ((204, 218, 228), (206, 222, 204), (180, 196, 176), (196, 204, 214), (178, 200, 206)),
    "warm": ((238, 226, 194), (240, 230, 184), (232, 208, 200), (224, 196, 160), (196, 128, 96)),
    "deep": ((122, 142, 162), (82, 108, 88), (92, 94, 98), (70, 80, 110), (130, 76, 72)),
}
WALL_EXTERIOR = ((176, 98, 72), (150, 84, 66), (206, 200, 190), (232, 228, 218), (160, 168, 172), (104, 132, 86))

# --------------------------------------------------------------------------------------------------
# Materials by region: overlapping weights over the same kinds
# --------------------------------------------------------------------------------------------------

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


@dataclasses.dataclass(frozen=True)
class View:
    """One rendered view.

    Args:
        rgb: uint8 [3, 128, 128], channels first.
        depth: float32 [1, 128, 128] in [0, 1]: planar depth in metres over ``DEPTH_MAX``, clipped.
        objects: int16 [128, 128], the object category (``ontology.OBJECTS`` index) per pixel, -1 none.
        regions: int16 [128, 128], the region (``ontology.REGIONS`` index) of the room the seen surface or
            object belongs to, -1 where nothing is seen.
        instances: int16 [128, 128], the object's index in ``house.objects``, -1 none.

    Examples:
        >>> import numpy as np
        >>> n = camera.RESOLUTION
        >>> view = View(np.zeros((3, n, n), np.uint8), np.ones((1, n, n), np.float32),
        ...             *(np.full((n, n), -1, np.int16) for _ in range(3)))
        >>> int(view.instances.max())
        -1
    """

    rgb: np.ndarray
    depth: np.ndarray
    objects: np.ndarray
    regions: np.ndarray
    instances: np.ndarray


# --------------------------------------------------------------------------------------------------
# Textures
# --------------------------------------------------------------------------------------------------


def _rgb(color) -> np.ndarray:
    return np.asarray(color, dtype=np.float64)


def _jitter(rng: np.random.Generator, color, amount: float = 0.08) -> np.ndarray:
    """A colour near ``color``: brightness moved by up to ``amount``, each channel a little (hue stays)."""
    c = _rgb(color) * rng.uniform(1 - amount, 1 + amount) + rng.normal(0, 255 * amount / 8, 3)
    return np.clip(c, 0, 255)


def _pick(rng: np.random.Generator, palette) -> np.ndarray:
    return _jitter(rng, palette[int(rng.integers(len(palette)))])


def _choose(rng: np.random.Generator, weights: dict[str, float]) -> str:
    names = list(weights)
    w = np.asarray([weights[n] for n in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def _fill(h: int, w: int, color) -> np.ndarray:
    return np.broadcast_to(_rgb(color), (h, w, 3)).copy()


def _noise(rng: np.random.Generator, img: np.ndarray, amount: float, scale: int = 1) -> np.ndarray:
    """Multiply by speckle noise (blocky by ``scale`` texels)."""
    h, w = img.shape[:2]
    n = rng.normal(1.0, amount, ((h + scale - 1) // scale, (w + scale - 1) // scale))
    n = np.repeat(np.repeat(n, scale, 0), scale, 1)[:h, :w]
    return img * n[..., None]


def _grid_lines(img: np.ndarray, rows: int, cols: int, color) -> np.ndarray:
    """Draw grout/seam lines dividing ``img`` into ``rows`` x ``cols`` cells (one texel wide)."""
    h, w = img.shape[:2]
    for r in range(rows):
        img[int(r * h / rows)] = color
    for c in range(cols):
        img[:, int(c * w / cols)] = color
    return img


def _tiles(rng, h: int, w: int, per_metre: int, colors, grout, checker: bool, texels=TEXELS_PER_METRE) -> np.ndarray:
    """Square tiles, ``per_metre`` along each metre, with grout and slight per-tile variation."""
    rows, cols = max(1, round(h / texels * per_metre)), per_metre * max(1, w // texels)
    size_r, size_c = h / rows, w / cols
    img = np.empty((h, w, 3))
    for r in range(rows):
        for c in range(cols):
            base = colors[(r + c) % 2] if checker else colors[0]
            img[int(r * size_r) : int((r + 1) * size_r), int(c * size_c) : int((c + 1) * size_c)] = _jitter(
                rng, base, 0.03
            )
    return _grid_lines(_noise(rng, img, 0.02), rows, cols, grout)


def _planks(rng, h: int, w: int, color, board_px: int, along_rows: bool, seam=0.72) -> np.ndarray:
    """Boards ``board_px`` texels wide with staggered ends and wood-grain streaks."""
    img = np.empty((h, w, 3))
    length = w if along_rows else h
    across = h if along_rows else w
    for k in range(0, across, board_px):
        tone = _jitter(rng, color, 0.07)
        cut = int(rng.integers(length))
        strip = np.broadcast_to(tone, (min(board_px, across - k), length, 3)).copy()
        strip *= rng.normal(1.0, 0.035, (1, length, 1)) * rng.normal(1.0, 0.03, (strip.shape[0], 1, 1))
        strip[0] *= seam
        strip[:, cut] *= seam
        if along_rows:
            img[k : k + strip.shape[0]] = strip
        else:
            img[:, k : k + strip.shape[0]] = strip.transpose(1, 0, 2)
    return img


def _bricks(rng, h: int, w: int, color, mortar) -> np.ndarray:
    img = np.empty((h, w, 3))
    brick_h, brick_w = max(3, h // 36), max(6, w // 4)
    for r, y in enumerate(range(0, h, brick_h)):
        shift = (r % 2) * brick_w // 2
        for x in range(-shift, w, brick_w):
            img[y : y + brick_h, max(x, 0) : x + brick_w] = _jitter(rng, color, 0.08)
            img[y : y + brick_h, max(x, 0)] = mortar
        img[y] = mortar
    return img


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


def _front_panel(rng, w_m: float, h_m: float, color, columns: int, rows: int, handle, kind: str) -> np.ndarray:
    """A furniture front, ``columns`` wide: ``rows`` of doors (``kind`` doors), of drawers (drawers), or a
    row of shallow drawers over doors (counter); with seams and handles."""
    n = 48
    w, h = max(8, int(w_m * n)), max(8, int(h_m * n))
    img = _noise(rng, _fill(h, w, color), 0.02, scale=2)
    seam = np.clip(_rgb(color) * 0.55, 0, 255)
    if kind == "counter":
        row_edges = np.array([0, max(3, int(0.2 * h)), h])
    else:
        row_edges = np.linspace(0, h, rows + 1).astype(int)
    col_edges = np.linspace(0, w, columns + 1).astype(int)
    for r in range(len(row_edges) - 1):
        y0, y1 = row_edges[r], row_edges[r + 1]
        img[max(y0 - 1, 0) : y0 + 1] = seam
        drawer = kind == "drawers" or (kind == "counter" and r == 0)
        for c in range(columns):
            x0, x1 = col_edges[c], col_edges[c + 1]
            img[y0:y1, max(x0 - 1, 0) : x0 + 1] = seam
            if drawer:  # a bar handle centred near the drawer's top
                hy = y0 + max(2, (y1 - y0) // 3)
                half = max(2, min(6, (x1 - x0) // 4))
                img[hy : hy + 2, (x0 + x1) // 2 - half : (x0 + x1) // 2 + half] = handle
            else:  # a door: a vertical handle by the edge it opens at
                hx = x1 - 5 if c % 2 == 0 else x0 + 3
                mid = y0 + (y1 - y0) // (3 if h_m > 1.2 and r == 0 and rows == 1 else 2)
                img[mid - 5 : mid + 5, max(hx, 0) : hx + 2] = handle
    img[-1:] = seam
    img[:, -1:] = seam
    return img


def _canvas(rng, w_m: float, h_m: float, frame) -> np.ndarray:
    """A framed picture: frame, a light mat sometimes, and an abstract painting or a landscape."""
    n = 64
    w, h = max(10, int(w_m * n)), max(10, int(h_m * n))
    img = _fill(h, w, frame)
    border = max(2, int(min(w, h) * rng.uniform(0.06, 0.12)))
    inner = img[border:-border, border:-border]
    ih, iw = inner.shape[:2]
    if rng.random() < 0.4:  # landscape: sky, distance, ground
        horizon = int(ih * rng.uniform(0.35, 0.65))
        inner[:horizon] = _pick(rng, ((140, 180, 220), (230, 190, 150), (200, 210, 220)))
        inner[horizon:] = _pick(rng, FOLIAGE + ((190, 170, 120), (90, 120, 150)))
        inner[horizon - 2 : horizon + 1] = _pick(rng, ((90, 100, 120), (70, 90, 60)))
    else:  # abstract: a field and a few blocks of colour
        inner[:] = _pick(rng, PAINTS["neutral"] + PAINTS["warm"] + DARKS)
        for _ in range(int(rng.integers(2, 6))):
            y0, x0 = int(rng.integers(ih)), int(rng.integers(iw))
            inner[y0 : y0 + int(rng.integers(2, ih // 2 + 3)), x0 : x0 + int(rng.integers(2, iw // 2 + 3))] = _pick(
                rng, FABRICS + PLASTICS
            )
    img[border:-border, border:-border] = _noise(rng, inner, 0.04)
    return img


def _screen(rng, w_m: float, h_m: float, bezel) -> np.ndarray:
    """A switched-off screen: a dark glass gradient inside a thin bezel, sometimes a dim picture."""
    n = 64
    w, h = max(10, int(w_m * n)), max(8, int(h_m * n))
    img = _fill(h, w, bezel)
    b = max(1, int(min(w, h) * 0.05))
    glass = _rgb(_pick(rng, ((16, 18, 24), (24, 26, 30), (12, 14, 20))))
    ys, xs = np.mgrid[0 : h - 2 * b, 0 : w - 2 * b]
    sheen = 1.0 + 1.4 * np.clip(1 - np.abs((xs / max(w, 1) + ys / max(h, 1)) - 0.7) * 4, 0, 1)
    inner = glass * sheen[..., None]
    if rng.random() < 0.25:  # on, dimly: soft blocks of colour
        inner = (
            inner * 0.5 + _canvas(rng, w_m, h_m, (20, 20, 20))[b:-b, b:-b][: inner.shape[0], : inner.shape[1]] * 0.35
        )
    img[b:-b, b:-b] = inner
    return img


def _fabric(rng, color, pattern: bool) -> np.ndarray:
    img = _noise(rng, _fill(24, 24, color), 0.04)
    if pattern:
        other = _pick(rng, FABRICS + PAINTS["neutral"])
        step = int(rng.choice([4, 6, 8]))
        if rng.random() < 0.5:
            img[:, ::step] = other
            img[:, 1::step] = other
        else:
            img[(np.add.outer(np.arange(24) // step, np.arange(24) // step) % 2).astype(bool)] = other
    return img


def _write_tga(path: str, image: np.ndarray) -> None:
    """Write uint8 [H, W, 3] as an uncompressed, top-left-origin TGA (what stb_image reads without help)."""
    h, w = image.shape[:2]
    header = bytes([0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, w & 255, w >> 8, h & 255, h >> 8, 24, 0x20])
    with open(path, "wb") as f:
        f.write(header + np.ascontiguousarray(image[:, :, ::-1]).tobytes())


class _Atlas:
    """Swatch images packed into one texture; meshes name swatches and local uv, resolved at the end."""

    def __init__(self):
        self.images: list[np.ndarray] = []

    def add(self, image: np.ndarray) -> int:
        self.images.append(np.clip(np.asarray(image), 0, 255).astype(np.uint8))
        return len(self.images) - 1

    def solid(self, color) -> int:
        return self.add(_fill(_SOLID, _SOLID, color))

    def pack(self) -> tuple[np.ndarray, np.ndarray]:
        """The atlas uint8 [H, W, 3] and each swatch's texel rectangle int [S, 4] ``(x, y, w, h)``."""
        order = sorted(range(len(self.images)), key=lambda i: -self.images[i].shape[0])
        rects = np.zeros((len(self.images), 4), dtype=np.int64)
        x = y = shelf = 0
        for i in order:
            h, w = self.images[i].shape[:2]
            if w > _ATLAS_WIDTH:
                raise ValueError(f"a swatch {w} texels wide does not fit the {_ATLAS_WIDTH}-texel atlas")
            if x + w > _ATLAS_WIDTH:
                x, y, shelf = 0, y + shelf, 0
            rects[i] = (x, y, w, h)
            x, shelf = x + w, max(shelf, h)
        atlas = np.zeros((max(y + shelf, 1), _ATLAS_WIDTH, 3), dtype=np.uint8)
        for i, (x0, y0, w, h) in enumerate(rects):
            atlas[y0 : y0 + h, x0 : x0 + w] = self.images[i]
        return atlas, rects


# --------------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------------

_AXES = np.eye(3)
_UP = np.array([0.0, 0.0, 1.0])
_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
_FACE_NORMALS = {
    "+x": (1, 0, 0),
    "-x": (-1, 0, 0),
    "+y": (0, 1, 0),
    "-y": (0, -1, 0),
    "+z": (0, 0, 1),
    "-z": (0, 0, -1),
}
_UNIT_UV = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


class _Mesh:
    """Flat-shaded polygons (counter-clockwise seen from outside: TinyRenderer culls back faces)."""

    def __init__(self):
        self.points: list[np.ndarray] = []
        self.normals: list[np.ndarray] = []
        self.uvs: list[np.ndarray] = []
        self.swatches: list[int] = []

    def polygon(self, points, swatch: int, uv=None, normal=None) -> None:
        points = np.asarray(points, dtype=np.float64)
        if normal is None:
            if len(points) == 4:
                normal = np.cross(points[2] - points[0], points[3] - points[1])
            else:
                normal = np.cross(points[1] - points[0], points[2] - points[0])
        normal = np.asarray(normal, dtype=np.float64)
        length = np.linalg.norm(normal)
        if length < 1e-12:
            return
        self.points.append(points)
        self.normals.append(normal / length)
        self.uvs.append(np.full((len(points), 2), 0.5) if uv is None else np.asarray(uv, dtype=np.float64))
        self.swatches.append(swatch)

    def quad(self, center, right, up, swatch: int, textured: bool = False, shading=None) -> None:
        """A rectangle ``center +- right +- up`` (half-vectors), facing ``right x up``; ``shading`` is the
        normal lighting uses, when it should differ from the facing."""
        c, r, u = (np.asarray(v, dtype=np.float64) for v in (center, right, up))
        corners = np.stack([c - r - u, c + r - u, c + r + u, c - r + u])
        self.polygon(corners, swatch, _UNIT_UV if textured else None, np.cross(r, u) if shading is None else shading)

    def box(self, lo, hi, paint: dict[str, int], textured: frozenset = frozenset()) -> None:
        """An axis-aligned box; ``paint`` maps face names (``_FACES``) to swatches, missing faces are left out."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        if np.any(hi - lo <= 1e-6):
            return
        center, half = (lo + hi) / 2, (hi - lo) / 2
        for face, swatch in paint.items():
            n = np.asarray(_FACE_NORMALS[face], dtype=np.float64)
            k = int(np.argmax(np.abs(n)))
            c = center + n * half[k]
            if k == 2:
                right, up = _AXES[0] * half[0], _AXES[1] * half[1] * n[2]
            else:
                right_dir = np.cross(_UP, n)
                right, up = right_dir * half[int(np.argmax(np.abs(right_dir)))], _UP * half[2]
            self.quad(c, right, up, swatch, face in textured)

    def prism(
        self,
        center,
        radii,
        z0: float,
        z1: float,
        side: int,
        top: int | None = None,
        bottom: int | None = None,
        sides: int = 8,
    ) -> None:
        """An upright prism with an elliptic (``sides``-gon) section; flat sides face the axes."""
        angles = 2 * np.pi * (np.arange(sides) + 0.5) / sides
        ring = np.stack([center[0] + radii[0] * np.cos(angles), center[1] + radii[1] * np.sin(angles)], axis=1)
        for k in range(sides):
            a, b = ring[k], ring[(k + 1) % sides]
            self.polygon([[*a, z0], [*b, z0], [*b, z1], [*a, z1]], side)
        if top is not None:
            self.polygon(np.column_stack([ring, np.full(sides, z1)]), top, normal=(0, 0, 1))
        if bottom is not None:
            self.polygon(np.column_stack([ring, np.full(sides, z0)])[::-1], bottom, normal=(0, 0, -1))

    def blob(self, center, radii, swatch: int, segments: int = 8, rings: int = 5, shades=None) -> None:
        """A faceted ellipsoid (latitude-longitude), e.g. foliage; ``shades`` alternates swatches by facet."""
        phi = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)
        theta = 2 * np.pi * np.arange(segments + 1) / segments
        pts = np.stack(
            [
                center[0] + radii[0] * np.cos(phi)[:, None] * np.cos(theta)[None],
                center[1] + radii[1] * np.cos(phi)[:, None] * np.sin(theta)[None],
                center[2] + radii[2] * np.sin(phi)[:, None] + 0 * theta[None],
            ],
            axis=-1,
        )
        for i in range(rings):
            for j in range(segments):
                quad = [pts[i, j], pts[i, j + 1], pts[i + 1, j + 1], pts[i + 1, j]]
                s = swatch if shades is None else shades[(i * 3 + j) % len(shades)]
                self.polygon(quad, s, normal=np.cross(quad[2] - quad[0], quad[3] - quad[1]))

    def arrays(self, rects: np.ndarray, atlas_shape) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Vertices [V, 3], normals [V, 3], atlas uvs [V, 2], triangle indices [T * 3] (fans)."""
        counts = np.array([len(q) for q in self.points])
        verts = np.concatenate(self.points)
        normals = np.repeat(np.stack(self.normals), counts, axis=0)
        local = np.concatenate(self.uvs)
        rect = rects[np.repeat(np.asarray(self.swatches), counts)].astype(np.float64)
        height, width = atlas_shape[:2]
        u = (rect[:, 0] + 0.5 + local[:, 0] * (rect[:, 2] - 1)) / width
        v = 1.0 - (rect[:, 1] + 0.5 + (1.0 - local[:, 1]) * (rect[:, 3] - 1)) / height
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        tris = [
            np.stack([np.full(c - 2, s), s + np.arange(1, c - 1), s + np.arange(2, c)], axis=1)
            for s, c in zip(starts, counts, strict=True)
        ]
        return verts, normals, np.stack([u, v], axis=1), np.concatenate(tris).ravel()


# --------------------------------------------------------------------------------------------------
# Objects: a local frame (a across, b from back to front, z up) and one builder per category
# --------------------------------------------------------------------------------------------------

_FRONTS = {"-x": (1, 0), "+x": (-1, 0), "-y": (0, 1), "+y": (0, -1)}  # back side -> front direction


class _Part:
    """Builds one object in its local frame: ``a`` in [0, W] across, ``b`` in [0, D] from its back (the
    wall it stands against, or away from what it faces) to its front, ``z`` in [0, H] up from its base."""

    def __init__(self, mesh: _Mesh, atlas: _Atlas, box, back: str, rng: np.random.Generator, touching=()):
        self.mesh, self.atlas, self.rng = mesh, atlas, rng
        x0, y0, z0, x1, y1, z1 = box
        bx, by = _FRONTS[back]
        ax, ay = by, -bx  # a = b turned clockwise: (a, b, z) is right-handed
        self.A, self.B = np.array([ax, ay, 0.0]), np.array([bx, by, 0.0])
        self.origin = np.array([x0 if bx > 0 or ax > 0 else x1, y0 if by > 0 or ay > 0 else y1, z0])
        extent = np.array([x1 - x0, y1 - y0])
        self.W, self.D, self.H = float(abs(extent @ self.A[:2])), float(abs(extent @ self.B[:2])), z1 - z0
        self._local_faces = {
            "front": _face_name(self.B),
            "back": _face_name(-self.B),
            "right": _face_name(self.A),
            "left": _face_name(-self.A),
            "top": "+z",
            "bottom": "-z",
        }
        self.touching = {k for k, v in self._local_faces.items() if v in touching}

    def to_world(self, a, b, z) -> np.ndarray:
        return self.origin + a * self.A + b * self.B + np.array([0.0, 0.0, z])

    def box(self, a0, b0, z0, a1, b1, z1, paint: int, faces: dict[str, int] | None = None, skip=("bottom",)) -> None:
        """A box in local coordinates, clamped to the object's box, painted ``paint``; ``faces`` maps local
        face names (front, back, left, right, top, bottom) to textures stretched over those faces."""
        a0, a1 = max(0.0, a0), min(self.W, a1)
        b0, b1 = max(0.0, b0), min(self.D, b1)
        z0, z1 = max(0.0, z0), min(self.H, z1)
        if a1 - a0 < 1e-4 or b1 - b0 < 1e-4 or z1 - z0 < 1e-4:
            return
        p0, p1 = self.to_world(a0, b0, z0), self.to_world(a1, b1, z1)
        faces = faces or {}
        paint_by_face = {
            world: faces.get(local, paint) for local, world in self._local_faces.items() if local not in skip
        }
        textured = frozenset(self._local_faces[local] for local in faces)
        self.mesh.box(np.minimum(p0, p1), np.maximum(p0, p1), paint_by_face, textured)

    def prism(self, ca, cb, ra, rb, z0, z1, side, top=None, bottom=None, sides=8) -> None:
        c = self.to_world(ca, cb, 0.0)
        radii = np.abs(ra * self.A[:2] + rb * self.B[:2])
        self.mesh.prism(c[:2], radii, self.origin[2] + z0, self.origin[2] + min(z1, self.H), side, top, bottom, sides)

    def blob(self, ca, cb, cz, ra, rb, rz, swatch, shades=None) -> None:
        c = self.to_world(ca, cb, cz)
        radii = np.abs(ra * self.A + rb * self.B) + np.array([0.0, 0.0, rz])
        self.mesh.blob(c, radii, swatch, shades=shades)

    # colours -------------------------------------------------------------------------------------
    def solid(self, color) -> int:
        return self.atlas.solid(color)

    def pick(self, *palettes) -> np.ndarray:
        return _pick(self.rng, tuple(c for pal in palettes for c in pal))

    def shade(self, color, factor: float) -> int:
        return self.atlas.solid(np.clip(_rgb(color) * factor, 0, 255))


def _face_name(vector: np.ndarray) -> str:
    k = int(np.argmax(np.abs(vector)))
    return ("+" if vector[k] > 0 else "-") + "xyz"[k]


def _legs(o: _Part, inset: float, size: float, height: float, swatch: int) -> None:
    """Four square legs ``size`` thick, ``inset`` from the corners, from the floor to ``height``."""
    for a in (inset, o.W - inset - size):
        for b in (inset, o.D - inset - size):
            o.box(a, b, 0.0, a + size, b + size, height, swatch)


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


# --------------------------------------------------------------------------------------------------
# Rooms
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# Visibility: which rooms a view can see
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# The scene
# --------------------------------------------------------------------------------------------------


def _seed_base(house: HouseWorld) -> tuple[int, ...]:
    return tuple(house.seed) if house.seed else (zlib.crc32(house.house_id.encode()),)


def _generator(house: HouseWorld, kind: int, index: int) -> np.random.Generator:
    """The generator of one room (``kind`` 1) or object (``kind`` 2): the house seed, the kind, the index."""
    return np.random.default_rng(np.random.SeedSequence((*_seed_base(house), 0x5CE7E, kind, index)))


class HouseScene:
    """A house in its own pybullet client (DIRECT mode, TinyRenderer), ready to render the agent's views.

    Building checks that the house has free nodes; :meth:`render` checks its node and heading, so a bad
    one is a ValueError naming the house and the node before anything is drawn.

    Args:
        house: the house to build.

    Attributes:
        house: the house.
        num_bodies: pybullet bodies in the scene (one per room and one per object).

    Examples:
        >>> from ksaven.world.house import generate_house
        >>> scene = HouseScene(generate_house(3, "tiny"))
        >>> views = [scene.render(node=5, heading=h) for h in range(4)]
        >>> int(views[0].depth.max()) <= 1, views[0].objects.dtype.name
        (True, 'int16')
        >>> scene.close()
    """

    def __init__(self, house: HouseWorld):
        self.house = house
        self._client: int | None = None
        if house.nav.num_nodes == 0:
            raise ValueError(
                f"house {house.house_id!r} has no free node (every cell is outside or under an object), so there "
                "is no camera position to render; regenerate or refurnish the house"
            )
        self._open_x, self._open_y = open_boundaries(house.room_map, house.doors)
        self._boxes = np.array([o.box for o in house.objects], dtype=np.float64).reshape(-1, 6)
        client = p.connect(p.DIRECT)
        if client < 0:
            raise RuntimeError(f"pybullet could not start a DIRECT client for house {house.house_id!r}")
        self._client = client
        try:
            self._build()
        except BaseException:
            self.close()
            raise
        self._projection = p.computeProjectionMatrixFOV(
            fov=camera.HFOV_DEG, aspect=1.0, nearVal=camera.NEAR, farVal=FAR, physicsClientId=self._client
        )
        sky = np.linspace(0.0, 1.0, camera.RESOLUTION)[:, None]
        self._sky = (np.asarray(SKY_TOP) * (1 - sky) + np.asarray(SKY_HORIZON) * sky).astype(np.uint8)  # [H, 3]

    # ----- building -----
    def _build(self) -> None:
        house = self.house
        atlas = _Atlas()
        meshes: list[_Mesh] = []
        body_room, body_object = [], []
        for r in range(len(house.rooms)):
            mesh = _Mesh()
            _build_room(mesh, atlas, house, r, self._open_x, self._open_y, _generator(house, 1, r))
            meshes.append(mesh)
            body_room.append(r)
            body_object.append(-1)
        for i, obj in enumerate(house.objects):
            mesh = _Mesh()
            rng = _generator(house, 2, i)
            back, touching = _orientation(house, i)
            _BUILDERS[obj.category](_Part(mesh, atlas, obj.box, back, rng, touching))
            meshes.append(mesh)
            body_room.append(obj.room)
            body_object.append(i)
        image, rects = atlas.pack()
        with tempfile.TemporaryDirectory(prefix="ksaven-scene-") as tmp:
            path = os.path.join(tmp, "atlas.tga")
            _write_tga(path, image)
            texture = p.loadTexture(path, physicsClientId=self._client)
        if texture < 0:
            raise RuntimeError(f"pybullet could not load the texture atlas of house {house.house_id!r}")
        self._bodies = []
        for mesh in meshes:
            if not mesh.points:
                self._bodies.append(-1)
                continue
            verts, normals, uvs, indices = mesh.arrays(rects, image.shape)
            shape = p.createVisualShape(
                p.GEOM_MESH,
                vertices=verts.tolist(),
                indices=indices.tolist(),
                uvs=uvs.tolist(),
                normals=normals.tolist(),
                physicsClientId=self._client,
            )
            body = p.createMultiBody(baseMass=0, baseVisualShapeIndex=shape, physicsClientId=self._client)
            p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1, 1, 1, 1], physicsClientId=self._client)
            self._bodies.append(body)
        count = max(self._bodies) + 1
        self._body_room = np.full(count + 1, -1, dtype=np.int64)  # last entry: background (-1)
        self._body_object = np.full(count + 1, -1, dtype=np.int64)
        for body, room, obj in zip(self._bodies, body_room, body_object, strict=True):
            if body >= 0:
                self._body_room[body], self._body_object[body] = room, obj
        room_region = np.array([ontology.REGION_INDEX[r.region] for r in house.rooms], dtype=np.int16)
        obj_category = np.array([ontology.OBJECT_INDEX[o.category] for o in house.objects] or [0], dtype=np.int16)
        self._body_region = np.where(self._body_room >= 0, room_region[np.maximum(self._body_room, 0)], -1).astype(
            np.int16
        )
        self._body_category = np.where(
            self._body_object >= 0, obj_category[np.maximum(self._body_object, 0)], -1
        ).astype(np.int16)
        self._body_instance = self._body_object.astype(np.int16)
        self._body_rooms = np.asarray(body_room)
        self._shown = np.ones(len(self._bodies), dtype=bool)
        self._atlas_shape = image.shape

    @property
    def num_bodies(self) -> int:
        """Bodies in the scene: one per room and one per object.

        Examples:
            >>> from ksaven.world.house import generate_house
            >>> house = generate_house(3, "tiny")
            >>> with HouseScene(house) as scene:
            ...     scene.num_bodies == len(house.rooms) + len(house.objects)
            True
        """
        return sum(b >= 0 for b in self._bodies)

    # ----- checks -----
    def check_node(self, node) -> int:
        """``node`` as an int, after checking a camera there stands in a free cell of the house.

        Args:
            node: a node index of ``house.nav``.

        Raises:
            ValueError: naming the house and the node, when it is no node, or its cell is outside the
                house, under an object, or its eye inside an object's box.

        Examples:
            >>> from ksaven.world.house import generate_house
            >>> with HouseScene(generate_house(3, "tiny")) as scene:
            ...     scene.check_node(0)
            0
        """
        house = self.house
        n = house.nav.num_nodes
        if isinstance(node, (bool, np.bool_)) or not isinstance(node, (int, np.integer)) or not 0 <= int(node) < n:
            raise ValueError(
                f"house {house.house_id!r}: node {node!r} is not a node; expected an int in [0, {n}), the index of "
                "one of house.nav's nodes"
            )
        node = int(node)
        x, y = (int(v) for v in house.nav.cells[node])
        if not (0 <= y < house.room_map.shape[0] and 0 <= x < house.room_map.shape[1]) or house.room_map[y, x] < 0:
            raise ValueError(
                f"house {house.house_id!r}: node {node} (cell {(x, y)}) lies outside the house, where a camera sees "
                "nothing; expected a node in a room: rebuild the house's navigation grid from its room_map"
            )
        if house.blocked[y, x]:
            raise ValueError(
                f"house {house.house_id!r}: node {node} (cell {(x, y)}) is under an object, so a camera there is "
                "inside it; expected a free cell: rebuild the house's navigation grid from its objects"
            )
        eye = house.nav.positions[node].astype(np.float64)
        inside = np.nonzero(
            (self._boxes[:, 0] < eye[0])
            & (eye[0] < self._boxes[:, 3])
            & (self._boxes[:, 1] < eye[1])
            & (eye[1] < self._boxes[:, 4])
            & (self._boxes[:, 2] < camera.CAMERA_HEIGHT)
            & (camera.CAMERA_HEIGHT < self._boxes[:, 5])
        )[0]
        if len(inside):
            i = int(inside[0])
            raise ValueError(
                f"house {house.house_id!r}: node {node}'s camera at {tuple(eye.tolist())} is inside object {i} "
                f"({house.objects[i].category}); expected an eye in free space: move the object or leave the node out"
            )
        return node

    def _check_heading(self, heading) -> int:
        if (
            isinstance(heading, (bool, np.bool_))
            or not isinstance(heading, (int, np.integer))
            or not 0 <= int(heading) < NUM_HEADINGS
        ):
            raise ValueError(
                f"house {self.house.house_id!r}: heading {heading!r} is not a heading; expected 0 (+x), 1 (+y), "
                "2 (-x) or 3 (-y)"
            )
        return int(heading)

    # ----- rendering -----
    def _show_only(self, rooms: np.ndarray) -> None:
        wanted = rooms[self._body_rooms]
        for k in np.nonzero(wanted != self._shown)[0]:
            if self._bodies[k] >= 0:
                alpha = 1.0 if wanted[k] else 0.0
                p.changeVisualShape(self._bodies[k], -1, rgbaColor=[1, 1, 1, alpha], physicsClientId=self._client)
        self._shown = wanted

    def _render_checked(self, node: int, heading: int) -> tuple[np.ndarray, ...]:
        """rgb uint8 [3, N, N], depth float32 [1, N, N], objects, regions, instances int16 [N, N]."""
        if self._client is None:
            raise RuntimeError(f"the scene of house {self.house.house_id!r} is closed; make a new HouseScene")
        eye2 = self.house.nav.positions[node].astype(np.float64)
        self._show_only(_visible_rooms(self.house.room_map, self._open_x, self._open_y, eye2, heading))
        angle = HEADING_ANGLES[heading]
        eye = [float(eye2[0]), float(eye2[1]), camera.CAMERA_HEIGHT]
        target = [eye[0] + math.cos(angle), eye[1] + math.sin(angle), eye[2]]
        view = p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=self._client)
        n = camera.RESOLUTION
        _, _, rgba, depth_buffer, seg = p.getCameraImage(
            n,
            n,
            view,
            self._projection,
            lightDirection=LIGHT_DIRECTION,
            lightColor=[1, 1, 1],
            shadow=0,
            lightAmbientCoeff=LIGHT_AMBIENT,
            lightDiffuseCoeff=LIGHT_DIFFUSE,
            lightSpecularCoeff=LIGHT_SPECULAR,
            renderer=p.ER_TINY_RENDERER,
            flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
            physicsClientId=self._client,
        )
        seg = np.asarray(seg, dtype=np.int64).reshape(n, n)
        body = np.where(seg >= 0, seg & ((1 << 24) - 1), len(self._body_room) - 1)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(n, n, 4)[:, :, :3].copy()
        nothing = seg < 0
        if nothing.any():
            rgb[nothing] = np.broadcast_to(self._sky[:, None, :], (n, n, 3))[nothing]
        d = np.asarray(depth_buffer, dtype=np.float64).reshape(n, n)
        z = FAR * camera.NEAR / (FAR - (FAR - camera.NEAR) * d)
        depth = (np.clip(z, 0.0, camera.DEPTH_MAX) / camera.DEPTH_MAX).astype(np.float32)
        return (
            np.ascontiguousarray(rgb.transpose(2, 0, 1)),
            depth[None],
            self._body_category[body],
            self._body_region[body],
            self._body_instance[body],
        )

    def render(self, node: int, heading: int) -> View:
        """The view from ``node`` facing ``heading``.

        Args:
            node: a node of ``house.nav`` (its centre is the eye's position).
            heading: 0 faces +x, 1 +y, 2 -x, 3 -y.

        Returns:
            a :class:`View` (rgb uint8 [3, 128, 128], depth float32 [1, 128, 128], label maps int16 [128, 128]).

        Raises:
            ValueError: for a node or heading that is none of the house's, naming both.

        Examples:
            >>> from ksaven.world.house import generate_house
            >>> with HouseScene(generate_house(3, "tiny")) as scene:
            ...     view = scene.render(0, 0)
            ...     bool((view.regions >= 0).any())
            True
        """
        return View(*self._render_checked(self.check_node(node), self._check_heading(heading)))

    def render_all(self, progress: bool = False) -> dict[str, np.ndarray]:
        """Every node's four views, for a view cache.

        Args:
            progress: show a progress bar.

        Returns:
            ``rgb`` uint8 [N, 4, 3, 128, 128], ``depth`` float32 [N, 4, 1, 128, 128], ``objects``, ``regions``
            and ``instances`` int16 [N, 4, 128, 128] (N = ``house.nav.num_nodes``; about 0.8 MiB a node).

        Examples:
            >>> from ksaven.world.house import generate_house
            >>> with HouseScene(generate_house(3, "tiny")) as scene:
            ...     views = scene.render_all()
            >>> views["rgb"].shape[1:], views["regions"].dtype.name
            ((4, 3, 128, 128), 'int16')
        """
        from tqdm import tqdm

        nodes = [self.check_node(k) for k in range(self.house.nav.num_nodes)]  # all checked before any render
        n, res = len(nodes), camera.RESOLUTION
        out = {
            keys.RGB: np.empty((n, NUM_HEADINGS, 3, res, res), dtype=np.uint8),
            keys.DEPTH: np.empty((n, NUM_HEADINGS, 1, res, res), dtype=np.float32),
            "objects": np.empty((n, NUM_HEADINGS, res, res), dtype=np.int16),
            "regions": np.empty((n, NUM_HEADINGS, res, res), dtype=np.int16),
            "instances": np.empty((n, NUM_HEADINGS, res, res), dtype=np.int16),
        }
        names = (keys.RGB, keys.DEPTH, "objects", "regions", "instances")
        for node in tqdm(nodes, desc=self.house.house_id, unit="node", disable=not progress, leave=False):
            for h in range(NUM_HEADINGS):
                for name, value in zip(names, self._render_checked(node, h), strict=True):
                    out[name][node, h] = value
        return out

    # ----- lifetime -----
    def close(self) -> None:
        """Disconnect the physics client; closing again does nothing, rendering afterwards is a RuntimeError.

        Examples:
            >>> from ksaven.world.house import generate_house
            >>> scene = HouseScene(generate_house(3, "tiny"))
            >>> scene.close(); scene.close()
            >>> scene
            HouseScene('tiny', closed)
        """
        client, self._client = getattr(self, "_client", None), None
        if client is not None and p is not None:
            try:
                p.disconnect(physicsClientId=client)
            except Exception:  # noqa: BLE001 - already gone (interpreter shutdown)
                pass

    def __enter__(self) -> HouseScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._client is None else f"{self.num_bodies} bodies"
        return f"HouseScene({self.house.house_id!r}, {state})"


__all__ = ["RENDERER_VERSION", "HouseScene", "View"]
