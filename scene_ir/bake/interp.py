"""The bake's interpolation grids: per-vertex values at surface points, gather-patch values at vertices.

Rectangles: sub-quad grids per check cell (local (s, t) ∈ [−1, 1]²) and gather-patch grids over the
rectangle; spheres: the UV sphere's (latitude, longitude) vertex grid; disks: polar (ring, sector) grids
in the disk's local (s, t), in units of its radius. numpy only.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "disk_lookup",
    "disk_patch_index",
    "disk_patches",
    "patch_bilinear",
    "patch_grid",
    "polar",
    "polar_patch_values",
    "rect_lookup",
    "sphere_lookup",
]


def rect_lookup(values: np.ndarray, st: np.ndarray, cells: tuple[int, int], k: int) -> np.ndarray:
    """Bilinear interpolation of per-vertex ``values`` inside the sub-quad that holds each local (s, t).

    ``cells``: (rows, cols) of the check grid; ``k``: sub-quads per check edge (:func:`scene_ir.mesh.cell_grid`).
    """
    rows, cols = cells
    fs, ft = (st[:, 0] + 1) / 2 * cols, (st[:, 1] + 1) / 2 * rows
    j, i = np.clip(np.floor(fs), 0, cols - 1).astype(int), np.clip(np.floor(ft), 0, rows - 1).astype(int)
    xs, ys = (fs - j) * k, (ft - i) * k
    x0, y0 = np.clip(np.floor(xs), 0, k - 1).astype(int), np.clip(np.floor(ys), 0, k - 1).astype(int)
    fx, fy = np.clip(xs - x0, 0, 1), np.clip(ys - y0, 0, 1)
    v00 = (i * cols + j) * (k + 1) ** 2 + y0 * (k + 1) + x0
    return (
        values[v00] * (1 - fx) * (1 - fy)
        + values[v00 + 1] * fx * (1 - fy)
        + values[v00 + k + 1] * (1 - fx) * fy
        + values[v00 + k + 2] * fx * fy
    )


def sphere_lookup(values: np.ndarray, dirs: np.ndarray, segments: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation over the UV sphere's (latitude, longitude) vertex grid at unit directions."""
    n_lon, n_lat = segments
    th = np.arccos(np.clip(dirs[:, 1], -1, 1)) / math.pi * n_lat
    ph = np.mod(np.arctan2(-dirs[:, 2], dirs[:, 0]), 2 * math.pi) / (2 * math.pi) * n_lon
    i0, j0 = np.clip(np.floor(th), 0, n_lat - 1).astype(int), np.clip(np.floor(ph), 0, n_lon - 1).astype(int)
    fi, fj = th - i0, ph - j0
    w = n_lon + 1
    v = values
    return (
        v[i0 * w + j0] * (1 - fi) * (1 - fj)
        + v[i0 * w + j0 + 1] * (1 - fi) * fj
        + v[(i0 + 1) * w + j0] * fi * (1 - fj)
        + v[(i0 + 1) * w + j0 + 1] * fi * fj
    )


def patch_grid(cells: tuple[int, int], per_check: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Local (s, t) centres of a rectangle's gather patches, row-major, and the patch grid's (rows, cols)."""
    rows, cols = cells
    R, C = rows * per_check, cols * per_check
    ss, tt = np.meshgrid(-1 + (2 * np.arange(C) + 1) / C, -1 + (2 * np.arange(R) + 1) / R)
    return np.stack([ss.ravel(), tt.ravel()], axis=-1), (R, C)


def patch_bilinear(grid: np.ndarray, st: np.ndarray, cells: tuple[int, int]) -> np.ndarray:
    """Sample a (R, C) grid of patch values (cell centres over [−1, 1]²) at local coordinates ``st``.

    Interpolation stays inside each point's own check cell (``cells`` = rows, cols of the check grid).
    """
    R, C = grid.shape
    rows, cols = cells
    gy, gx = R // rows, C // cols
    ci = np.clip(np.floor((st[:, 1] + 1) / 2 * rows), 0, rows - 1).astype(int)
    cj = np.clip(np.floor((st[:, 0] + 1) / 2 * cols), 0, cols - 1).astype(int)
    x = np.clip((st[:, 0] + 1) / 2 * C - 0.5, cj * gx, cj * gx + gx - 1)
    y = np.clip((st[:, 1] + 1) / 2 * R - 0.5, ci * gy, ci * gy + gy - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, cj * gx + gx - 1), np.minimum(y0 + 1, ci * gy + gy - 1)
    fx, fy = x - x0, y - y0
    return (
        grid[y0, x0] * (1 - fx) * (1 - fy)
        + grid[y0, x1] * fx * (1 - fy)
        + grid[y1, x0] * (1 - fx) * fy
        + grid[y1, x1] * fx * fy
    )


# --------------------------------------------------------------------------- disks


def polar(st: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(radius, angle in [0, 2π)) of local disk coordinates ``st`` (N, 2) (radius in units of the disk's)."""
    return np.hypot(st[:, 0], st[:, 1]), np.mod(np.arctan2(st[:, 1], st[:, 0]), 2 * math.pi)


def disk_lookup(values: np.ndarray, st: np.ndarray, segments: int, rings: int) -> np.ndarray:
    """Bilinear interpolation in (radius, angle) of per-vertex ``values`` of :func:`scene_ir.mesh.unit_disk`.

    The vertex of ring i (1..rings, radius i/rings) and angle step j (0..segments, the seam repeated) is
    1 + (i − 1)(segments + 1) + j; ring 0 is the centre vertex 0 at every angle.
    """
    r, phi = polar(st)
    x, y = r * rings, phi / (2 * math.pi) * segments
    i0, j0 = np.clip(np.floor(x), 0, rings - 1).astype(int), np.clip(np.floor(y), 0, segments - 1).astype(int)
    fr, fj = np.clip(x - i0, 0, 1), np.clip(y - j0, 0, 1)

    def vertex(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return np.where(i == 0, 0, 1 + (i - 1) * (segments + 1) + j)

    inner = values[vertex(i0, j0)] * (1 - fj) + values[vertex(i0, j0 + 1)] * fj
    outer = values[vertex(i0 + 1, j0)] * (1 - fj) + values[vertex(i0 + 1, j0 + 1)] * fj
    return inner * (1 - fr) + outer * fr


def disk_patches(per_check: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Local (s, t) centres of a disk's gather patches and the patch grid's (rings, sectors).

    ``per_check`` equal-area rings (boundaries at radius √(i/rings)) of 4·``per_check`` sectors each,
    ring-major; each patch's centre lies at its ring's mid-area radius √((i + ½)/rings) and mid angle.
    """
    R, S = per_check, 4 * per_check
    rad = np.sqrt((np.arange(R) + 0.5) / R)
    phi = (np.arange(S) + 0.5) * 2 * math.pi / S
    rr, pp = np.meshgrid(rad, phi, indexing="ij")
    return np.stack([(rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel()], axis=-1), (R, S)


def disk_patch_index(st: np.ndarray, grid: tuple[int, int]) -> np.ndarray:
    """Index (ring · sectors + sector) of the gather patch of :func:`disk_patches` that holds each local (s, t)."""
    R, S = grid
    r, phi = polar(st)
    ring = np.clip(np.floor(r * r * R), 0, R - 1).astype(int)
    sector = np.clip(np.floor(phi / (2 * math.pi) * S), 0, S - 1).astype(int)
    return ring * S + sector


def polar_patch_values(values: np.ndarray, st: np.ndarray) -> np.ndarray:
    """Disk patch values (rings, sectors) interpolated at local (s, t): bilinear in (radius, angle) between the
    patch centres, the angle periodic; inside the first ring's centres towards the ring's mean at the centre."""
    R, S = values.shape
    nodes = np.concatenate([[0.0], np.sqrt((np.arange(R) + 0.5) / R)])
    V = np.vstack([np.full(S, values[0].mean()), values])
    r, phi = polar(st)
    i = np.clip(np.searchsorted(nodes, r, side="right") - 1, 0, R - 1)
    fr = np.clip((r - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0, 1.0)
    y = phi / (2 * math.pi) * S - 0.5
    j0 = np.floor(y).astype(int)
    fj = y - j0
    j0, j1 = j0 % S, (j0 + 1) % S
    inner = V[i, j0] * (1 - fj) + V[i, j1] * fj
    outer = V[i + 1, j0] * (1 - fj) + V[i + 1, j1] * fj
    return inner * (1 - fr) + outer * fr
