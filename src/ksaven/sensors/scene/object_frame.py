"""An object's local frame (``a`` across, ``b`` from its back to its front, ``z`` up) and the boxes, prisms
and blobs its builder places in it.

Every object is one body: a compound of boxes, prisms and blobs shaped like its category that fills its
box. Its back is the wall it stands against, or the side away from what it faces.
"""

from __future__ import annotations

import numpy as np

from ksaven.sensors.scene.meshes import _Mesh
from ksaven.sensors.scene.textures import _Atlas, _pick, _rgb

_FRONTS = {"-x": (1, 0), "+x": (-1, 0), "-y": (0, 1), "+y": (0, -1)}  # back side -> front direction


class _ObjectFrame:
    """Builds one object in its local frame: ``a`` in [0, width] across, ``b`` in [0, depth] from its back
    (the wall it stands against, or away from what it faces) to its front, ``z`` in [0, height] up from its
    base.

    Attributes:
        width, depth, height: the object's box measured along ``a``, ``b`` and ``z`` (metres).
        across_axis, front_axis: the world directions (unit 3-vectors) of ``a`` and ``b``.
        origin: the world point at ``a = b = z = 0``.
        touching: the local faces (front, back, left, right) that touch the room's walls.
    """

    def __init__(self, mesh: _Mesh, atlas: _Atlas, box, back: str, rng: np.random.Generator, touching=()):
        self.mesh, self.atlas, self.rng = mesh, atlas, rng
        x0, y0, z0, x1, y1, z1 = box
        bx, by = _FRONTS[back]
        ax, ay = by, -bx  # a = b turned clockwise: (a, b, z) is right-handed
        self.across_axis, self.front_axis = np.array([ax, ay, 0.0]), np.array([bx, by, 0.0])
        self.origin = np.array([x0 if bx > 0 or ax > 0 else x1, y0 if by > 0 or ay > 0 else y1, z0])
        extent = np.array([x1 - x0, y1 - y0])
        self.width = float(abs(extent @ self.across_axis[:2]))
        self.depth = float(abs(extent @ self.front_axis[:2]))
        self.height = z1 - z0
        self._local_faces = {
            "front": _face_name(self.front_axis),
            "back": _face_name(-self.front_axis),
            "right": _face_name(self.across_axis),
            "left": _face_name(-self.across_axis),
            "top": "+z",
            "bottom": "-z",
        }
        self.touching = {k for k, v in self._local_faces.items() if v in touching}

    def to_world(self, a, b, z) -> np.ndarray:
        return self.origin + a * self.across_axis + b * self.front_axis + np.array([0.0, 0.0, z])

    def box(self, a0, b0, z0, a1, b1, z1, paint: int, faces: dict[str, int] | None = None, skip=("bottom",)) -> None:
        """A box in local coordinates, clamped to the object's box, painted ``paint``; ``faces`` maps local
        face names (front, back, left, right, top, bottom) to textures stretched over those faces."""
        a0, a1 = max(0.0, a0), min(self.width, a1)
        b0, b1 = max(0.0, b0), min(self.depth, b1)
        z0, z1 = max(0.0, z0), min(self.height, z1)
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
        radii = np.abs(ra * self.across_axis[:2] + rb * self.front_axis[:2])
        self.mesh.prism(
            c[:2], radii, self.origin[2] + z0, self.origin[2] + min(z1, self.height), side, top, bottom, sides
        )

    def blob(self, ca, cb, cz, ra, rb, rz, swatch, shades=None) -> None:
        c = self.to_world(ca, cb, cz)
        radii = np.abs(ra * self.across_axis + rb * self.front_axis) + np.array([0.0, 0.0, rz])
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


def _legs(obj: _ObjectFrame, inset: float, size: float, height: float, swatch: int) -> None:
    """Four square legs ``size`` thick, ``inset`` from the corners, from the floor to ``height``."""
    for a in (inset, obj.width - inset - size):
        for b in (inset, obj.depth - inset - size):
            obj.box(a, b, 0.0, a + size, b + size, height, swatch)
