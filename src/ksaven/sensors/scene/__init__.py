"""A house as a pybullet scene, and the agent's views of it: RGB, depth and per-pixel labels.

:class:`HouseScene` turns a :class:`~ksaven.world.house.HouseWorld` into geometry for pybullet's
TinyRenderer (a CPU rasteriser; DIRECT mode, no window, no GPU), one physics client per scene: every room
is one body (its floor, ceiling and 2.5 m walls, with gaps for doors), every object is one body (a
compound of boxes, prisms and blobs shaped like its category, filling its box). Colours, patterns and
proportions are drawn from generators seeded by the house's seed and the room's or object's index, so a
house always renders the same.

The modules, from the bottom up:

* :mod:`~ksaven.sensors.scene.palettes`: the colours everything draws from, shared between categories and
  regions on purpose.
* :mod:`~ksaven.sensors.scene.textures`: procedural swatches (tiles, planks, fronts, pictures, ...) and the
  atlas that packs a house's swatches into one texture.
* :mod:`~ksaven.sensors.scene.materials`: floor and wall materials by region, from overlapping weights.
* :mod:`~ksaven.sensors.scene.meshes`: flat-shaded polygon meshes and pybullet's arrays for them.
* :mod:`~ksaven.sensors.scene.object_frame`: an object's local frame, in which its builder places parts.
* :mod:`~ksaven.sensors.scene.furniture` and :mod:`~ksaven.sensors.scene.fittings`: one builder per
  object category (furniture; bathroom and kitchen fittings).
* :mod:`~ksaven.sensors.scene.builders`: which builder makes each category, and which way an object faces.
* :mod:`~ksaven.sensors.scene.rooms`: a room's floor, ceiling, walls, door openings and frames.
* :mod:`~ksaven.sensors.scene.dimensions`: the fixed measurements (walls, doors, the far plane).
* :mod:`~ksaven.sensors.scene.visibility`: which rooms a view can see, so each view draws only those.
* :mod:`~ksaven.sensors.scene.pybullet_scene`: :class:`HouseScene` and its :class:`View`.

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

from ksaven.sensors.scene.dimensions import WALL_THICKNESS
from ksaven.sensors.scene.pybullet_scene import HouseScene, View

#: Bump whenever a change alters any rendered pixel or label; view caches key on it.
RENDERER_VERSION = 1

__all__ = ["RENDERER_VERSION", "WALL_THICKNESS", "HouseScene", "View"]
