"""Pure geometry of the IR shared by every exporter: frames, meshes of rectangles and spheres.

numpy only; no renderer or file format. Conventions: a rectangle's local
frame maps the unit square [−1, 1]² in z = 0 onto center ± u ± v; a camera's
frame looks down −Z with +Y up (glTF, USD, OpenGL).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import SceneError
from .ir import Camera, Rectangle
from .tol import tol

__all__ = [
    "snapped",
    "unit_sphere",
    "sphere_tessellation_error",
    "grid_quads",
    "rect_matrix",
    "camera_matrix",
    "grid_from_cells",
]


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


def grid_quads(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local positions (z = 0), cell index per vertex, and triangles: one 4-vertex quad per check cell."""
    s = -1.0 + 2.0 * np.arange(cols + 1) / cols
    t = -1.0 + 2.0 * np.arange(rows + 1) / rows
    pos, cell, tri = [], [], []
    for i in range(rows):
        for j in range(cols):
            k = len(pos)
            pos += [(s[j], t[i], 0.0), (s[j + 1], t[i], 0.0), (s[j + 1], t[i + 1], 0.0), (s[j], t[i + 1], 0.0)]
            cell += [(i, j)] * 4
            tri += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
    return np.asarray(pos, dtype=np.float32), np.asarray(cell, dtype=np.int64), np.asarray(tri, dtype=np.uint32)


def rect_matrix(r: Rectangle) -> np.ndarray:
    """4×4 world matrix of a rectangle's unit square: columns u, v, n, centre."""
    f = r.frame
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = f.u, f.v, f.normal, f.center
    return m


def camera_matrix(cam: Camera) -> np.ndarray:
    """4×4 camera-to-world matrix in the glTF/USD/OpenGL convention (looks down −Z, +Y up)."""
    right, up, fwd = cam.basis()
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, -fwd, cam.origin
    return m


def grid_from_cells(points: np.ndarray, centres: np.ndarray, values: np.ndarray, where: str) -> np.ndarray:
    """Rebuild a check grid from a unit-square mesh: ``points`` (local s, t in [−1, 1]), each cell's
    (or triangle's) local ``centres`` and its ``values``. Rows and columns are read off the vertex grid."""
    cols = len(np.unique(np.round(points[:, 0], 5))) - 1
    rows = len(np.unique(np.round(points[:, 1], 5))) - 1
    grid = np.full((rows, cols), np.nan)
    j = np.clip(np.floor((centres[:, 0] + 1) / 2 * cols), 0, cols - 1).astype(int)
    i = np.clip(np.floor((centres[:, 1] + 1) / 2 * rows), 0, rows - 1).astype(int)
    grid[i, j] = values
    if np.isnan(grid).any():
        raise SceneError(where, "check grid has cells without faces")
    return grid


def snapped(a) -> tuple[float, float, float]:
    """A 3-vector as floats, with float noise around zero (|x| < ``tol.snap_zero``) cleared to 0."""
    return tuple(0.0 if abs(float(x)) < tol.snap_zero else float(x) for x in a)  # type: ignore[return-value]
