"""A rectangle's frame and its reflectance: check grids from textures or vertex colours, exactly.

A texture is read through the rectangle's texture coordinates: they must be one affine map of the
rectangle whose axes follow its edges, and its edges must fall on texel boundaries. The texels it
covers must form a grid of uniform cells of k×k′ texels (k found from where texel values change);
each cell becomes one IR check, decoded per channel as the file says (sRGB or linear codes) and multiplied by
the material's factor. Grids are linear RGB, (rows, cols, 3); a cell whose channels agree becomes a grey check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..images import srgb_decode
from ..tol import tol
from .shapes import RectFit, Refused
from .source import Texture

__all__ = ["RectFrame", "rect_frame", "grid_from_texture", "grid_from_colours", "grey"]


@dataclass(frozen=True)
class RectFrame:
    """A rectangle's centre and half-edges in the coordinates its mesh was given in (``center``, ``u``, ``v``:
    world, or the node's own frame), the same in world space (``world``), and the affine map (s, t, 1) →
    texture coordinates (3×2), if the mesh has them."""

    center: np.ndarray
    u: np.ndarray
    v: np.ndarray
    uv_map: np.ndarray | None
    world: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def local(self, p: np.ndarray) -> np.ndarray:
        """Local (s, t) ∈ [−1, 1]² of points: ((p − c)·u/|u|², (p − c)·v/|v|²)."""
        q = np.asarray(p, dtype=np.float64) - self.center
        return np.stack([q @ self.u / (self.u @ self.u), q @ self.v / (self.v @ self.v)], axis=-1)


def grey(rgb, what: str) -> float:
    """The common value of a grey colour's channels, or :class:`Refused` naming ``what``."""
    r, g, b = (float(x) for x in rgb[:3])
    if max(abs(r - g), abs(g - b)) > tol.import_grey * max(abs(r), abs(g), abs(b), tol.tiny):
        raise Refused(f"{what} is not grey ({r:.6g}, {g:.6g}, {b:.6g}): scene-ir reads a grey value here")
    return r


def _affine_uv(frame_st: np.ndarray, uv: np.ndarray) -> np.ndarray:
    A = np.c_[frame_st, np.ones(len(frame_st))]
    M, *_ = np.linalg.lstsq(A, uv, rcond=None)
    off = float(np.abs(A @ M - uv).max())
    if off > tol.import_uv:
        raise Refused(f"texture coordinates are not one affine map of the rectangle (off by {off:.3g})")
    return M


def _choose_u(cands: list[np.ndarray], world: list[np.ndarray], uv_map: np.ndarray | None, local_frame: bool) -> int:
    """Which of the edge directions +a, +b, −a, −b becomes u (see :func:`rect_frame`)."""
    if uv_map is not None:
        return int(np.argmax([uv_map[0, 0], uv_map[1, 0], -uv_map[0, 0], -uv_map[1, 0]]))
    if local_frame:
        unit = [d / np.linalg.norm(d) for d in cands]
        best = int(np.argmax([float(d[0]) for d in unit]))
        if float(unit[best][0]) > 1.0 - tol.import_perpendicular:
            return best
    return int(np.argmax([float(d @ (1.0, 1e-3, 1e-6)) / float(np.linalg.norm(d)) for d in world]))


def rect_frame(
    fit: RectFit, pos: np.ndarray, tri: np.ndarray, uvs: np.ndarray | None, matrix: np.ndarray | None = None
) -> RectFrame:
    """The IR frame of a rectangle found in ``pos`` (world points, or the node's own points with ``matrix``
    mapping them to world).

    u is chosen among the edge directions: along increasing image x when the mesh has texture coordinates;
    else along the node's local +x axis when an edge follows it (``matrix`` given); else the edge closest to
    world +x (then +y, +z). Its corners must be right angles in world space (:class:`Refused` otherwise);
    the tiny shear float32 corners carry is removed: v is made exactly perpendicular to u."""
    c = fit.corners
    lin = np.eye(3) if matrix is None else matrix[:3, :3]
    shift = np.zeros(3) if matrix is None else matrix[:3, 3]
    center = c.mean(axis=0)
    a, b = c[1] - c[0], c[3] - c[0]
    aw, bw = lin @ a, lin @ b
    cos = float(aw @ bw) / float(np.linalg.norm(aw) * np.linalg.norm(bw))
    if abs(cos) > tol.import_perpendicular:
        angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        raise Refused(f"is a {len(fit.triangles)}-triangle planar quad with corners at {angle:.6g}° (not a rectangle)")
    verts = np.unique(tri[fit.triangles].reshape(-1))
    uv_map = None
    if uvs is not None:
        uv_map = _affine_uv(RectFrame(center, a / 2, b / 2, None).local(pos[verts]), uvs[verts])
    k = _choose_u([a, b, -a, -b], [aw, bw, -aw, -bw], uv_map, matrix is not None)
    u = [a, b, -a, -b][k] / 2.0
    v = [b, a, -b, -a][k] / 2.0
    n = np.cross(aw, bw)
    n /= np.linalg.norm(n)
    uw = lin @ u
    vw = np.cross(n, uw / np.linalg.norm(uw)) * np.linalg.norm(lin @ v)
    if float(np.cross(lin @ u, lin @ v) @ n) < 0:  # keep u × v on the front side
        v = -v
    frame = RectFrame(center, u, v, None)
    if uvs is not None:
        uv_map = _affine_uv(frame.local(pos[verts]), uvs[verts])
    return RectFrame(center, u, v, uv_map, (lin @ center + shift, uw, vw))


def _axis_texels(M: np.ndarray, tex: Texture) -> tuple[np.ndarray, np.ndarray, bool]:
    """Texel (row, col) index of the centre of every texel step along s and t, and whether s runs along y."""
    H, W = tex.codes.shape[:2]
    J = M[:2] * np.array([W, H])  # rows: d/ds, d/dt of (X, Y) in texels
    swap = abs(J[0, 0]) < abs(J[0, 1])
    ax_s, ax_t = (1, 0) if swap else (0, 1)
    drift = 2 * max(abs(J[0, ax_t]), abs(J[1, ax_s]))
    if drift > tol.import_uv * max(H, W) + 1e-3:
        raise Refused(f"texture '{tex.name}' is rotated against the rectangle's edges (by {drift:.3g} texels)")
    out = []
    for row, ax in ((0, ax_s), (1, ax_t)):
        span = 2 * abs(J[row, ax])
        start = M[2, ax] * (W if ax == 0 else H) - abs(J[row, ax])
        n = round(span)
        if n < 1 or abs(span - n) > 1e-3 or abs(start - round(start)) > 1e-3:
            raise Refused(
                f"texture '{tex.name}': the rectangle's edges do not fall on texel boundaries "
                f"(it spans {span:.6g} texels from texel {start:.6g})"
            )
        steps = -1 + (2 * np.arange(n) + 1) / n
        coord = (M[2, ax] + M[row, ax] * steps) * (W if ax == 0 else H)
        out.append(np.floor(coord).astype(np.int64))
    return out[0], out[1], swap


def _wrap(idx: np.ndarray, size: int, mode: str, name: str) -> np.ndarray:
    if mode == "repeat":
        return np.mod(idx, size)
    if idx.min() < 0 or idx.max() >= size:
        if mode == "clamp":
            return np.clip(idx, 0, size - 1)
        raise Refused(f"texture '{name}': coordinates leave the image under wrap mode {mode!r}")
    return idx


def _block_size(T: np.ndarray, axis: int) -> int:
    """Texels per cell along ``axis``: the gcd of the gaps between positions where most lines change value."""
    n = T.shape[axis]
    diff = np.any(np.diff(T, axis=axis) != 0, axis=-1)  # (…, n − 1) along axis
    frac = diff.mean(axis=1 - axis)
    bounds = [0] + [int(i) + 1 for i in np.flatnonzero(frac >= 0.5)] + [n]
    return math.gcd(*np.diff(bounds).tolist())


def grid_from_texture(frame: RectFrame, tex: Texture, approximate: bool) -> tuple[np.ndarray, dict, list[str]]:
    """The check grid (rows along v, cols along u, RGB: (rows, cols, 3); codes decoded per channel, before the
    material factor), a description, and the approximations made (filtering)."""
    if frame.uv_map is None:
        raise Refused(f"has texture '{tex.name}' but no texture coordinates")
    si, ti, swap = _axis_texels(frame.uv_map, tex)
    H, W = tex.codes.shape[:2]
    cols_idx = _wrap(si, H if swap else W, tex.wrap[1 if swap else 0], tex.name)
    rows_idx = _wrap(ti, W if swap else H, tex.wrap[0 if swap else 1], tex.name)
    codes = tex.codes[..., :3] if tex.codes.shape[-1] >= 3 else tex.codes[..., :1]
    T = codes[np.ix_(cols_idx, rows_idx)].transpose(1, 0, 2) if swap else codes[np.ix_(rows_idx, cols_idx)]
    ks, kt = _block_size(T, 1), _block_size(T, 0)
    rows, cols = T.shape[0] // kt, T.shape[1] // ks
    blocks = T.reshape(rows, kt, cols, ks, T.shape[2])
    first = blocks[:, :1, :, :1]
    bad = np.argwhere(np.any(blocks != first, axis=(1, 3, 4)))
    if len(bad):
        i, j = (int(x) for x in bad[0])
        raise Refused(
            f"texture '{tex.name}' is not a grid of uniform cells: cell (row {i}, column {j}) of its {rows}x{cols} "
            f"grid of {kt}x{ks}-texel cells has texels that differ"
        )
    cell = first[:, 0, :, 0].astype(np.float64)
    cell = np.repeat(cell, 3, axis=-1) if cell.shape[-1] == 1 else cell
    value = cell / tex.max_code
    value = srgb_decode(value) if tex.encoding == "srgb" else value
    value = value * np.asarray(tex.scale, dtype=np.float64) + np.asarray(tex.bias, dtype=np.float64)
    notes = []
    if not tex.nearest:
        k = min(ks, kt)
        if k < 2 and not approximate:
            raise Refused(
                f"texture '{tex.name}' is filtered bilinearly with one texel per cell, so it shows gradients, not "
                "checks: give its sampler nearest filtering (or import with --approximate)"
            )
        frac = 1 - (1 - 1 / ks) * (1 - 1 / kt)
        notes.append(
            f"texture '{tex.name}' is filtered (bilinear or unspecified): read as sharp cells; a filtering renderer "
            f"blends each cell's outer half texel with its neighbours ({frac:.0%} of its area)"
        )
    info = {"image": tex.name, "rows": rows, "cols": cols, "texels_per_cell": [kt, ks], "encoding": tex.encoding}
    return value, info, notes


def grid_from_colours(frame: RectFrame, pos: np.ndarray, tri: np.ndarray, colours: np.ndarray) -> np.ndarray:
    """The check grid (rows, cols, 3) of a rectangle whose faces carry constant linear vertex colours (one or more
    faces per cell)."""
    tc = colours[tri]
    if np.abs(tc - tc[:, :1]).max() > tol.import_grey * max(float(np.abs(tc).max()), tol.tiny):
        raise Refused("vertex colours vary across a face (scene-ir reads one colour per check cell)")
    val = tc[:, 0, :3].astype(np.float64)
    st = frame.local(pos)
    lines = [np.unique(np.round(st[np.unique(tri), k], 6)) for k in (0, 1)]
    counts = []
    for k, ln in enumerate(lines):
        gaps = np.diff(ln)
        if ln[0] != -1 or ln[-1] != 1 or np.ptp(gaps) > 1e-5:
            raise Refused(f"vertex-coloured cells are of unequal size along {'uv'[k]}")
        counts.append(len(gaps))
    cols, rows = counts
    cen = st[tri].mean(axis=1)
    j = np.clip(np.floor((cen[:, 0] + 1) / 2 * cols), 0, cols - 1).astype(int)
    i = np.clip(np.floor((cen[:, 1] + 1) / 2 * rows), 0, rows - 1).astype(int)
    grid = np.full((rows, cols, 3), np.nan)
    for a, b, x in zip(i, j, val, strict=True):
        if not np.isnan(grid[a, b, 0]) and np.abs(grid[a, b] - x).max() > tol.import_grey * max(
            float(np.abs(x).max()), tol.tiny
        ):
            raise Refused(f"faces of cell (row {a}, column {b}) have different vertex colours")
        grid[a, b] = x
    if np.isnan(grid).any():
        raise Refused("vertex-coloured faces do not cover every cell of their grid")
    return grid
