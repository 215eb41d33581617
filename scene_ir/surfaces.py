"""Ray geometry of the IR's surfaces, on the shapes themselves: every formula written once.

:class:`RectangleGeometry` is mixed into :class:`scene_ir.ir.Rectangle` and
:class:`SphereGeometry` into :class:`scene_ir.ir.Sphere` and
:class:`scene_ir.lights.SphereLight`. Every object with a surface then has

* ``frame``: its geometry as read-only float64 arrays, computed once per object;
* ``intersect(o, d)``: distance to the surface along rays, ``inf`` where they miss
  (back faces count);
* ``intersect_bundle(o, d)``: the same for K rays from each of P origins, with
  every per-origin term computed once per origin (about twice as fast);
* ``hit_distance(o, d)``: distance along rays known to meet the surface (a
  rasterizer saw it there), with no bounds test;
* ``normal_at(points)``: unit geometric front normals;
* ``corners``: corners of a bounding box (a rectangle's own four corners).

Rectangles add local coordinates: ``local`` (world → (s, t)), ``world``
((s, t) → world) and ``cell_of`` (which cell of a rows × cols grid). Spheres
add ``point_at`` (unit directions → surface points).

Lengths are in scene units; ray origins are (..., 3) or (3,), directions are
unit vectors (..., 3). The float64 operations, and their order, are exactly
those the ray caster, the bake and the preview have always used, so id maps,
bakes and previews do not change by a bit. That is why the three distances
are three methods: they mean the same, but round differently (the bundle
solves for a rectangle's (s, t) from per-origin terms; the preview's sphere
distance takes its dot products with ``@``, the ray caster's with
``einsum``, and the two differ in the last bit for about half of all
3-vectors).

Objects without a surface (point and directional lights) have none of this;
:func:`scene_ir.raycast.has_surface` tells them apart and refuses unknown types.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .irbase import cached
from .mesh import ShapeMesh, cell_grid, unit_disk, unit_sphere
from .tol import tol

__all__ = [
    "grid_cell",
    "DiskFrame",
    "DiskGeometry",
    "RectangleFrame",
    "RectangleGeometry",
    "SphereFrame",
    "SphereGeometry",
]

#: Local coordinates of a rectangle's corners, counter-clockwise seen from the front: (−1, −1), (1, −1), (1, 1), (−1, 1).
_CORNER_S = np.array([-1.0, 1.0, 1.0, -1.0])
_CORNER_T = np.array([-1.0, -1.0, 1.0, 1.0])
#: The eight corners of the cube [−1, 1]³.
_CUBE = np.array([(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])


def _readonly(values: Sequence[float] | np.ndarray) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)
    arr.setflags(write=False)
    return arr


class RectangleFrame:
    """A rectangle's geometry in float64 (scene units), read-only.

    ``center``, half-edges ``u`` and ``v`` and the unit front ``normal`` (3,);
    ``uu`` = u·u and ``vv`` = v·v; ``u_dual`` = u/(u·u) and ``v_dual`` = v/(v·v),
    so that s = (p − center)·u_dual.
    """

    __slots__ = ("center", "u", "v", "normal", "uu", "vv", "u_dual", "v_dual")

    def __init__(self, center: Sequence[float], u: Sequence[float], v: Sequence[float], normal: Sequence[float]):
        self.center, self.u, self.v, self.normal = (_readonly(a) for a in (center, u, v, normal))
        self.uu, self.vv = self.u @ self.u, self.v @ self.v
        self.u_dual, self.v_dual = _readonly(self.u / self.uu), _readonly(self.v / self.vv)


class SphereFrame:
    """A sphere's geometry: ``center`` (3,) read-only float64, ``radius`` and ``r2`` = radius² (scene units)."""

    __slots__ = ("center", "radius", "r2")

    def __init__(self, center: Sequence[float], radius: float):
        self.center = _readonly(center)
        self.radius = radius
        self.r2 = radius**2


def grid_cell(s: np.ndarray, t: np.ndarray, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) int64 of the cell of a rows × cols grid over [−1, 1]² that holds local (s, t), clamped to the grid.

    Row 0 lies at t = −1, column 0 at s = −1 (a check grid's layout). The one formula for "which check".
    """
    j = np.clip(np.floor((np.asarray(s) + 1) / 2 * cols), 0, cols - 1).astype(np.int64)
    i = np.clip(np.floor((np.asarray(t) + 1) / 2 * rows), 0, rows - 1).astype(np.int64)
    return i, j


def _inside(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Local coordinates within the rectangle, up to ``tol.edge`` beyond its edges (so that seams do not leak)."""
    return (np.abs(s) <= 1 + tol.edge) & (np.abs(t) <= 1 + tol.edge)


def _near_root(b: np.ndarray, cc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(discriminant, t) of t² + 2bt + cc = 0: the near root where it is ahead, else the far one.

    The discriminant is clamped at 0 for t, so a ray that misses gets its point of closest approach.
    """
    disc = b * b - cc
    root = np.sqrt(np.maximum(disc, 0.0))
    t0 = -b - root
    return disc, np.where(t0 > 0, t0, -b + root)


class _PlanarGeometry:
    """What every flat shape shares (a mixin over a ``frame`` with ``center`` and ``normal``, ``local`` and
    ``contains``): its normals, the distance to its plane, uv from local coordinates and ray intersection."""

    def normal_at(self, points: np.ndarray) -> np.ndarray:
        """The front normal at every point (..., 3) (a new, writable array)."""
        return np.broadcast_to(self.frame.normal, np.shape(points)).copy()  # type: ignore[attr-defined]

    def hit_distance(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Signed distance along rays to the shape's plane, ignoring its outline (±inf or nan when parallel)."""
        f = self.frame  # type: ignore[attr-defined]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return ((f.center - o) @ f.normal) / (d @ f.normal)

    def uv(self, points: np.ndarray) -> np.ndarray:
        """Texture coordinates (..., 2) of world ``points``: ((s + 1)/2, (t + 1)/2) of the local coordinates
        (Mitsuba's rectangle and disk uv)."""
        s, t = self.local(points)  # type: ignore[attr-defined]
        return np.stack([(s + 1) / 2, (t + 1) / 2], axis=-1)

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Distance along rays (origins ``o`` (..., 3) or (3,), unit ``d`` (..., 3)) to the shape; inf where missed."""
        t = self.hit_distance(o, d)
        with np.errstate(invalid="ignore", over="ignore"):
            s, q = self.local(o + t[..., None] * d)  # type: ignore[attr-defined]
        ok = self.contains(s, q) & (t > 0) & np.isfinite(t)  # type: ignore[attr-defined]
        return np.where(ok, t, np.inf)


class RectangleGeometry(_PlanarGeometry):
    """Geometry of the rectangle ``center ± u ± v`` (a mixin: needs ``center``, ``u``, ``v`` and ``normal``)."""

    @cached
    def frame(self) -> RectangleFrame:
        """The rectangle's float64 geometry (:class:`RectangleFrame`), computed once."""
        return RectangleFrame(self.center, self.u, self.v, self.normal)  # type: ignore[attr-defined]

    def local(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local coordinates (s, t) of world ``points`` (..., 3): p = center + s·u + t·v (+ an offset along the normal)."""
        f = self.frame
        q = np.asarray(points, dtype=np.float64) - f.center
        return (q @ f.u) / f.uu, (q @ f.v) / f.vv

    def world(self, s: np.ndarray | Sequence[float], t: np.ndarray | Sequence[float]) -> np.ndarray:
        """World points (..., 3) at local coordinates ``s``, ``t`` (...): center + s·u + t·v."""
        f = self.frame
        s, t = np.asarray(s, dtype=np.float64), np.asarray(t, dtype=np.float64)
        return f.center + s[..., None] * f.u + t[..., None] * f.v

    def cell_of(self, points: np.ndarray, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
        """(row, column) int64 of the cell of a rows × cols grid over [−1, 1]² holding each point (clamped to the grid).

        Row 0 lies at the −v edge, column 0 at the −u edge (a check grid's layout).
        """
        s, t = self.local(points)
        return grid_cell(s, t, rows, cols)

    @property
    def corners(self) -> np.ndarray:
        """The four corners (4, 3), counter-clockwise seen from the front: c − u − v, c + u − v, c + u + v, c − u + v."""
        return self.world(_CORNER_S, _CORNER_T)

    @property
    def to_world(self) -> np.ndarray:
        """4×4 float64 matrix of the unit square [−1, 1]² (z = 0) onto the rectangle: columns u, v, normal, centre."""
        f = self.frame
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = f.u, f.v, f.normal, f.center
        return m

    def check_cells(self, points: np.ndarray) -> np.ndarray:
        """Flat index row · cols + col of the material's check cell under each point (0 for a uniform material)."""
        rows, cols = self.material.cells  # type: ignore[attr-defined]
        i, j = self.cell_of(points, rows, cols)
        return i * cols + j

    def plane(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(centre, unit normal, radius of the circle around the shape in its plane): planar shapes have one."""
        f = self.frame
        return f.center, f.normal, float(np.hypot(np.sqrt(f.uu), np.sqrt(f.vv)))

    def mesh(self, subdiv: int = 1, cells: tuple[int, int] = (1, 1)) -> ShapeMesh:
        """The rectangle as ``cells`` (rows, cols) check cells of ``subdiv`` × ``subdiv`` sub-quads each.

        Every cell has its own (subdiv + 1)² vertices (:func:`scene_ir.mesh.cell_grid`), so per-cell values
        may jump at check edges; the world positions are :meth:`world` of the local (s, t).
        """
        st, cell, tri = cell_grid(cells[0], cells[1], subdiv)
        pos = np.concatenate([st, np.zeros((len(st), 1))], axis=1)
        nrm = np.tile(np.array([0.0, 0.0, 1.0]), (len(st), 1))
        world = self.world(st[:, 0], st[:, 1])
        return ShapeMesh(
            pos, nrm, tri, (st + 1) / 2, cell, self.to_world, world, np.tile(self.frame.normal, (len(st), 1))
        )

    def contains(self, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Local coordinates within the rectangle (up to ``tol.edge`` beyond its edges)."""
        return _inside(s, t)

    def intersect_bundle(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """:meth:`intersect` for K rays from each of P origins: ``o`` (P, 3), unit ``d`` (P, K, 3); returns (P, K)."""
        f = self.frame
        P, K = d.shape[:2]
        flat = d.reshape(-1, 3)
        oc = o - f.center
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t = (-(oc @ f.normal))[:, None] / (flat @ f.normal).reshape(P, K)
            s = (oc @ f.u_dual)[:, None] + t * (flat @ f.u_dual).reshape(P, K)
            q = (oc @ f.v_dual)[:, None] + t * (flat @ f.v_dual).reshape(P, K)
        ok = _inside(s, q) & (t > 0) & np.isfinite(t)
        return np.where(ok, t, np.inf)


class SphereGeometry:
    """Geometry of a sphere of ``radius`` around ``center`` (a mixin for spheres and sphere lights)."""

    @cached
    def frame(self) -> SphereFrame:
        """The sphere's float64 geometry (:class:`SphereFrame`), computed once."""
        return SphereFrame(self.center, self.radius)  # type: ignore[attr-defined]

    def point_at(self, directions: np.ndarray) -> np.ndarray:
        """Surface points (..., 3) in unit ``directions`` (..., 3) from the centre: center + radius·direction."""
        f = self.frame
        return f.center + f.radius * directions

    @property
    def corners(self) -> np.ndarray:
        """The eight corners (8, 3) of the sphere's axis-aligned bounding box."""
        f = self.frame
        return f.center + _CUBE * f.radius

    def check_cells(self, points: np.ndarray) -> None:
        """None: a sphere has no check grid."""
        return None

    def plane(self) -> None:
        """None: a sphere is not planar."""
        return None

    @property
    def area(self) -> float:
        """Surface area 4πr² (square scene units)."""
        return 4.0 * math.pi * self.frame.r2

    @property
    def to_world(self) -> np.ndarray:
        """4×4 float64 matrix of the unit sphere onto this one: translate(centre) · scale(radius)."""
        f = self.frame
        m = np.diag([f.radius, f.radius, f.radius, 1.0])
        m[:3, 3] = f.center
        return m

    def uv(self, points: np.ndarray) -> np.ndarray:
        """(longitude, latitude) texture coordinates (..., 2) in [0, 1]² of points on the sphere (the UV mesh's)."""
        d = self.normal_at(points)
        lon = np.mod(np.arctan2(-d[..., 2], d[..., 0]), 2 * math.pi) / (2 * math.pi)
        return np.stack([lon, np.arccos(np.clip(d[..., 1], -1, 1)) / math.pi], axis=-1)

    def mesh(self, segments: tuple[int, int] = (64, 32)) -> ShapeMesh:
        """The UV sphere of ``segments`` (longitude, latitude) (:func:`scene_ir.mesh.unit_sphere`).

        Local positions are the float32 vertices of the unit mesh; normals and world positions come from
        those renormalised in float64, so the world vertices lie on the sphere to float64 rounding.
        """
        unit32, tri = unit_sphere(*segments)
        local = unit32.astype(np.float64)
        nrm = local / np.linalg.norm(local, axis=1, keepdims=True)
        n_lon, n_lat = segments
        jj, ii = np.meshgrid(np.arange(n_lon + 1), np.arange(n_lat + 1))
        uv = np.stack([jj.ravel() / n_lon, ii.ravel() / n_lat], axis=-1)
        cells = np.zeros(len(local), dtype=np.int64)
        return ShapeMesh(local, nrm, tri, uv, cells, self.to_world, self.point_at(nrm), nrm)

    def normal_at(self, points: np.ndarray) -> np.ndarray:
        """Unit outward normals at ``points`` (..., 3) on (or near) the sphere."""
        d = points - self.frame.center
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def hit_distance(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Distance along rays from one origin ``o`` (3,), unit ``d`` (N, 3), known to meet the sphere.

        The near root (the far one from inside); a ray that misses by rounding
        gets its point of closest approach instead of inf.
        """
        f = self.frame
        oc = o - f.center
        _, t = _near_root(d @ oc, oc @ oc - f.r2)
        return t

    def intersect(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Distance along rays (origins ``o`` (..., 3) or (3,), unit ``d`` (..., 3)) to the sphere; inf where missed."""
        f = self.frame
        oc = o - f.center
        b = np.einsum("...i,...i->...", d, oc)
        disc, t = _near_root(b, np.einsum("...i,...i->...", oc, oc) - f.r2)
        return np.where((disc >= 0) & (t > 0), t, np.inf)

    def intersect_bundle(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """:meth:`intersect` for K rays from each of P origins: ``o`` (P, 3), unit ``d`` (P, K, 3); returns (P, K)."""
        f = self.frame
        oc = o - f.center
        b = np.einsum("pkj,pj->pk", d, oc)
        disc, t = _near_root(b, (np.einsum("pj,pj->p", oc, oc) - f.r2)[:, None])
        return np.where((disc >= 0) & (t > 0), t, np.inf)


class DiskFrame:
    """A disk's geometry in float64 (scene units), read-only: ``center``, unit ``normal``, unit in-plane axes ``e1``,
    ``e2`` (e1 × e2 = normal), ``radius`` and ``r2`` = radius²."""

    __slots__ = ("center", "normal", "e1", "e2", "radius", "r2")

    def __init__(self, center: Sequence[float], normal: Sequence[float], radius: float):
        n = np.array(normal, dtype=np.float64)
        n /= np.linalg.norm(n)
        # e1: the world axis least aligned with the normal, made perpendicular (deterministic, well conditioned)
        a = np.eye(3)[int(np.argmin(np.abs(n)))]
        e1 = a - (a @ n) * n
        e1 /= np.linalg.norm(e1)
        self.center, self.normal, self.e1 = _readonly(center), _readonly(n), _readonly(e1)
        self.e2 = _readonly(np.cross(n, e1))
        self.radius, self.r2 = radius, radius**2


class DiskGeometry(_PlanarGeometry):
    """Geometry of a flat disk of ``radius`` around ``center`` facing ``normal`` (a mixin).

    Local coordinates (s, t) are the point's offsets along ``e1`` and ``e2`` in units of the radius, so the
    disk is s² + t² ≤ 1 (the local frame of Mitsuba's ``disk``).
    """

    @cached
    def frame(self) -> DiskFrame:
        """The disk's float64 geometry (:class:`DiskFrame`), computed once."""
        return DiskFrame(self.center, self.normal, self.radius)  # type: ignore[attr-defined]

    def check_cells(self, points: np.ndarray) -> None:
        """None: a disk has no check grid."""
        return None

    def plane(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(centre, unit normal, radius)."""
        f = self.frame
        return f.center, f.normal, float(f.radius)

    @property
    def area(self) -> float:
        """Area πr² (square scene units)."""
        return math.pi * self.frame.r2

    @property
    def to_world(self) -> np.ndarray:
        """4×4 float64 matrix of the unit disk (z = 0, normal +z) onto this one: columns r·e1, r·e2, normal, centre."""
        f = self.frame
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = f.radius * f.e1, f.radius * f.e2, f.normal, f.center
        return m

    def local(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Local coordinates (s, t) of world ``points`` (..., 3), in units of the radius."""
        f = self.frame
        q = np.asarray(points, dtype=np.float64) - f.center
        return (q @ f.e1) / f.radius, (q @ f.e2) / f.radius

    def world(self, s: np.ndarray | Sequence[float], t: np.ndarray | Sequence[float]) -> np.ndarray:
        """World points (..., 3) at local coordinates ``s``, ``t``: center + radius·(s·e1 + t·e2)."""
        f = self.frame
        s, t = np.asarray(s, dtype=np.float64), np.asarray(t, dtype=np.float64)
        return f.center + f.radius * (s[..., None] * f.e1 + t[..., None] * f.e2)

    @property
    def corners(self) -> np.ndarray:
        """The four corners (4, 3) of the square c ± r·e1 ± r·e2 that holds the disk."""
        return self.world(_CORNER_S, _CORNER_T)

    def contains(self, s: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Local coordinates within the disk (up to ``tol.edge`` of the radius beyond its rim)."""
        with np.errstate(invalid="ignore", over="ignore"):
            return s * s + t * t <= (1 + tol.edge) ** 2

    def intersect_bundle(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """:meth:`intersect` for K rays from each of P origins: ``o`` (P, 3), unit ``d`` (P, K, 3); returns (P, K)."""
        return self.intersect(o[:, None, :], d)

    def mesh(self, segments: int = 64, rings: int = 8) -> ShapeMesh:
        """The disk as ``rings`` rings of ``segments`` quads (:func:`scene_ir.mesh.unit_disk`); the rim is exact at
        the vertices, so the mesh's area is short by about 2π²/(3·segments²) of πr²."""
        local, tri = unit_disk(segments, rings)
        nrm = np.tile(np.array([0.0, 0.0, 1.0]), (len(local), 1))
        world = self.world(local[:, 0], local[:, 1])
        cells = np.zeros(len(local), dtype=np.int64)
        return ShapeMesh(
            local,
            nrm,
            tri,
            (local[:, :2] + 1) / 2,
            cells,
            self.to_world,
            world,
            np.tile(self.frame.normal, (len(local), 1)),
        )
