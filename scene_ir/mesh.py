"""Triangle meshes of the IR's shapes, made in one place (the shapes give theirs on demand, like trimesh's primitives).

Every tier that needs triangles (the preview's raster pass, glTF, USD, the light bake) asks the shape for
``shape.mesh(...)`` at the resolution it wants and gets a :class:`ShapeMesh`: positions and normals in the
shape's own *local* frame, triangles, texture coordinates, and the 4×4 ``to_world`` matrix that places the
local frame in the scene (scene units). Formats that can carry a transform (glTF, USD) write the local mesh
under it, exactly; tiers that work in world space take :attr:`ShapeMesh.world`.

Local frames:

* rectangle: the unit square (s, t) ∈ [−1, 1]² in z = 0, mapped onto center + s·u + t·v (``to_world``
  columns u, v, normal, centre: not orthonormal, u and v keep their lengths);
* sphere: the unit sphere, ``to_world`` = translate(centre) · scale(radius);
* disk: the unit disk in z = 0, ``to_world`` columns radius·e1, radius·e2, normal, centre.

numpy only; no renderer or format.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ShapeMesh",
    "unit_sphere",
    "sphere_tessellation_error",
    "disk_tessellation_error",
    "cell_grid",
    "unit_disk",
]


@dataclass(frozen=True)
class ShapeMesh:
    """A shape's triangles in its local frame.

    Attributes
    ----------
    positions
        (N, 3) float64 local vertex positions (for the unit sphere: the float32 values of :func:`unit_sphere`).
    normals
        (N, 3) float64 unit local normals (front side).
    triangles
        (M, 3) uint32, counter-clockwise seen from the normals' side.
    uv
        (N, 2) float64 texture coordinates in [0, 1]² (Mitsuba's and glTF's: v = 0 at the image's first row).
    cells
        (N,) int64 check cell (row · cols + col) of each vertex; 0 for every vertex of an unchecked shape.
    to_world
        (4, 4) float64 matrix taking local points to scene units.
    world, world_normals
        (N, 3) float64 vertex positions (scene units) and unit normals in the scene, computed by the shape
        with its own formulas (``to_world`` applied to :attr:`positions` agrees with ``world`` up to rounding).
    """

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    cells: np.ndarray
    to_world: np.ndarray
    world: np.ndarray
    world_normals: np.ndarray


def unit_sphere(n_lon: int, n_lat: int) -> tuple[np.ndarray, np.ndarray]:
    """UV sphere of radius 1: float32 vertices (exactly on the sphere up to float32) and uint32 triangles (CCW, outward)."""
    lat = np.linspace(0.0, math.pi, n_lat + 1)
    lon = np.linspace(0.0, 2 * math.pi, n_lon + 1)
    th, ph = np.meshgrid(lat, lon, indexing="ij")
    pos = np.stack([np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], axis=-1).reshape(-1, 3)
    idx = []
    w = n_lon + 1
    for i in range(n_lat):
        for j in range(n_lon):
            a, b, c, d = i * w + j, i * w + j + 1, (i + 1) * w + j, (i + 1) * w + j + 1
            if i != 0:
                idx.append((a, c, b))
            if i != n_lat - 1:
                idx.append((b, c, d))
    return pos.astype(np.float32), np.asarray(idx, dtype=np.uint32)


def sphere_tessellation_error(n_lon: int, n_lat: int) -> float:
    """Largest relative radial gap between the tessellated and the true sphere (at face centroids)."""
    pos, tri = unit_sphere(n_lon, n_lat)
    cen = pos[tri].astype(np.float64).mean(axis=1)
    return float(1.0 - np.linalg.norm(cen, axis=1).min())


def disk_tessellation_error(segments: int, rings: int = 1) -> tuple[float, float]:
    """How far :func:`unit_disk` falls short of the disk: (1 − its area / π, the largest gap between the rim's
    chords and the circle as a fraction of the radius, 1 − cos(π/segments))."""
    pos, tri = unit_disk(segments, rings)
    p = pos[tri]
    area = 0.5 * float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())
    return 1.0 - area / math.pi, 1.0 - math.cos(math.pi / segments)


def cell_grid(rows: int, cols: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The unit square as rows × cols cells of k × k sub-quads each, every cell with vertices of its own.

    Returns local (s, t) (N, 2) float64 with (k+1)² vertices per cell (cells row-major, row 0 at t = −1;
    within a cell row-major from its (s0, t0) corner), each vertex's cell index (N,), and triangles
    (M, 3) uint32 counter-clockwise seen from +z. Cells have their own vertices so that a value may
    jump at a check edge.
    """
    a = np.linspace(0, 1, k + 1)
    st = []
    for i in range(rows):
        for j in range(cols):
            s0, s1 = -1 + 2 * j / cols, -1 + 2 * (j + 1) / cols
            t0, t1 = -1 + 2 * i / rows, -1 + 2 * (i + 1) / rows
            ss, tt = np.meshgrid(s0 + (s1 - s0) * a, t0 + (t1 - t0) * a)
            st.append(np.stack([ss.ravel(), tt.ravel()], axis=-1))
    q = np.arange(k)
    y, x = np.meshgrid(q, q, indexing="ij")
    base = (y * (k + 1) + x).ravel()
    quad = np.stack([np.stack([base, base + 1, base + k + 2], 1), np.stack([base, base + k + 2, base + k + 1], 1)], 1)
    quad = quad.reshape(-1, 3)
    per = (k + 1) ** 2
    tri = np.concatenate([quad + m * per for m in range(rows * cols)]).astype(np.uint32)
    cells = np.repeat(np.arange(rows * cols, dtype=np.int64), per)
    return np.concatenate(st), cells, tri


def unit_disk(segments: int, rings: int) -> tuple[np.ndarray, np.ndarray]:
    """The unit disk in z = 0 as ``rings`` concentric rings of ``segments`` quads (the centre a fan).

    Returns local positions (N, 3) float64 — the centre, then ring r = 1..rings at radius r/rings with
    ``segments + 1`` vertices (the seam vertex repeated, for uv) at angles 2πj/segments — and uint32
    triangles counter-clockwise seen from +z. The outer ring lies exactly on the unit circle.
    """
    phi = 2 * math.pi * np.arange(segments + 1) / segments
    pos = [np.zeros((1, 3))]
    for r in range(1, rings + 1):
        rad = r / rings
        pos.append(np.stack([rad * np.cos(phi), rad * np.sin(phi), np.zeros_like(phi)], axis=-1))
    w = segments + 1
    tri = [(0, 1 + j, 2 + j) for j in range(segments)]
    for r in range(1, rings):
        a0, b0 = 1 + (r - 1) * w, 1 + r * w
        for j in range(segments):
            tri += [(a0 + j, b0 + j, b0 + j + 1), (a0 + j, b0 + j + 1, a0 + j + 1)]
    return np.concatenate(pos), np.asarray(tri, dtype=np.uint32)
