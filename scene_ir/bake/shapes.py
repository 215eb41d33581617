"""What the bake does per IR kind: one strategy per shape kind, one dispatcher per material kind.

A shape kind's :class:`ShapeBake` (registered by type in :data:`shape_bake`) gives

* ``faces``: its drawable faces, from the shape's own mesh (``shape.mesh(...)``; the bake meshes nothing);
* ``gather``: its gather points for the radiosity solve, and ``targets``: which of them a ray reaches;
* ``to_vertices``: gather-point values interpolated to the face's vertices;
* ``interpolate``: per-vertex values at surface points (the lookup);
* ``front``: which rays see the front face (planar shapes: two faces), ``albedo_at``, ``refine_vertices``
  (the final gather's vertices) and ``reach`` (how far the shape reaches beyond its centre).

:data:`reflects` says what a material reflects: the faces' kinds, their albedo per check cell and the albedo
the radiosity solve gives them. A kind nobody registered is refused in one line naming the object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..ir import Diffuse, Disk, Plastic, Rectangle, Sphere, SphereLight
from ..kinds import dispatch
from ..tol import tol
from . import interp
from .channels import MONO, BakeChannels
from .faces import BakedFace, BakeSettings
from .resolution import check_of, rect_grid

__all__ = ["REFLECTING", "Reflects", "Samples", "ShapeBake", "disk_mesh", "reflects", "shape_bake"]

TIER = "the light bake"
#: Face kinds that reflect light (they get gather points, visibility and direct light).
REFLECTING = ("diffuse", "plastic")


@dataclass
class Samples:
    """Gather points of the radiosity solve; ``slices[i]`` are face i's points."""

    pos: np.ndarray
    nrm: np.ndarray
    rho: np.ndarray
    slices: dict[int, slice]
    sphere_dirs: np.ndarray
    faces: list[BakedFace] = field(default_factory=list)  # the faces the slices index


@dataclass(frozen=True)
class Reflects:
    """What a material reflects in the bake: front and back face kinds, and (rows, cols) albedos per check
    cell (colour: (rows, cols, C)): ``albedo`` on the faces (plastic: its base) and ``solve`` in the diffuse
    radiosity solve."""

    front: str
    back: str
    albedo: np.ndarray
    solve: np.ndarray


#: ``reflects(material, shape, channels=MONO)``: the material's :class:`Reflects` in the bake's channels.
reflects = dispatch(TIER, owner=1)


@reflects.register
def _(mat: Diffuse, obj: Any, ch: BakeChannels = MONO) -> Reflects:
    back = "diffuse" if mat.two_sided else "black"
    if ch.grey:
        return Reflects("diffuse", back, mat.grid, mat.grid)
    grid = np.array([[ch.reflectance(v) for v in row] for row in mat.values], dtype=np.float64)
    return Reflects("diffuse", back, grid, grid)


@reflects.register
def _(mat: Plastic, obj: Any, ch: BakeChannels = MONO) -> Reflects:
    # the coat's mirror reflection enters the diffuse solve as albedo F(0) on top of the base's ρ
    rho = ch.reflectance(mat.diffuse_reflectance)
    shape = (1, 1, *np.shape(rho))
    return Reflects("plastic", "black", np.full(shape, rho), np.full(shape, mat.normal_fresnel + rho))


def _cells(grid: np.ndarray) -> np.ndarray:
    """A (rows, cols) or (rows, cols, C) grid as one row per cell: (rows·cols,) or (rows·cols, C)."""
    return grid.reshape(-1, *grid.shape[2:])


def disk_mesh(settings: BakeSettings) -> tuple[int, int]:
    """(segments, rings) of a disk's bake mesh: the spheres' longitude count, two rings per ``subdiv``."""
    return settings.sphere_segments[0], 2 * settings.subdiv


class ShapeBake:
    """The bake of one shape kind (this base: one face, no gather points, nothing to refine)."""

    def faces(
        self, obj: Any, index: int, settings: BakeSettings, ch: BakeChannels = MONO, length: float = math.inf
    ) -> list[BakedFace]:
        """The shape's drawable faces; ``length``: the scene's longest bake cell edge (:mod:`.resolution`)."""
        raise NotImplementedError

    def gather(
        self, face: BakedFace, settings: BakeSettings, dirs: np.ndarray, ch: BakeChannels = MONO
    ) -> tuple[np.ndarray, ...] | None:
        """(positions, normals, solve albedo) of the face's gather points, or None (it has none)."""
        return None

    def targets(self, obj: Any, fis: list[int], m: np.ndarray, dflat: np.ndarray, hitp: np.ndarray, sm: Samples,
                target: np.ndarray, settings: BakeSettings) -> None:  # fmt: skip
        """Set ``target[m]`` to the gather point each ray ``m`` reaches on ``obj`` (faces ``fis``); default none."""

    def to_vertices(self, face: BakedFace, values: np.ndarray, sm: Samples, settings: BakeSettings) -> np.ndarray:
        raise NotImplementedError

    def interpolate(
        self, face: BakedFace, values: np.ndarray, points: np.ndarray, settings: BakeSettings
    ) -> np.ndarray:
        raise NotImplementedError

    def front(self, obj: Any, d: np.ndarray) -> np.ndarray | None:
        """True where rays ``d`` see the front face; None for a shape with one face."""
        return None

    def albedo_at(self, face: BakedFace, p: np.ndarray, settings: BakeSettings) -> np.ndarray:
        """The face's diffuse albedo at points p (N, 3): its uniform value ((N,) or (N, C))."""
        return np.full((len(p), *face.albedo.shape[1:]), face.albedo[0])

    def refine_vertices(self, face: BakedFace, incident: np.ndarray, settings: BakeSettings) -> np.ndarray | None:
        """Vertices that get a final gather (``incident``: the face's gather points' incident radiance); None."""
        return None

    def reach(self, obj: Any) -> float:
        """How far the surface reaches beyond its centre along an axis (scene units)."""
        return float(obj.radius)


def _two_faces(obj: Any, index: int, mesh: Any, local: np.ndarray, probes: np.ndarray, ch: BakeChannels,
               check: np.ndarray, grid: tuple[int, int] | None = None) -> list[BakedFace]:  # fmt: skip
    """Front and back face of a planar shape's mesh (the back reversed, black unless the material is two-sided);
    ``check``: each vertex's check cell, ``grid``: a rectangle's bake grid."""
    rf = reflects(obj.material, obj, ch)
    rho = _cells(rf.albedo)[check]
    P, n, T = mesh.world, mesh.world_normals, mesh.triangles
    front = BakedFace(obj, index, rf.front, P, n, T, rho, local, probes, grid=grid)
    back = BakedFace(obj, index, rf.back, P.copy(), -n, T[:, ::-1].copy(), rho.copy(), local, probes, grid=grid)
    return [front, back]


class _Planar(ShapeBake):
    """Shapes with a front and a back face."""

    def front(self, obj: Any, d: np.ndarray) -> np.ndarray:
        return d @ obj.frame.normal < 0

    def _patch_index(self, face: BakedFace, points: np.ndarray, settings: BakeSettings) -> np.ndarray:
        raise NotImplementedError

    def targets(self, obj: Any, fis: list[int], m: np.ndarray, dflat: np.ndarray, hitp: np.ndarray, sm: Samples,
                target: np.ndarray, settings: BakeSettings) -> None:  # fmt: skip
        """The patch of the face (front or back) each ray reaches."""
        front, back = fis
        from_front = dflat[m] @ obj.frame.normal < 0
        patch = self._patch_index(sm.faces[front], hitp[m], settings)
        for fi, sel in ((front, from_front), (back, ~from_front)):
            if fi in sm.slices:
                target[m[sel]] = sm.slices[fi].start + patch[sel]


class RectangleBake(_Planar):
    """Rectangles on their bake grid (:func:`.resolution.rect_grid`: each check cell cut so that no bake cell
    edge exceeds the scene's bake length): ``subdiv``² sub-quads per bake cell (own vertices per cell),
    ``gather_per_check``² patches per bake cell; the albedo is the check cell's."""

    def faces(
        self, obj: Rectangle, index: int, settings: BakeSettings, ch: BakeChannels = MONO, length: float = math.inf
    ) -> list[BakedFace]:
        rows, cols = grid = rect_grid(obj, length)
        mesh = obj.mesh(settings.subdiv, grid)
        st = np.ascontiguousarray(mesh.positions[:, :2])
        i, j = np.divmod(mesh.cells, cols)
        centre = np.stack(
            [
                ((-1 + 2 * j / cols) + (-1 + 2 * (j + 1) / cols)) / 2,
                ((-1 + 2 * i / rows) + (-1 + 2 * (i + 1) / rows)) / 2,
            ],
            axis=-1,
        )
        # Lighting is probed a hair inside the bake cell: a vertex on a seam (a wall
        # meeting a partition) would otherwise see past the other surface.
        probe = st + tol.probe_inset * (centre - st)
        check = check_of(mesh.cells, grid, obj.material.cells)
        return _two_faces(obj, index, mesh, st, obj.world(probe[:, 0], probe[:, 1]), ch, check, grid)

    def gather(
        self, face: BakedFace, settings: BakeSettings, dirs: np.ndarray, ch: BakeChannels = MONO
    ) -> tuple[np.ndarray, ...]:
        obj, g = face.obj, settings.gather_per_check
        st, (R, C) = interp.patch_grid(face.grid, g)
        solve = reflects(obj.material, obj, ch).solve
        if face.kind in REFLECTING:
            rows, cols = obj.material.cells  # patches per check edge: R // rows, C // cols
            rho = _cells(solve[np.arange(R) // (R // rows)][:, np.arange(C) // (C // cols)])
        else:
            rho = np.zeros(ch.shape(R * C))
        return obj.world(st[:, 0], st[:, 1]), np.tile(face.normals[0], (len(st), 1)), rho

    def _patch_index(self, face: BakedFace, points: np.ndarray, settings: BakeSettings) -> np.ndarray:
        _, (R, C) = interp.patch_grid(face.grid, settings.gather_per_check)
        ii, jj = face.obj.cell_of(points, R, C)
        return ii * C + jj

    def to_vertices(self, face: BakedFace, values: np.ndarray, sm: Samples, settings: BakeSettings) -> np.ndarray:
        """The bake grid's patch values, bilinear between patch centres within each check cell (not across a
        check edge, where light may jump; across bake cells of one check, so the seams' vertices agree)."""
        _, (R, C) = interp.patch_grid(face.grid, settings.gather_per_check)
        st = np.stack(face.obj.local(face.probes), axis=-1)
        return interp.patch_bilinear(values.reshape(R, C), st, face.obj.material.cells)

    def interpolate(
        self, face: BakedFace, values: np.ndarray, points: np.ndarray, settings: BakeSettings
    ) -> np.ndarray:
        st = np.stack(face.obj.local(points), axis=-1)
        return interp.rect_lookup(values, st, face.grid, settings.subdiv)

    def albedo_at(self, face: BakedFace, p: np.ndarray, settings: BakeSettings) -> np.ndarray:
        """The check under each point (every vertex of a bake cell holds its check cell's albedo)."""
        rows, cols = face.grid
        i, j = face.obj.cell_of(p, rows, cols)
        return face.albedo[(i * cols + j) * (settings.subdiv + 1) ** 2]

    def refine_vertices(self, face: BakedFace, incident: np.ndarray, settings: BakeSettings) -> np.ndarray | None:
        """Every vertex of the bake cells whose gather patches' incident light differs by more than ``refine``."""
        if face.kind not in REFLECTING:
            return None
        rows, cols = face.grid
        g = settings.gather_per_check
        blocks = incident.reshape(rows, g, cols, g).transpose(0, 2, 1, 3).reshape(rows * cols, g * g)
        hi = blocks.max(axis=1)
        cells = np.nonzero(hi - blocks.min(axis=1) > settings.refine * np.maximum(hi, tol.tiny))[0]
        per_cell = (settings.subdiv + 1) ** 2
        return (cells[:, None] * per_cell + np.arange(per_cell)[None]).reshape(-1)

    def reach(self, obj: Rectangle) -> float:
        return 0.0  # as ever: the centre's coordinates


class DiskBake(_Planar):
    """Disks: :func:`disk_mesh` rings of segments, polar gather patches (:func:`scene_ir.bake.interp.disk_patches`)."""

    def faces(
        self, obj: Disk, index: int, settings: BakeSettings, ch: BakeChannels = MONO, length: float = math.inf
    ) -> list[BakedFace]:
        mesh = obj.mesh(*disk_mesh(settings))
        st = np.ascontiguousarray(mesh.positions[:, :2])
        probe = st * (1.0 - tol.probe_inset)  # a hair inside the rim
        return _two_faces(obj, index, mesh, st, obj.world(probe[:, 0], probe[:, 1]), ch, mesh.cells)

    def gather(
        self, face: BakedFace, settings: BakeSettings, dirs: np.ndarray, ch: BakeChannels = MONO
    ) -> tuple[np.ndarray, ...]:
        obj = face.obj
        st, _ = interp.disk_patches(settings.gather_per_check)
        rho = reflects(obj.material, obj, ch).solve[0, 0] if face.kind in REFLECTING else 0.0
        pos, nrm = obj.world(st[:, 0], st[:, 1]), np.tile(face.normals[0], (len(st), 1))
        return pos, nrm, np.full(ch.shape(len(st)), rho)

    def _patch_index(self, face: BakedFace, points: np.ndarray, settings: BakeSettings) -> np.ndarray:
        _, grid = interp.disk_patches(settings.gather_per_check)
        return interp.disk_patch_index(np.stack(face.obj.local(points), axis=-1), grid)

    def to_vertices(self, face: BakedFace, values: np.ndarray, sm: Samples, settings: BakeSettings) -> np.ndarray:
        _, grid = interp.disk_patches(settings.gather_per_check)
        return interp.polar_patch_values(values.reshape(grid), np.stack(face.obj.local(face.probes), axis=-1))

    def interpolate(
        self, face: BakedFace, values: np.ndarray, points: np.ndarray, settings: BakeSettings
    ) -> np.ndarray:
        st = np.stack(face.obj.local(points), axis=-1)
        return interp.disk_lookup(values, st, *disk_mesh(settings))


class SphereBake(ShapeBake):
    """Spheres: the UV sphere of ``sphere_segments``, ``sphere_points`` Fibonacci gather points."""

    def faces(
        self, obj: Sphere, index: int, settings: BakeSettings, ch: BakeChannels = MONO, length: float = math.inf
    ) -> list[BakedFace]:
        mesh = obj.mesh(settings.sphere_segments)
        rf = reflects(obj.material, obj, ch)
        return [
            BakedFace(obj, index, rf.front, mesh.world, mesh.normals, mesh.triangles, _cells(rf.albedo)[mesh.cells])
        ]

    def gather(
        self, face: BakedFace, settings: BakeSettings, dirs: np.ndarray, ch: BakeChannels = MONO
    ) -> tuple[np.ndarray, ...] | None:
        if face.kind not in REFLECTING:  # a sphere light's face is an emitter
            return None
        obj = face.obj
        return obj.point_at(dirs), dirs, np.full(ch.shape(len(dirs)), reflects(obj.material, obj, ch).solve[0, 0])

    def targets(self, obj: Any, fis: list[int], m: np.ndarray, dflat: np.ndarray, hitp: np.ndarray, sm: Samples,
                target: np.ndarray, settings: BakeSettings) -> None:  # fmt: skip
        """The gather point nearest the hit (sphere lights reflect nothing: they have no gather points)."""
        if fis[0] in sm.slices:
            dirn = hitp[m] - obj.frame.center
            target[m] = sm.slices[fis[0]].start + np.argmax(dirn @ sm.sphere_dirs.T, axis=1)

    def to_vertices(self, face: BakedFace, values: np.ndarray, sm: Samples, settings: BakeSettings) -> np.ndarray:
        w = np.maximum(face.normals @ sm.sphere_dirs.T, 0.0) ** 8 + 1e-12
        return (w @ values) / w.sum(axis=1)

    def interpolate(
        self, face: BakedFace, values: np.ndarray, points: np.ndarray, settings: BakeSettings
    ) -> np.ndarray:
        return interp.sphere_lookup(values, face.obj.normal_at(points), settings.sphere_segments)


class SphereLightBake(SphereBake):
    """Sphere lights: the UV sphere as an emitter (``albedo`` holds the radiance)."""

    def faces(
        self, obj: SphereLight, index: int, settings: BakeSettings, ch: BakeChannels = MONO, length: float = math.inf
    ) -> list[BakedFace]:
        mesh = obj.mesh(settings.sphere_segments)
        radiance = np.full(ch.shape(len(mesh.world)), ch.emission(obj.radiance))
        return [BakedFace(obj, index, "emitter", mesh.world, mesh.normals, mesh.triangles, radiance)]


#: ``shape_bake(obj)``: the :class:`ShapeBake` of the object's kind.
shape_bake = dispatch(TIER)
for _kind, _strategy in ((Rectangle, RectangleBake()), (Disk, DiskBake()), (Sphere, SphereBake()),
                         (SphereLight, SphereLightBake())):  # fmt: skip
    shape_bake.register(_kind, lambda obj, _s=_strategy: _s)
