"""Flat-shaded polygon meshes (quads, boxes, prisms, blobs) with swatch uvs, turned into pybullet's arrays."""

from __future__ import annotations

import numpy as np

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
