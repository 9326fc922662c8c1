"""Drawing a house from above with matplotlib: walls, doors, room names, values on the grid's nodes.

Shared by the figures that show something over a house (sound maps now; top-down maps and trajectories
later). Coordinates are metres, x to the right and y up, as in the world.
"""

from __future__ import annotations

import numpy as np

from ksaven.world.house import HouseWorld
from ksaven.world.navigation import open_boundaries


def wall_segments(house: HouseWorld) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Unit segments on cell boundaries that are walls: between rooms with no door, or facing outside."""
    room_map = house.room_map
    height, width = room_map.shape
    padded = np.pad(room_map, 1, constant_values=-1)
    open_x, open_y = open_boundaries(padded, [(ax + 1, ay + 1, bx + 1, by + 1) for ax, ay, bx, by in house.doors])
    segments = []
    for y in range(height + 1):
        for x in range(width + 1):
            a = padded[y, x]
            # padded cell (x, y) is cell (x - 1, y - 1): its right edge is the line X = x, its top edge Y = y
            if x < width + 1 and (a >= 0 or padded[y, x + 1] >= 0) and not open_x[y, x]:
                segments.append(((x, y - 1), (x, y)))
            if y < height + 1 and (a >= 0 or padded[y + 1, x] >= 0) and not open_y[y, x]:
                segments.append(((x - 1, y), (x, y)))
    return segments


def draw_walls(ax, house: HouseWorld, color: str = "black", width: float = 1.6) -> None:
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(wall_segments(house), colors=color, linewidths=width, zorder=3))
    ax.set_xlim(-0.2, house.room_map.shape[1] + 0.2)
    ax.set_ylim(-0.2, house.room_map.shape[0] + 0.2)
    ax.set_aspect("equal")


def draw_room_names(ax, house: HouseWorld, fontsize: float = 6.5) -> None:
    from matplotlib import patheffects

    halo = [patheffects.withStroke(linewidth=2.2, foreground="white")]  # legible on dark and light cells
    for room in house.rooms:
        ax.text((room.x0 + room.x1) / 2, room.y1 - 0.25, room.region, ha="center", va="top", fontsize=fontsize,
                color="black", zorder=4, path_effects=halo)  # fmt: skip


def node_image(house: HouseWorld, values: np.ndarray) -> np.ndarray:
    """float [H, W]: ``values`` [N] placed on their nodes' cells, NaN elsewhere (for ``imshow``)."""
    image = np.full(house.room_map.shape, np.nan)
    cells = house.nav.cells
    image[cells[:, 1], cells[:, 0]] = values
    return image
