"""Drawing a house from above with matplotlib: walls, doors, room names, values on the grid's nodes.

Shared by the figures that show something over a house (sound maps now; top-down maps and trajectories
later). Coordinates are metres, x to the right and y up, as in the world. matplotlib is imported only inside
the functions that draw (pyplot through :func:`ksaven.plots.pyplot`, which selects the Agg backend first), as
everywhere in the package, so that the modules importing this one (``ksaven.evaluate.figures``,
``ksaven.sensors.sound_maps``) load matplotlib only when they draw a figure.
"""

from __future__ import annotations

import colorsys

import numpy as np

from ksaven import ontology
from ksaven.plots import pyplot, save_figure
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
        ax.text(
            (room.x0 + room.x1) / 2,
            room.y1 - 0.25,
            room.region,
            ha="center",
            va="top",
            fontsize=fontsize,
            color="black",
            zorder=4,
            path_effects=halo,
        )


def node_image(house: HouseWorld, values: np.ndarray) -> np.ndarray:
    """float [H, W]: ``values`` [N] placed on their nodes' cells, NaN elsewhere (for ``imshow``)."""
    image = np.full(house.room_map.shape, np.nan)
    cells = house.nav.cells
    image[cells[:, 1], cells[:, 0]] = values
    return image


#: Short labels drawn on objects in top-down maps.
GLYPHS = {
    "chair": "ch",
    "table": "tbl",
    "picture": "pic",
    "cabinet": "cab",
    "cushion": "cu",
    "sofa": "sofa",
    "bed": "bed",
    "chest_of_drawers": "dr",
    "plant": "pl",
    "sink": "sk",
    "toilet": "wc",
    "stool": "st",
    "towel": "tw",
    "tv_monitor": "tv",
    "shower": "sh",
    "bathtub": "tub",
    "counter": "ctr",
    "fireplace": "fp",
    "gym_equipment": "gym",
    "seating": "se",
    "clothes": "cl",
}


def region_color(region: str) -> tuple[float, float, float]:
    """A light colour per region type, distinct for all 24 (hues a golden-ratio step apart)."""
    i = ontology.REGION_INDEX[region]
    return colorsys.hsv_to_rgb((i * 0.6180339887) % 1.0, 0.28 + 0.12 * (i % 3), 0.97 - 0.05 * (i % 2))


def draw_top_down(
    ax, house: HouseWorld, *, objects: bool = True, names: bool = True, highlight: int | None = None
) -> None:
    """Rooms coloured by region type, walls (doors are the gaps), and objects as labelled footprints."""
    from matplotlib.patches import Rectangle

    for room in house.rooms:
        ax.add_patch(
            Rectangle(
                (room.x0, room.y0), room.x1 - room.x0, room.y1 - room.y0, color=region_color(room.region), zorder=0
            )
        )
    if objects:
        for i, obj in enumerate(house.objects):
            x0, y0, _, x1, y1, _ = obj.box
            goal = i == highlight
            ax.add_patch(
                Rectangle(
                    (x0, y0),
                    x1 - x0,
                    y1 - y0,
                    facecolor="crimson" if goal else "0.35",
                    edgecolor="black" if goal else "none",
                    alpha=0.9,
                    zorder=2,
                )
            )
            ax.text(
                (x0 + x1) / 2,
                (y0 + y1) / 2,
                GLYPHS[obj.category],
                ha="center",
                va="center",
                fontsize=4.5,
                color="white",
                zorder=2.5,
            )
    draw_walls(ax, house)
    if names:
        draw_room_names(ax, house)
    ax.set_xticks([])
    ax.set_yticks([])


def draw_path(ax, house: HouseWorld, nodes, color: str, label: str, width: float = 1.8, style: str = "-") -> None:
    """A walked path (node ids) as a line through node centres."""
    points = house.nav.positions[np.asarray(list(nodes), dtype=np.int64)]
    ax.plot(points[:, 0], points[:, 1], style, color=color, lw=width, label=label, zorder=6)


def plot_top_down(
    house: HouseWorld,
    path,
    *,
    agent_path=None,
    oracle_path=None,
    goal: int | None = None,
    start: int | None = None,
    title: str | None = None,
    dpi: int = 120,
):
    """Write a top-down map PNG of ``house``; optionally an agent path, the oracle's path (node ids), the
    goal object (its viewpoints marked) and the start node. Returns the path written."""
    plt = pyplot()

    height, width = house.room_map.shape
    fig, ax = plt.subplots(figsize=(width * 0.5 + 1.0, height * 0.5 + 1.0), constrained_layout=True)
    draw_top_down(ax, house, highlight=goal)
    if goal is not None:
        draw_viewpoints(ax, house, house.viewpoints(goal))
    if oracle_path is not None:
        draw_path(ax, house, oracle_path, "seagreen", "oracle", width=2.4, style="--")
    if agent_path is not None:
        draw_path(ax, house, agent_path, "royalblue", "agent")
    if start is not None:
        draw_start(ax, house, start)
    if any(v is not None for v in (agent_path, oracle_path, goal, start)):
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    ax.set_title(title or f"{house.house_id} ({house.nav.num_nodes} nodes, {len(house.objects)} objects)", fontsize=9)
    return save_figure(fig, path, dpi=dpi)


def draw_viewpoints(ax, house, nodes, *, label: str = "viewpoints", size: float = 30, width: float = 1.2) -> None:
    """Mark the viewpoint ``nodes`` (a goal's) on ``ax`` as open crimson circles."""
    vps = house.nav.positions[np.asarray(nodes, dtype=np.int64)]
    style = dict(marker="o", facecolors="none", edgecolors="crimson", lw=width, label=label, zorder=5)
    ax.scatter(vps[:, 0], vps[:, 1], s=size, **style)


def draw_start(ax, house, node: int, *, size: float = 60, zorder: int = 7) -> None:
    """Mark the start ``node`` on ``ax`` as a gold star."""
    x, y = house.nav.positions[node]
    ax.scatter([x], [y], s=size, marker="*", color="gold", edgecolors="black", lw=0.7, zorder=zorder, label="start")
