"""Procedural texture swatches (tiles, planks, bricks, fronts, pictures, screens, fabrics) and the atlas
that packs a house's swatches into one texture for pybullet.

Textures are one procedural atlas per house, written to a temporary file (an uncompressed TGA) only
while pybullet loads it.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.palettes import DARKS, FABRICS, FOLIAGE, PAINTS, PLASTICS

TEXELS_PER_METRE = 60  # floor and wall textures; divisible by the tile counts per metre that materials draw
_ATLAS_WIDTH = 1024
_SOLID = 4  # texels of a one-colour swatch


def _rgb(color) -> np.ndarray:
    return np.asarray(color, dtype=np.float64)


def _jitter(rng: np.random.Generator, color, amount: float = 0.08) -> np.ndarray:
    """A colour near ``color``: brightness moved by up to ``amount``, each channel a little (hue stays)."""
    c = _rgb(color) * rng.uniform(1 - amount, 1 + amount) + rng.normal(0, 255 * amount / 8, 3)
    return np.clip(c, 0, 255)


def _pick(rng: np.random.Generator, palette) -> np.ndarray:
    return _jitter(rng, palette[int(rng.integers(len(palette)))])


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
