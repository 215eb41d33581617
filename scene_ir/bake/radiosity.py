"""Interreflection and environment light in the bake: a diffuse radiosity solve on gather patches, and :func:`bake`.

Gather patches (``gather_per_check``² per bake cell, ``sphere_points`` per
reflecting sphere) each cast ``hemi_samples`` fixed cosine-weighted rays; the
solve iterates L = base + ρ · mean L(target) to convergence. Patch values are
interpolated to the vertices within each check cell; bake cells whose patches
disagree by more than ``refine`` get a final gather at their vertices.

A colour scene (:mod:`.channels`: R, G, B or spectral bands) solves one such system per channel: the rays,
their targets and the visibility are found once and shared, each channel has its own right-hand side and
albedos, and all channels iterate together (each to its own convergence). A grey scene solves its one channel
exactly as before colour.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..ir import Scene
from ..raycast import intersect_bundle
from ..tol import tol
from .channels import MONO, BakeChannels, bake_channels
from .faces import Bake, BakedFace, BakeSettings
from .sampling import cosine_hemisphere, fibonacci_sphere, tangent_frame
from .shapes import Samples as _Samples
from .shapes import shape_bake
from .tessellation import tessellate
from .visibility import _direct_irradiance, _light_vertices, light_visibility, ray_eps

__all__ = ["bake"]


def _gather_points(faces: list[BakedFace], settings: BakeSettings, ch: BakeChannels = MONO) -> _Samples:
    """Every face's gather points (:meth:`ShapeBake.gather`): patch centres on rectangles and disks (albedo 0 on
    black backs), Fibonacci points on reflecting spheres; sphere lights have none."""
    dirs = fibonacci_sphere(settings.sphere_points)
    pos, nrm, rho, slices, start = [], [], [], {}, 0
    for fi, f in enumerate(faces):
        points = shape_bake(f.obj).gather(f, settings, dirs, ch)
        if points is None:
            continue
        pos.append(points[0])
        nrm.append(points[1])
        rho.append(points[2])
        slices[fi] = slice(start, start + len(pos[-1]))
        start += len(pos[-1])
    if not pos:
        return _Samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(ch.shape(0)), {}, dirs, faces)
    return _Samples(np.concatenate(pos), np.concatenate(nrm), np.concatenate(rho), slices, dirs, faces)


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
    """Outgoing radiance of every gather point: L = base + ρ · mean over its rays of L(target), to convergence.

    ``base`` and ``rho`` are (P,) for grey, (P, C) for C channels (one system each, sharing ``target``).
    """
    if base.ndim == 2:
        return _radiosity_channels(base, rho, target)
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


def _radiosity_channels(base: np.ndarray, rho: np.ndarray, target: np.ndarray) -> np.ndarray:
    """:func:`_radiosity` of C systems at once ((P, C) arrays), each iterated until it converges by itself.

    The shared targets become one sparse (P, P) gather matrix (the mean over each point's rays), applied to
    every channel's right-hand side in one product per iteration.
    """
    from scipy import sparse

    p, d = target.shape
    rows, cols = np.nonzero(target >= 0)
    gather = sparse.csr_matrix((np.full(len(rows), 1.0 / d), (rows, target[rows, cols])), shape=(p, p))
    out = base.copy()
    todo = np.ones(base.shape[1], dtype=bool)
    for _ in range(200):
        new = base[:, todo] + rho[:, todo] * (gather @ out[:, todo])
        scale = np.maximum(1e-12, np.max(np.abs(new), axis=0))
        still = np.max(np.abs(new - out[:, todo]), axis=0) > tol.radiosity * scale
        out[:, todo] = new
        todo[np.nonzero(todo)[0][~still]] = False
        if not todo.any():
            break
    return out


def _reflected(out: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Mean over each point's rays of the solved radiance ``out`` they reach (0 where they reach none)."""
    hit = out[np.maximum(target, 0)]
    valid = target >= 0
    return np.where(valid if out.ndim == 1 else valid[..., None], hit, 0.0).mean(axis=1)


def _to_vertices(f: BakedFace, values: np.ndarray, sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """Gather-point values of one face ((P,) or (P, C)) interpolated to its vertices (at their probes)."""
    strategy = shape_bake(f.obj)
    if values.ndim == 1:
        return strategy.to_vertices(f, values, sm, settings)
    return np.stack([strategy.to_vertices(f, values[:, c], sm, settings) for c in range(values.shape[1])], axis=-1)


def bake(scene: Scene, settings: BakeSettings | None = None) -> Bake:
    """Bake the scene's light (see the module docstring), in the channels the scene needs. Pure: reads only the IR.

    Raises
    ------
    SceneError
        For an RGB value in a spectral scene (:func:`scene_ir.bake.channels.bake_channels`).
    """
    ch = bake_channels(scene)
    settings = settings or BakeSettings()
    t0 = time.perf_counter()
    faces = tessellate(scene, settings, ch)
    _light_vertices(scene, faces, settings, ch)
    env = ch.emission(scene.environment.radiance) if scene.environment is not None else ch.emission(0.0)
    sm = _gather_points(faces, settings, ch)
    for f in faces:
        f.environment = np.zeros(ch.shape(len(f.positions)))
        f.indirect = np.zeros(ch.shape(len(f.positions)))
    if len(sm.pos):
        vis = {lt.name: light_visibility(scene, sm.pos, sm.nrm, lt, settings.light_samples) for lt in scene.lights}
        e_direct = _direct_irradiance(scene, sm.pos, sm.nrm, vis, ch)
        target = _gather_targets(scene, faces, sm, settings)
        v_env = (target == -1).mean(axis=1)
        out = _radiosity(sm.rho * (e_direct / math.pi + env * ch.col(v_env)), sm.rho, target)
        reflected = _reflected(out, target)
        for fi, f in enumerate(faces):
            if fi in sm.slices and f.kind != "black":
                f.environment = math.pi * env * ch.col(_to_vertices(f, v_env[sm.slices[fi]], sm, settings))
                f.indirect = math.pi * _to_vertices(f, reflected[sm.slices[fi]], sm, settings)
        if settings.refine > 0:
            _refine(scene, faces, sm, settings, env * ch.col(v_env) + reflected, out, env)
    return Bake(faces, settings, time.perf_counter() - t0, ch)


def _refine(
    scene: Scene,
    faces: list[BakedFace],
    sm: _Samples,
    settings: BakeSettings,
    incident: np.ndarray,
    out: np.ndarray,
    env: Any,
) -> None:
    """Final gather (the radiosity solution seen from the vertex itself) where :meth:`ShapeBake.refine_vertices` says.

    ``incident`` is each gather point's incident radiance (environment + reflected), ``out`` the solved
    outgoing radiance of every gather point, ``env`` the environment's radiance. In colour, the cells to refine
    are chosen on the mean of the channels' incident radiance.
    """
    grey = incident.ndim == 1
    for fi, f in enumerate(faces):
        if fi not in sm.slices:
            continue
        inc = incident[sm.slices[fi]]
        idx = shape_bake(f.obj).refine_vertices(f, inc if grey else inc.mean(axis=1), settings)
        if idx is None or not len(idx):
            continue
        pts = _Samples(f.probes[idx], f.normals[idx], np.zeros(len(idx)), sm.slices, sm.sphere_dirs, faces)
        target = _gather_targets(scene, faces, pts, settings)
        v_env = (target == -1).mean(axis=1)
        f.environment[idx] = math.pi * env * (v_env if grey else v_env[:, None])
        f.indirect[idx] = math.pi * _reflected(out, target)
