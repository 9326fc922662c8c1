"""Object and region labels of a SoundSpaces scene's views, derived from its ``.house`` boxes with ksaven's camera.

SoundSpaces' cached observations hold no semantics; Matterport3D's ``.house`` file (:mod:`ksaven.soundspaces.house_file`)
holds the regions and the objects' oriented boxes. Each view — node ``n`` at heading ``h`` — gets label maps like
those ksaven's renderer writes for its own houses (category index per pixel, -1 where none), which
``ksaven.pretrain.vision_dataset`` turns into targets through the same filters:

* Frames: the ``.house`` mesh frame ``(X, Y, Z)`` (Z up) is habitat's ``(x, y, z) = (X, Z, -Y)``, and ksaven's
  frame of a scene is habitat's ``(-z, -x, y)`` (:func:`~ksaven.soundspaces.metadata.to_plane`), so a mesh point
  maps to ksaven's ``(Y, -X, Z)``: a quarter turn about the vertical, no mirror (:func:`mesh_to_ksaven`).
* The camera is :mod:`ksaven.world.camera`'s: at the node, ``CAMERA_HEIGHT`` above its floor (the graph point's
  height), heading ``h`` facing ``90 h`` degrees counter-clockwise from +x — SoundSpaces' angle ``θ = 90 h``, so
  ``h = 0`` faces habitat's -Z, mesh +Y — with the square ``HFOV_DEG`` field of view, depths from ``NEAR`` to
  ``DEPTH_MAX``. Row 0 of a map is the top of the image, column 0 its left.
* Objects: a ``LABEL_RESOLUTION`` x ``LABEL_RESOLUTION`` grid of rays through pixel centres; a ray's pixel is the
  nearest box it enters among the objects of the node's region (a region's walls hide the others; objects seen
  through a door are not labelled), its label ksaven's object index of the box's mpcat40 name, -1 for objects
  outside the 21. Walls, floors, ceilings and unlabelled boxes neither label nor hide: their boxes span rooms.
* Regions: the node's region (:meth:`~ksaven.soundspaces.house_file.HouseFile.region_of`) fills the region map, -1
  when the node is in none or its code names none of ksaven's 24 regions.
"""

from __future__ import annotations

import math

import numpy as np

from ksaven.soundspaces.house_file import HouseFile, read_house
from ksaven.world import camera
from ksaven.world.navigation import HEADING_ANGLES

#: Rays per side of a view's label maps: a quarter of the image's 128, because the filters read only pixel shares
#: and a scene of thousands of nodes is labelled in seconds.
LABEL_RESOLUTION = 32
#: mpcat40 names whose boxes are left out: structure that bounds a room rather than stands in it, and no label.
STRUCTURE = frozenset({"", "void", "wall", "floor", "ceiling", "unlabeled"})


def mesh_to_ksaven(points: np.ndarray) -> np.ndarray:
    """float [..., 3]: mesh points or vectors ``(X, Y, Z)`` in ksaven's frame ``(Y, -X, Z)``."""
    points = np.asarray(points, dtype=np.float64)
    return np.stack([points[..., 1], -points[..., 0], points[..., 2]], axis=-1)


def habitat_to_mesh(points: np.ndarray) -> np.ndarray:
    """float [..., 3]: habitat points ``(x, y, z)`` in the mesh frame ``(x, -z, y)``."""
    points = np.asarray(points, dtype=np.float64)
    return np.stack([points[..., 0], -points[..., 2], points[..., 1]], axis=-1)


def camera_rays(resolution: int = LABEL_RESOLUTION) -> np.ndarray:
    """float64 [4, resolution², 3]: per heading, the ray through each pixel centre (row-major, row 0 at the top),
    scaled so its forward component is 1 (a ray parameter is then the depth)."""
    tan_half = math.tan(math.radians(camera.HFOV_DEG) / 2)
    centres = (np.arange(resolution) + 0.5) / resolution * 2 - 1  # -1 .. 1, left to right and top to bottom
    up = np.repeat(-centres * tan_half, resolution)  # the row's height
    right = np.tile(centres * tan_half, resolution)
    rays = np.empty((len(HEADING_ANGLES), resolution * resolution, 3))
    for h, angle in enumerate(HEADING_ANGLES):
        forward = np.array([math.cos(angle), math.sin(angle), 0.0])
        rightward = np.array([math.sin(angle), -math.cos(angle), 0.0])
        rays[h] = forward + right[:, None] * rightward + up[:, None] * np.array([0.0, 0.0, 1.0])
    return rays


def box_depths(eye: np.ndarray, rays: np.ndarray, centres: np.ndarray, axes: np.ndarray, radii: np.ndarray):
    """float64 [R, K]: the ray parameter where each ray from ``eye`` [3] enters each oriented box (``centres``
    [K, 3], ``axes`` [K, 3, 3] rows unit, ``radii`` [K, 3]), inf where it misses or enters outside ``NEAR`` to
    ``DEPTH_MAX`` (slab test in each box's frame; an eye inside a box sees it from ``NEAR``)."""
    origin = np.einsum("kij,kj->ki", axes, eye[None, :] - centres)  # [K, 3]
    direction = np.tensordot(rays, axes, axes=([1], [2]))  # [R, K, 3]
    # a ray parallel to a slab: a tiny component keeps the slab test exact (all or nothing) without a 0 / 0
    direction = np.where(direction == 0, 1e-12, direction)
    lo = (-radii - origin) / direction
    hi = (radii - origin) / direction
    near = np.minimum(lo, hi).max(axis=-1)
    far = np.maximum(lo, hi).min(axis=-1)
    depth = np.maximum(near, camera.NEAR)
    return np.where((near <= far) & (far >= camera.NEAR) & (depth < camera.DEPTH_MAX), depth, np.inf)


def in_view(eye: np.ndarray, heading: int, centres: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """bool [K]: the sphere of radius ``reach`` [K] about each centre [K, 3] may meet the view at ``heading``
    (a conservative cull before the ray test: the sphere against the frustum's four side planes and its depth)."""
    angle = HEADING_ANGLES[heading]
    v = centres - eye
    forward = v[:, 0] * math.cos(angle) + v[:, 1] * math.sin(angle)
    lateral = v[:, 0] * math.sin(angle) - v[:, 1] * math.cos(angle)
    tan_half = math.tan(math.radians(camera.HFOV_DEG) / 2)
    slack = reach * math.sqrt(1 + tan_half**2)  # a side plane's distance, scaled to the lateral axis
    return (
        (forward + reach > camera.NEAR)
        & (forward - reach < camera.DEPTH_MAX)
        & (np.abs(lateral) - forward * tan_half <= slack)
        & (np.abs(v[:, 2]) - forward * tan_half <= slack)
    )


def node_regions(graph_points: np.ndarray, house: HouseFile) -> np.ndarray:
    """int64 [N]: the R record holding each node (habitat points [N, 3] at floor height), -1 where none."""
    return house.region_of(habitat_to_mesh(graph_points))


def label_maps(graph_points: np.ndarray, house: HouseFile, resolution: int = LABEL_RESOLUTION) -> dict[str, np.ndarray]:
    """``{"objects", "regions"}``: int8 [N, 4, resolution, resolution] label maps of every node's four views
    (``graph_points`` habitat [N, 3] at floor height; see the module docstring)."""
    graph_points = np.asarray(graph_points, dtype=np.float64)
    n = len(graph_points)
    regions = node_regions(graph_points, house)
    region_category = {r.index: r.category for r in house.regions}
    kept = [o for o in house.objects if o.mpcat40 not in STRUCTURE]
    centres = mesh_to_ksaven(np.array([o.centre for o in kept]).reshape(-1, 3))
    axes = mesh_to_ksaven(np.array([o.axes for o in kept]).reshape(-1, 3, 3))
    radii = np.array([o.radii for o in kept]).reshape(-1, 3)
    category = np.array([o.category for o in kept], dtype=np.int64)
    in_region = np.array([o.region for o in kept], dtype=np.int64)
    reach = np.linalg.norm(radii, axis=1)
    rays = camera_rays(resolution)
    eyes = mesh_to_ksaven(habitat_to_mesh(graph_points)) + np.array([0.0, 0.0, camera.CAMERA_HEIGHT])
    shape = (n, len(HEADING_ANGLES), resolution, resolution)
    objects = np.full((n, len(HEADING_ANGLES), resolution * resolution), -1, dtype=np.int8)
    for node in range(n):
        mine = (in_region == regions[node]) & (regions[node] >= 0)
        for h in range(len(HEADING_ANGLES)):
            seen = np.nonzero(mine & in_view(eyes[node], h, centres, reach))[0]
            if len(seen) == 0:
                continue
            depth = box_depths(eyes[node], rays[h], centres[seen], axes[seen], radii[seen])
            nearest = depth.argmin(axis=1)
            hit = np.isfinite(depth[np.arange(len(depth)), nearest])
            objects[node, h, hit] = category[seen][nearest[hit]]
    region_of_node = np.array([region_category.get(int(r), -1) for r in regions], dtype=np.int8)
    return {
        "objects": objects.reshape(shape),
        "regions": np.broadcast_to(region_of_node[:, None, None, None], shape).copy(),
    }


def scene_label_maps(scene, resolution: int = LABEL_RESOLUTION) -> dict[str, np.ndarray]:
    """:func:`label_maps` of a :class:`~ksaven.soundspaces.scene.SoundSpacesScene`, from its ``.house`` file
    (``FileNotFoundError`` naming the file when it is missing)."""
    return label_maps(scene.graph.points, read_house(scene.layout.house_file(scene.house_id)), resolution)
