"""Interreflection and environment light in the bake: a diffuse radiosity solve on gather patches, and :func:`bake`.

Gather patches (``gather_per_check``² per check, ``sphere_points`` per
reflecting sphere) each cast ``hemi_samples`` fixed cosine-weighted rays; the
solve iterates L = base + ρ · mean L(target) to convergence. Patch values are
interpolated to the vertices within each check cell; cells whose patches
disagree by more than ``refine`` get a final gather at their vertices.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..ir import Rectangle, Scene, Sphere, SphereLight, not_supported
from ..raycast import intersect_bundle
from ..tol import tol
from .faces import Bake, BakedFace, BakeSettings
from .sampling import cosine_hemisphere, fibonacci_sphere, tangent_frame
from .tessellation import tessellate
from .visibility import _direct_irradiance, _light_vertices, light_visibility, ray_eps

__all__ = ["bake"]


@dataclass
class _Samples:
    """Gather points of the radiosity solve; ``slices[i]`` are face i's points."""

    pos: np.ndarray
    nrm: np.ndarray
    rho: np.ndarray
    slices: dict[int, slice]
    sphere_dirs: np.ndarray


def _patch_grid(obj: Rectangle, per_check: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Local (s, t) centres of a rectangle's gather patches, row-major, and the patch grid's (rows, cols)."""
    rows, cols = obj.material.grid.shape
    R, C = rows * per_check, cols * per_check
    ss, tt = np.meshgrid(-1 + (2 * np.arange(C) + 1) / C, -1 + (2 * np.arange(R) + 1) / R)
    return np.stack([ss.ravel(), tt.ravel()], axis=-1), (R, C)


def _gather_points(faces: list[BakedFace], settings: BakeSettings) -> _Samples:
    """Patch centres on rectangle faces (albedo 0 on black backs), Fibonacci points on reflecting spheres."""
    g = settings.gather_per_check
    dirs = fibonacci_sphere(settings.sphere_points)
    pos, nrm, rho, slices, start = [], [], [], {}, 0
    for fi, f in enumerate(faces):
        if isinstance(f.obj, Rectangle):
            st, (R, C) = _patch_grid(f.obj, g)
            pos.append(f.obj.world(st[:, 0], st[:, 1]))
            nrm.append(np.tile(f.normals[0], (len(st), 1)))
            grid = f.obj.material.grid
            cells = grid[np.arange(R) // g][:, np.arange(C) // g].reshape(-1)
            rho.append(cells if f.kind == "diffuse" else np.zeros(R * C))
        elif not isinstance(f.obj, (Sphere, SphereLight)):
            raise not_supported(f.obj)
        elif f.kind in ("diffuse", "plastic"):  # a reflecting sphere (a sphere light's face is an emitter)
            pos.append(f.obj.point_at(dirs))
            nrm.append(dirs)
            mat = f.obj.material
            rho.append(
                np.full(
                    len(dirs), mat.normal_fresnel + mat.diffuse_reflectance if f.kind == "plastic" else mat.reflectance
                )
            )
        else:
            continue
        slices[fi] = slice(start, start + len(pos[-1]))
        start += len(pos[-1])
    if not pos:
        return _Samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), {}, dirs)
    return _Samples(np.concatenate(pos), np.concatenate(nrm), np.concatenate(rho), slices, dirs)


def _gather_targets(scene: Scene, faces: list[BakedFace], sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """(points, hemi_samples) index of the gather point each hemisphere ray reaches; −1 environment, −2 nothing."""
    n_dir = settings.hemi_samples
    local = cosine_hemisphere(n_dir)
    t1, t2 = tangent_frame(sm.nrm)
    D = local[None, :, 0:1] * t1[:, None] + local[None, :, 1:2] * t2[:, None] + local[None, :, 2:3] * sm.nrm[:, None]
    orig = sm.pos + ray_eps(scene) * sm.nrm
    ids, t = intersect_bundle(scene, orig, D)
    ids, t, dflat = ids.reshape(-1), t.reshape(-1), D.reshape(-1, 3)
    hitp = np.repeat(orig, n_dir, axis=0) + np.where(np.isfinite(t), t, 0.0)[:, None] * dflat
    target = np.full(len(ids), -2, dtype=np.int64)
    target[ids == 0] = -1
    for k in np.unique(ids[ids > 0]):
        obj = scene.objects[k - 1]
        m = np.nonzero(ids == k)[0]
        fis = [i for i, f in enumerate(faces) if f.index == k]
        if isinstance(obj, Rectangle):
            _rect_targets(obj, fis, m, dflat, hitp, sm, target, settings.gather_per_check)
        elif isinstance(obj, Sphere) and fis[0] in sm.slices:  # sphere lights reflect nothing: no gather points
            dirn = hitp[m] - obj.frame.center
            target[m] = sm.slices[fis[0]].start + np.argmax(dirn @ sm.sphere_dirs.T, axis=1)
    return target.reshape(len(sm.pos), n_dir)


def _rect_targets(
    obj: Rectangle,
    fis: list[int],
    m: np.ndarray,
    dflat: np.ndarray,
    hitp: np.ndarray,
    sm: _Samples,
    target: np.ndarray,
    per_check: int,
) -> None:
    """Gather targets of the rays ``m`` that hit rectangle ``obj``: the patch of the face (front or back) they reach."""
    front, back = fis
    from_front = dflat[m] @ obj.frame.normal < 0
    _, (R, C) = _patch_grid(obj, per_check)
    ii, jj = obj.cell_of(hitp[m], R, C)
    for fi, sel in ((front, from_front), (back, ~from_front)):
        if fi in sm.slices:
            target[m[sel]] = sm.slices[fi].start + ii[sel] * C + jj[sel]


def _radiosity(base: np.ndarray, rho: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Outgoing radiance of every gather point: L = base + ρ · mean over its rays of L(target), to convergence."""
    out = base.copy()
    valid = target >= 0
    tgt = np.where(valid, target, 0)
    for _ in range(200):
        new = base + rho * np.where(valid, out[tgt], 0.0).mean(axis=1)
        done = np.max(np.abs(new - out)) <= tol.radiosity * max(1e-12, float(np.max(np.abs(new))))
        out = new
        if done:
            break
    return out


# --------------------------------------------------------------------------- vertices


def _bilinear(grid: np.ndarray, st: np.ndarray, cells: tuple[int, int]) -> np.ndarray:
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


def _to_vertices(f: BakedFace, values: np.ndarray, sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """Gather-point values of one face interpolated to its vertices (at their probes)."""
    if isinstance(f.obj, Rectangle):
        _, (R, C) = _patch_grid(f.obj, settings.gather_per_check)
        st = np.stack(f.obj.local(f.probes), axis=-1)
        return _bilinear(values.reshape(R, C), st, f.obj.material.grid.shape)
    if not isinstance(f.obj, (Sphere, SphereLight)):
        raise not_supported(f.obj)
    w = np.maximum(f.normals @ sm.sphere_dirs.T, 0.0) ** 8 + 1e-12
    return (w @ values) / w.sum(axis=1)


def bake(scene: Scene, settings: BakeSettings | None = None) -> Bake:
    """Bake the scene's light (see the module docstring). Pure: reads only the IR."""
    settings = settings or BakeSettings()
    t0 = time.perf_counter()
    faces = tessellate(scene, settings)
    _light_vertices(scene, faces, settings)
    env = scene.environment.radiance if scene.environment is not None else 0.0
    sm = _gather_points(faces, settings)
    for f in faces:
        f.environment = np.zeros(len(f.positions))
        f.indirect = np.zeros(len(f.positions))
    if len(sm.pos):
        vis = {lt.name: light_visibility(scene, sm.pos, sm.nrm, lt, settings.light_samples) for lt in scene.lights}
        e_direct = _direct_irradiance(scene, sm.pos, sm.nrm, vis)
        target = _gather_targets(scene, faces, sm, settings)
        v_env = (target == -1).mean(axis=1)
        out = _radiosity(sm.rho * (e_direct / math.pi + env * v_env), sm.rho, target)
        reflected = np.where(target >= 0, out[np.maximum(target, 0)], 0.0).mean(axis=1)
        for fi, f in enumerate(faces):
            if fi in sm.slices and f.kind != "black":
                f.environment = math.pi * env * _to_vertices(f, v_env[sm.slices[fi]], sm, settings)
                f.indirect = math.pi * _to_vertices(f, reflected[sm.slices[fi]], sm, settings)
        if settings.refine > 0:
            _refine(scene, faces, sm, settings, env * v_env + reflected, out, env)
    return Bake(faces, settings, time.perf_counter() - t0)


def _uneven_cells(f: BakedFace, incident: np.ndarray, settings: BakeSettings) -> np.ndarray:
    """Check cells (row-major) of a rectangle face whose gather patches' incident light differs by > refine."""
    rows, cols = f.obj.material.grid.shape
    g = settings.gather_per_check
    blocks = incident.reshape(rows, g, cols, g).transpose(0, 2, 1, 3).reshape(rows * cols, g * g)
    hi = blocks.max(axis=1)
    return np.nonzero(hi - blocks.min(axis=1) > settings.refine * np.maximum(hi, tol.tiny))[0]


def _refine(
    scene: Scene,
    faces: list[BakedFace],
    sm: _Samples,
    settings: BakeSettings,
    incident: np.ndarray,
    out: np.ndarray,
    env: float,
) -> None:
    """Final gather (the radiosity solution seen from the vertex itself) in uneven cells of rectangles.

    ``incident`` is each gather point's incident radiance (environment + reflected), ``out`` the solved
    outgoing radiance of every gather point, ``env`` the environment's radiance.
    """
    k = settings.subdiv
    per_cell = (k + 1) ** 2
    for fi, f in enumerate(faces):
        if fi not in sm.slices or f.kind != "diffuse" or not isinstance(f.obj, Rectangle):
            continue
        cells = _uneven_cells(f, incident[sm.slices[fi]], settings)
        if not len(cells):
            continue
        idx = (cells[:, None] * per_cell + np.arange(per_cell)[None]).reshape(-1)
        pts = _Samples(f.probes[idx], f.normals[idx], np.zeros(len(idx)), sm.slices, sm.sphere_dirs)
        target = _gather_targets(scene, faces, pts, settings)
        f.environment[idx] = math.pi * env * (target == -1).mean(axis=1)
        f.indirect[idx] = math.pi * np.where(target >= 0, out[np.maximum(target, 0)], 0.0).mean(axis=1)
