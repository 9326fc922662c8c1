"""A house in its own pybullet client, and the agent's views of it: RGB, depth and per-pixel labels.

:class:`HouseScene` builds every room and every object of a house as one body each and renders them with
pybullet's TinyRenderer (a CPU rasteriser; DIRECT mode, no window, no GPU), one physics client per scene.

The camera is :mod:`ksaven.world.camera`'s: at a node's centre, :data:`~ksaven.world.camera.CAMERA_HEIGHT`
above the floor, looking level along the heading, square, 90 degrees both ways. Depth is the planar
distance along the view axis, clipped at :data:`~ksaven.world.camera.DEPTH_MAX` and divided by it (as
habitat's ``NORMALIZE_DEPTH``). Label maps come from pybullet's segmentation mask through a body table.

All colours, patterns and proportions are drawn from generators seeded by the house's seed and the
room's or object's index, so a house always renders the same.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import zlib

import numpy as np
import pybullet as p
from tqdm import tqdm

from ksaven import keys, ontology
from ksaven.sensors.scene.builders import _BUILDERS, _orientation
from ksaven.sensors.scene.dimensions import FAR
from ksaven.sensors.scene.meshes import _Mesh
from ksaven.sensors.scene.object_frame import _ObjectFrame
from ksaven.sensors.scene.rooms import _build_room
from ksaven.sensors.scene.textures import _Atlas, _write_tga
from ksaven.sensors.scene.visibility import _visible_rooms
from ksaven.world import camera
from ksaven.world.house import HouseWorld
from ksaven.world.navigation import HEADING_ANGLES, NUM_HEADINGS, open_boundaries

#: One fixed light: direction towards it, and TinyRenderer's ambient / diffuse / specular coefficients.
LIGHT_DIRECTION = (0.45, 0.7, 1.0)
LIGHT_AMBIENT, LIGHT_DIFFUSE, LIGHT_SPECULAR = 0.64, 0.36, 0.02
SKY_TOP, SKY_HORIZON = (118, 160, 214), (205, 222, 236)  # colour of pixels that see nothing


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
            _BUILDERS[obj.category](_ObjectFrame(mesh, atlas, obj.box, back, rng, touching))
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
