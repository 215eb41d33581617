"""The bake's tessellation: every surface as drawable faces (rectangles front and back, spheres as UV spheres)."""

from __future__ import annotations

import numpy as np

from ..geometry import unit_sphere
from ..ir import Plastic, Rectangle, Scene, Sphere, SphereLight, not_supported
from ..raycast import has_surface
from ..tol import tol
from .faces import BakedFace, BakeSettings

__all__ = ["tessellate"]


def _rect_faces(r: Rectangle, index: int, k: int) -> list[BakedFace]:
    """Front and back face of a rectangle: (k+1)² vertices per check cell, cells in row-major order."""
    grid = r.material.grid
    rows, cols = grid.shape
    n = r.frame.normal
    a = np.linspace(0, 1, k + 1)
    st, probe, rho = [], [], []
    for i in range(rows):
        for j in range(cols):
            s0, s1 = -1 + 2 * j / cols, -1 + 2 * (j + 1) / cols
            t0, t1 = -1 + 2 * i / rows, -1 + 2 * (i + 1) / rows
            ss, tt = np.meshgrid(s0 + (s1 - s0) * a, t0 + (t1 - t0) * a)
            cell = np.stack([ss.ravel(), tt.ravel()], axis=-1)
            # Lighting is probed a hair inside the check cell: a vertex on a seam (a wall
            # meeting a partition) would otherwise see past the other surface.
            centre = np.array([(s0 + s1) / 2, (t0 + t1) / 2])
            st.append(cell)
            probe.append(cell + tol.probe_inset * (centre - cell))
            rho.append(np.full(len(cell), grid[i, j]))
    q = np.arange(k)
    y, x = np.meshgrid(q, q, indexing="ij")
    base = (y * (k + 1) + x).ravel()
    quad = np.stack([np.stack([base, base + 1, base + k + 2], 1), np.stack([base, base + k + 2, base + k + 1], 1)], 1)
    quad = quad.reshape(-1, 3)
    T = np.concatenate([quad + m * (k + 1) ** 2 for m in range(rows * cols)]).astype(np.uint32)
    ST, PR, R = np.concatenate(st), np.concatenate(probe), np.concatenate(rho)
    P, PP = r.world(ST[:, 0], ST[:, 1]), r.world(PR[:, 0], PR[:, 1])
    front = BakedFace(r, index, "diffuse", P, np.tile(n, (len(P), 1)), T, R, ST, PP)
    back_kind = "diffuse" if r.material.two_sided else "black"
    back = BakedFace(r, index, back_kind, P.copy(), np.tile(-n, (len(P), 1)), T[:, ::-1].copy(), R.copy(), ST, PP)
    return [front, back]


def _sphere_face(obj: Sphere | SphereLight, index: int, segments: tuple[int, int]) -> BakedFace:
    """The UV-sphere face of a sphere (diffuse or plastic) or of a sphere light (emitter)."""
    if not isinstance(obj, (Sphere, SphereLight)):
        raise not_supported(obj)
    unit, tri = unit_sphere(*segments)
    unit = unit.astype(np.float64)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    pos = obj.point_at(unit)
    if isinstance(obj, SphereLight):
        return BakedFace(obj, index, "emitter", pos, unit, tri, np.full(len(pos), obj.radiance))
    mat = obj.material
    if isinstance(mat, Plastic):
        return BakedFace(obj, index, "plastic", pos, unit, tri, np.full(len(pos), mat.diffuse_reflectance))
    return BakedFace(obj, index, "diffuse", pos, unit, tri, np.full(len(pos), mat.reflectance))


def tessellate(scene: Scene, settings: BakeSettings) -> list[BakedFace]:
    """Every surface's faces, in scene order (light not yet computed); point and directional lights have none."""
    faces: list[BakedFace] = []
    for k, obj in enumerate(scene.objects, start=1):
        if not has_surface(obj):
            continue
        if isinstance(obj, Rectangle):
            faces.extend(_rect_faces(obj, k, settings.subdiv))
        else:
            faces.append(_sphere_face(obj, k, settings.sphere_segments))
    return faces
