"""Triangles → IR shapes: planar rectangles (one or many per mesh), flat disks and tessellated spheres.

Pure numpy. Every function returns what it found or raises :class:`Refused` with the reason, which
the caller prefixes with the mesh's label.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..tol import tol

__all__ = [
    "Refused",
    "RectFit",
    "SphereFit",
    "DiskFit",
    "weld",
    "planar_parts",
    "rectangle_of",
    "fit_sphere",
    "fit_disk",
]


class Refused(Exception):
    """The geometry (or material) cannot be modelled; ``str()`` says why, without the object's label."""


@dataclass(frozen=True)
class RectFit:
    """A parallelogram tiled exactly by some of a mesh's triangles: its corners (CCW about ``normal``), in the
    coordinates the mesh was given in (world, or the node's own frame); whether its angles are right is checked
    in world space by the caller."""

    corners: np.ndarray  # (4, 3) float64
    normal: np.ndarray  # (3,) unit
    triangles: np.ndarray  # indices into the mesh's triangle list


@dataclass(frozen=True)
class SphereFit:
    """A sphere fitted to a closed tessellation: centre, radius and how far the facets are from it."""

    center: np.ndarray
    radius: float
    vertex_error: float  # largest |‖p − c‖ − r| / r over the vertices
    facet_gap: float  # largest (r − ‖centroid − c‖) / r over the faces: the silhouette error
    volume_error: float  # 1 − V(mesh) / V(sphere)
    triangles: int


@dataclass(frozen=True)
class DiskFit:
    """A flat disk fitted to a polygon mesh (a fan or rings): centre, unit normal (the front side), the radius
    through the rim's vertices, and how far the mesh is from the disk."""

    center: np.ndarray
    normal: np.ndarray
    radius: float
    rim_error: float  # largest |‖p − c‖ − r| / r over the rim's vertices
    edge_gap: float  # largest (r − distance of a rim edge's midpoint from c) / r: the rim's chords inside the circle
    area_error: float  # 1 − A(mesh) / (π r²)
    rim: int  # how many vertices the rim has


def weld(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices that coincide (UV and normal seams split them): (vertex → welded id, welded positions)."""
    extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
    q = max(extent, tol.tiny) * tol.import_weld
    # keys relative to the lowest corner: at most extent / q ≈ 1 / tol.import_weld, so they fit an int64
    # whatever the coordinates' magnitude
    lo = positions.min(axis=0) if len(positions) else 0.0
    keys = np.round((positions - lo) / q).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return inverse.reshape(-1), positions[first]


def _tri_geometry(pos: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cr = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        normal = cr / (2 * area[:, None])
    return area, normal


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def planar_parts(pos: np.ndarray, tri: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Split a mesh into edge-connected parts of coplanar, equally facing triangles.

    Returns the parts (arrays of triangle indices, in order of first appearance), and each triangle's area and
    unit normal. Triangles of zero area (up to float rounding) are dropped: they cover nothing.
    """
    area, normal = _tri_geometry(pos, tri)
    edge = np.max([np.linalg.norm(pos[tri[:, k]] - pos[tri[:, (k + 1) % 3]], axis=1) for k in range(3)], axis=0)
    keep = np.flatnonzero(area > 1e-12 * edge**2)
    wid, _ = weld(pos)
    parent = np.arange(len(tri))
    edges: dict[tuple[int, int], int] = {}
    for t in keep:
        a, b, c = (int(wid[k]) for k in tri[t])
        for e in ((a, b), (b, c), (c, a)):
            key = (min(e), max(e))
            other = edges.setdefault(key, int(t))
            if other != t and float(normal[t] @ normal[other]) > 1.0 - tol.import_coplanar:
                ra, rb = _find(parent, int(t)), _find(parent, other)
                parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([_find(parent, int(t)) for t in keep], dtype=np.int64)
    parts = [keep[roots == r] for r in dict.fromkeys(roots.tolist())]
    return parts, area, normal


def _hull(p2: np.ndarray) -> np.ndarray:
    """Indices of the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain), collinear points dropped."""
    order = np.lexsort((p2[:, 1], p2[:, 0]))
    scale = float(np.ptp(p2, axis=0).max()) or 1.0

    def cross(o: int, a: int, b: int) -> float:
        return float((p2[a, 0] - p2[o, 0]) * (p2[b, 1] - p2[o, 1]) - (p2[a, 1] - p2[o, 1]) * (p2[b, 0] - p2[o, 0]))

    def chain(idx) -> list[int]:
        out: list[int] = []
        for i in idx:
            while len(out) >= 2 and cross(out[-2], out[-1], i) <= tol.import_planar * scale**2:
                out.pop()
            out.append(int(i))
        return out

    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=np.int64)


def rectangle_of(pos: np.ndarray, tri: np.ndarray, part: np.ndarray, area: np.ndarray, normal: np.ndarray) -> RectFit:
    """The rectangle that the triangles ``part`` tile exactly (no gaps, no overlaps), or :class:`Refused`."""
    n = (area[part, None] * normal[part]).sum(axis=0)
    n /= np.linalg.norm(n)
    verts = np.unique(tri[part].reshape(-1))
    p = pos[verts]
    size = float(np.ptp(p, axis=0).max())
    off = float(np.abs((p - p.mean(axis=0)) @ n).max())
    if off > tol.import_planar * size:
        raise Refused(f"is not planar (a vertex lies {off:.3g} off the plane of the others)")
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    p2 = np.stack([(p - p[0]) @ e1, (p - p[0]) @ e2], axis=1)
    hull = _hull(p2)
    what = f"{len(part)}-triangle planar polygon"
    if len(hull) != 4:
        raise Refused(f"is a {what} with {len(hull)} corners, not a rectangle")
    c = p[hull]
    a, b = c[1] - c[0], c[3] - c[0]
    la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if np.linalg.norm(c[2] - c[1] - b) > tol.import_perpendicular * max(la, lb):
        raise Refused(f"is a {what} with 4 corners that is not a parallelogram (so not a rectangle)")
    covered, outline = float(area[part].sum()), float(np.linalg.norm(np.cross(a, b)))
    if abs(covered - outline) > tol.import_area * outline:
        raise Refused(
            f"is a {what} whose triangles cover {covered:.6g} of its outline's {outline:.6g} (holes or overlaps)"
        )
    return RectFit(corners=c, normal=n, triangles=part)


def unnoised(x: float) -> float:
    """``x`` with the solver's last-bits noise removed: its 12-digit rounding when that is within 8 ulp.

    The least-squares solve of an exact sphere returns its radius or centre to a few ulp, and which few
    depends on the CPU's BLAS (0.5 came back as 0.49999999999999994 on one machine and 0.5 on another).
    A value that is a short decimal up to that noise is read as that decimal; any other value is kept.
    """
    short = float(f"{x:.12g}")
    return short if abs(short - x) <= 8 * np.spacing(abs(x)) else float(x)


def fit_sphere(pos: np.ndarray, tri: np.ndarray) -> SphereFit:
    """Least-squares sphere through a closed, outward-facing tessellation, with its errors; or :class:`Refused`."""
    _, p = weld(pos)
    if len(p) < 4:
        raise Refused("has fewer than 4 distinct vertices")
    m = p.mean(axis=0)
    q = p - m
    A = np.c_[2 * q, np.ones(len(q))]
    sol, *_ = np.linalg.lstsq(A, (q**2).sum(axis=1), rcond=None)
    center = np.array([unnoised(x) for x in sol[:3] + m])
    radius = unnoised(float(np.sqrt(max(sol[3] + sol[:3] @ sol[:3], 0.0))))
    if not radius > 0:
        raise Refused("has no sphere through its vertices")
    dev = float(np.abs(np.linalg.norm(p - center, axis=1) - radius).max()) / radius
    if dev > tol.import_sphere_vertex:
        raise Refused(f"has vertices up to {dev:.3g} of the radius off the best-fit sphere")
    a, b, c = (pos[tri[:, k]] - center for k in range(3))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", a, c) * lb
    den += np.einsum("ij,ij->i", b, c) * la
    solid = float((2 * np.arctan2(num, den)).sum())
    if abs(solid - 4 * np.pi) > tol.import_closed * 4 * np.pi:
        side = (
            "faces inward"
            if solid < 0
            else f"does not close around its centre (covers {solid / (4 * np.pi):.3g} of it)"
        )
        raise Refused(f"lies on a sphere but {side}")
    gap = float(1.0 - np.linalg.norm((a + b + c) / 3.0, axis=1).min() / radius)
    if gap > tol.import_sphere_facets:
        raise Refused(f"is too coarse a sphere: its facets lie up to {gap:.1%} of the radius inside it")
    volume = float(num.sum()) / 6.0
    return SphereFit(center, radius, dev, gap, 1.0 - volume / (4.0 / 3.0 * np.pi * radius**3), len(tri))


def _rim(wid: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Welded vertex pairs of the edges that only one triangle has (the boundary), (E, 2)."""
    e = np.sort(np.concatenate([wid[tri][:, [0, 1]], wid[tri][:, [1, 2]], wid[tri][:, [2, 0]]]), axis=1)
    edges, count = np.unique(e, axis=0, return_counts=True)
    return edges[count == 1]


def _circle(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares circle through 2-D points: (centre (2,), radius)."""
    A = np.c_[2 * xy, np.ones(len(xy))]
    sol, *_ = np.linalg.lstsq(A, (xy**2).sum(axis=1), rcond=None)
    return sol[:2], float(np.sqrt(max(sol[2] + sol[:2] @ sol[:2], 0.0)))


def fit_disk(pos: np.ndarray, tri: np.ndarray) -> DiskFit:
    """The flat disk a planar polygon mesh tiles: one flat piece with one boundary whose vertices all lie on one
    circle (least squares in the plane), triangles covering the rim's polygon without holes or overlaps, and the
    rim's chords within ``tol.import_sphere_facets`` of the circle; or :class:`Refused`."""
    parts, area, normal = planar_parts(pos, tri)
    if len(parts) != 1:
        raise Refused(f"is not one flat piece ({len(parts)} planar parts)")
    part = parts[0]
    n = (area[part, None] * normal[part]).sum(axis=0)
    n /= np.linalg.norm(n)
    wid, p = weld(pos)
    used = np.unique(wid[tri[part]])
    size = float(np.ptp(p[used], axis=0).max())
    off = float(np.abs((p[used] - p[used].mean(axis=0)) @ n).max())
    if off > tol.import_planar * size:
        raise Refused(f"is not planar (a vertex lies {off:.3g} off the plane of the others)")
    edges = _rim(wid, tri[part])
    rim = np.unique(edges)
    if len(rim) < 3 or len(edges) != len(rim):
        raise Refused("is a flat mesh whose boundary is not one loop (a disk has one rim)")
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    o = p[used].mean(axis=0)
    c2, r = _circle(np.stack([(p[rim] - o) @ e1, (p[rim] - o) @ e2], axis=1))
    center = np.array([unnoised(x) for x in o + c2[0] * e1 + c2[1] * e2])
    radius = unnoised(r)
    dev = float(np.abs(np.linalg.norm(p[rim] - center, axis=1) - radius).max()) / radius
    what = f"flat polygon with {len(rim)} rim vertices"
    if dev > tol.import_sphere_vertex:
        raise Refused(f"is a {what} that lie up to {dev:.3g} of the radius off one circle (not a disk)")
    mids = np.linalg.norm((p[edges[:, 0]] + p[edges[:, 1]]) / 2 - center, axis=1)
    gap = float(1.0 - mids.min() / radius)
    if gap > tol.import_sphere_facets:
        raise Refused(f"is too coarse a disk: the {what} has chords up to {gap:.1%} of the radius inside its circle")
    ang = np.sort(np.arctan2((p[rim] - center) @ e2, (p[rim] - center) @ e1))
    polygon = 0.5 * radius**2 * float(np.sin(np.diff(np.r_[ang, ang[0] + 2 * np.pi])).sum())
    covered = float(area[part].sum())
    if abs(covered - polygon) > tol.import_area * polygon:
        raise Refused(f"is a {what} whose triangles cover {covered:.6g} of its rim's {polygon:.6g} (holes or overlaps)")
    return DiskFit(center, n, radius, dev, gap, 1.0 - covered / (np.pi * radius**2), len(rim))
