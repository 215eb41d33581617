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

import numpy as np

from ..colour import require_grey
from ..ir import Scene
from ..raycast import intersect_bundle
from ..tol import tol
from .faces import Bake, BakedFace, BakeSettings
from .sampling import cosine_hemisphere, fibonacci_sphere, tangent_frame
from .shapes import Samples as _Samples
from .shapes import shape_bake
from .tessellation import tessellate
from .visibility import _direct_irradiance, _light_vertices, light_visibility, ray_eps

__all__ = ["bake"]


def _gather_points(faces: list[BakedFace], settings: BakeSettings) -> _Samples:
    """Every face's gather points (:meth:`ShapeBake.gather`): patch centres on rectangles and disks (albedo 0 on
    black backs), Fibonacci points on reflecting spheres; sphere lights have none."""
    dirs = fibonacci_sphere(settings.sphere_points)
    pos, nrm, rho, slices, start = [], [], [], {}, 0
    for fi, f in enumerate(faces):
        points = shape_bake(f.obj).gather(f, settings, dirs)
        if points is None:
            continue
        pos.append(points[0])
        nrm.append(points[1])
        rho.append(points[2])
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
        shape_bake(obj).targets(obj, fis, m, dflat, hitp, sm, target, settings)
    return target.reshape(len(sm.pos), n_dir)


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


def _to_vertices(f: BakedFace, values: np.ndarray, sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """Gather-point values of one face interpolated to its vertices (at their probes)."""
    return shape_bake(f.obj).to_vertices(f, values, sm, settings)


def bake(scene: Scene, settings: BakeSettings | None = None) -> Bake:
    """Bake the scene's light (see the module docstring). Pure: reads only the IR."""
    require_grey(scene, "the light bake", "bakes")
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


def _refine(
    scene: Scene,
    faces: list[BakedFace],
    sm: _Samples,
    settings: BakeSettings,
    incident: np.ndarray,
    out: np.ndarray,
    env: float,
) -> None:
    """Final gather (the radiosity solution seen from the vertex itself) where :meth:`ShapeBake.refine_vertices` says.

    ``incident`` is each gather point's incident radiance (environment + reflected), ``out`` the solved
    outgoing radiance of every gather point, ``env`` the environment's radiance.
    """
    for fi, f in enumerate(faces):
        if fi not in sm.slices:
            continue
        idx = shape_bake(f.obj).refine_vertices(f, incident[sm.slices[fi]], settings)
        if idx is None or not len(idx):
            continue
        pts = _Samples(f.probes[idx], f.normals[idx], np.zeros(len(idx)), sm.slices, sm.sphere_dirs)
        target = _gather_targets(scene, faces, pts, settings)
        f.environment[idx] = math.pi * env * (target == -1).mean(axis=1)
        f.indirect[idx] = math.pi * np.where(target >= 0, out[np.maximum(target, 0)], 0.0).mean(axis=1)
