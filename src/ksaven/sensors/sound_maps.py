"""Heat maps of the acoustic model over a house: received level and DRR at every node, for one source.

They show what the agent can hear where: sound leaking through doors, fading around corners, walls
holding it back. ``ksaven render sound-map`` writes one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ksaven.plots import pyplot, save_figure
from ksaven.sensors.acoustics import AcousticModel, drr
from ksaven.world.house import HouseWorld
from ksaven.world.plotting import draw_room_names, draw_walls, node_image


def sound_fields(house: HouseWorld, obj: int, heading: int = 0, model: AcousticModel | None = None):
    """Per node: received energy of the impulse response (dB, both ears) and its DRR, float [N] each."""
    model = AcousticModel(house) if model is None else model
    level, ratio = np.zeros(house.nav.num_nodes), np.zeros(house.nav.num_nodes)
    for node in range(house.nav.num_nodes):
        rir = model.rir(obj, node, heading).astype(np.float64)
        level[node] = 10 * np.log10(np.square(rir).sum())
        ratio[node] = drr(rir)
    return level, ratio


def plot_sound_maps(house: HouseWorld, obj: int, path: str | Path, heading: int = 0, dpi: int = 110) -> Path:
    """Write a PNG with two panels, received level (dB) and DRR over the grid, for object ``obj`` sounding."""
    plt = pyplot()

    level, ratio = sound_fields(house, obj, heading)
    height, width = house.room_map.shape
    fig, axes = plt.subplots(1, 2, figsize=(2 * (width * 0.45 + 1.5), height * 0.45 + 1.2), constrained_layout=True)
    source = house.objects[obj]
    for ax, values, title, cmap in (
        (axes[0], level, "received level (dB)", "magma"),
        (axes[1], ratio, "direct-to-reverberant ratio", "viridis"),
    ):
        image = ax.imshow(node_image(house, values), origin="lower", extent=(0, width, 0, height), cmap=cmap)
        draw_walls(ax, house)
        draw_room_names(ax, house)
        x0, y0, _, x1, y1, _ = source.box
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, color="cyan", zorder=5))
        ax.set_title(f"{title}: {source.category} sounding in the {house.rooms[source.room].region}", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.colorbar(image, ax=ax, shrink=0.8)
    return save_figure(fig, path, dpi=dpi)
