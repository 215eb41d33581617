"""Rasterized preview with pyrender (headless EGL), in linear luminance.

pyrender draws what it can (perspective raster, per-pixel Lambert + GGX shading
of point lights with 1/d² fall-off, 4× MSAA); what it cannot, this module
computes once per scene on the IR with the analytic ray caster and hands to
pyrender as per-vertex data. Every such step is listed in
:func:`approximations` and in the preview's sidecar.

* **Units.** A sphere light of radiance L and radius r is a pyrender point
  light of intensity π r² L at its centre (exact irradiance wherever the whole
  sphere is above the horizon).
* **Shadows.** pyrender point lights cast no shadows, so light would pass
  through the partition walls. Instead each vertex carries the fraction of
  the light sphere it sees (``LIGHT_SAMPLES`` points on the sphere, traced
  against the scene): no light reaches a surface the light cannot reach.
* **Environment and interreflection.** pyrender has no image-based light and
  no global illumination. A separate "ambient" pass draws per-vertex radiance
  ρ·(L_env·V + L_ind): V is the cosine-weighted fraction of the hemisphere
  that sees the environment, L_ind the mean radiance arriving from other
  surfaces, from a diffuse radiosity solve (all bounces) on patches of the
  IR's rectangles and spheres.
* **Linear output.** pyrender writes 8-bit pow(c, 1/2.2). Each pass is drawn
  at a ladder of exposures (factor ``EXPOSURE_STEP`` apart) and every pixel
  takes the brightest unclipped one, then undoes the 2.2 gamma and the
  exposure: relative quantisation error ≤ ``quantisation_bound()``.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, smallest_gap, transform
from scene_ir.ir import Diffuse, Plastic, Rectangle, Scene, Sphere, SphereLight
from scene_ir.raycast import clip_range, intersect
from scene_ir.result import RenderResult
from scene_ir.stats import legend, region_stats

__all__ = [
    "to_pyrender",
    "render_preview",
    "approximations",
    "quantisation_bound",
    "PyrenderScenes",
    "EXPOSURE_STEP",
]

SUBDIV = 4  # sub-quads per check edge (shadow-edge resolution: check size / SUBDIV)
LIGHT_SAMPLES = 48  # points on each light sphere for per-vertex visibility
HEMI_SAMPLES = 96  # cosine-weighted directions for environment visibility and the one-bounce gather
GATHER_PER_CHECK = 2  # gather points per check edge (interpolated to the vertices)
SPHERE_SEGMENTS = (48, 24)
EXPOSURE_STEP = 2.0
N_EXPOSURES = 14
CLIP_CODE = 250  # codes above this count as clipped
GAMMA = 2.2


def quantisation_bound(step: float = EXPOSURE_STEP) -> float:
    """Worst relative error of one pixel from 8-bit quantisation after bracketing.

    The chosen exposure puts the pixel's code at c ≥ 250·step^(−1/2.2); half an
    8-bit step there is a relative error of 2.2·0.5/c in linear value.
    """
    c_min = CLIP_CODE * step ** (-1 / GAMMA)
    return GAMMA * 0.5 / c_min


def approximations(scene: Scene) -> list[dict[str, str]]:
    """What the preview does differently from the path-traced reference."""
    out = [
        {
            "item": "shading",
            "approximation": "pyrender's BRDF (diffuse 0.96·(1−F)·ρ/π plus a GGX lobe, F0 0.04) "
            "divided out per vertex so that walls shade as Lambert",
            "error": "exact at vertices, interpolated between",
        },
        {
            "item": "shadows",
            "approximation": f"per-vertex fraction of each light sphere visible ({LIGHT_SAMPLES} "
            f"points, ray cast), {SUBDIV}×{SUBDIV} sub-quads per check, interpolated across each sub-quad",
            "error": "penumbrae and shadow edges blurred over one sub-quad",
        },
        {
            "item": "interreflection",
            "approximation": "diffuse radiosity solved to convergence on patches "
            f"({GATHER_PER_CHECK}×{GATHER_PER_CHECK} per check, {SPHERE_POINTS} per sphere; {HEMI_SAMPLES} fixed "
            "cosine-weighted gather directions), interpolated to the vertices; spheres reflect diffusely",
            "error": "about 2-3% low on the Snyder room's walls (measured); no glossy interreflection",
        },
        {
            "item": "edge pixels",
            "approximation": "pyrender's 4× MSAA averages gamma-encoded samples",
            "error": "pixels on object and check edges come out darker than the linear average; compare interiors",
        },
        {
            "item": "8-bit output",
            "approximation": f"exposure bracketing ({N_EXPOSURES} exposures, ×{EXPOSURE_STEP:g} "
            "apart), 2.2 gamma undone",
            "error": f"quantisation ≤ {quantisation_bound():.2%} per pixel",
        },
    ]
    if scene.environment is not None:
        out.append(
            {
                "item": "environment",
                "approximation": "per-vertex cosine-weighted visibility of the uniform "
                f"environment ({HEMI_SAMPLES} directions), drawn as an ambient pass",
                "error": "sampling noise",
            }
        )
    if any(isinstance(getattr(s, "material", None), Plastic) for s in scene.shapes):
        out.append(
            {
                "item": "plastic spheres",
                "approximation": "GGX highlights of the point lights (F0 0.04, "
                "roughness clamped to 0.04) plus F0 × the mean incident radiance; no mirror reflections",
                "error": "reflections of the room and lights missing",
            }
        )
    if scene.lights:
        out.append(
            {
                "item": "sphere lights",
                "approximation": "point light of intensity π r² L at the centre",
                "error": "exact where the whole sphere is above the horizon",
            }
        )
    return out


# --------------------------------------------------------------------------- sample patterns


def _fibonacci_sphere(n: int) -> np.ndarray:  # evenly spread unit vectors
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = math.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def _cosine_hemisphere(n: int) -> np.ndarray:
    """Deterministic cosine-weighted directions about +z (a Fibonacci spiral on the unit disc, lifted)."""
    i = np.arange(n) + 0.5
    r = np.sqrt(i / n)
    phi = math.pi * (1 + 5**0.5) * i
    x, y = r * np.cos(phi), r * np.sin(phi)
    return np.stack([x, y, np.sqrt(np.maximum(0.0, 1 - x * x - y * y))], axis=-1)


def _frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.where(np.abs(n[..., 0:1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(n, t)


# --------------------------------------------------------------------------- surfaces


@dataclass
class _Surface:
    """One drawable face: vertices, per-vertex normals and albedo, triangles."""

    obj: Any
    index: int  # object id (1-based)
    pos: np.ndarray
    nrm: np.ndarray
    rho: np.ndarray
    tri: np.ndarray
    kind: str  # 'diffuse' | 'plastic' | 'emitter' | 'black'
    local: np.ndarray | None = None  # (s, t) of rectangle vertices, for interpolation
    probe: np.ndarray | None = None  # where a vertex's lighting is evaluated (see _rect_faces)
    light: dict[str, np.ndarray] = field(default_factory=dict)  # per light: visible fraction
    ambient: np.ndarray | None = None  # per-vertex ambient-pass radiance


def _rect_faces(r: Rectangle, index: int) -> list[_Surface]:
    mat = r.material
    assert isinstance(mat, Diffuse)
    grid = mat.grid
    rows, cols = grid.shape
    k = SUBDIV
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (r.center, r.u, r.v))
    n = np.asarray(r.normal)
    pos, st, rho, tri, probes = [], [], [], [], []
    a = np.linspace(0, 1, k + 1)
    for i in range(rows):
        for j in range(cols):
            s0, s1 = -1 + 2 * j / cols, -1 + 2 * (j + 1) / cols
            t0, t1 = -1 + 2 * i / rows, -1 + 2 * (i + 1) / rows
            ss, tt = np.meshgrid(s0 + (s1 - s0) * a, t0 + (t1 - t0) * a)
            base = sum(len(p) for p in pos)
            cell_st = np.stack([ss.ravel(), tt.ravel()], axis=-1)
            # Lighting is probed a hair inside the check cell: a vertex on a seam
            # (a wall meeting a partition) would otherwise see past the other
            # surface and light its whole sub-quad.
            centre = np.array([(s0 + s1) / 2, (t0 + t1) / 2])
            probe_st = cell_st + 1e-3 * (centre - cell_st)
            pos.append(c + cell_st[:, :1] * u + cell_st[:, 1:] * v)
            probes.append(c + probe_st[:, :1] * u + probe_st[:, 1:] * v)
            st.append(cell_st)
            rho.append(np.full(len(cell_st), grid[i, j]))
            for y in range(k):
                for x in range(k):
                    q = base + y * (k + 1) + x
                    tri += [(q, q + 1, q + k + 2), (q, q + k + 2, q + k + 1)]
    P, ST, R, T = np.concatenate(pos), np.concatenate(st), np.concatenate(rho), np.asarray(tri, dtype=np.uint32)
    PR = np.concatenate(probes)
    front = _Surface(r, index, P, np.tile(n, (len(P), 1)), R, T, "diffuse", ST, probe=PR)
    back_kind = "diffuse" if mat.two_sided else "black"
    back = _Surface(
        r, index, P.copy(), np.tile(-n, (len(P), 1)), R.copy(), T[:, ::-1].copy(), back_kind, ST, probe=PR.copy()
    )
    return [front, back]


def _sphere_face(obj: Sphere | SphereLight, index: int) -> _Surface:
    from scene_ir.geometry import unit_sphere

    unit, tri = unit_sphere(*SPHERE_SEGMENTS)
    unit = unit.astype(np.float64)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    pos = np.asarray(obj.center) + obj.radius * unit
    if isinstance(obj, SphereLight):
        return _Surface(obj, index, pos, unit, np.full(len(pos), obj.radiance), tri, "emitter")
    mat = obj.material
    if isinstance(mat, Plastic):
        return _Surface(obj, index, pos, unit, np.full(len(pos), mat.diffuse_reflectance), tri, "plastic")
    return _Surface(obj, index, pos, unit, np.full(len(pos), mat.reflectance), tri, "diffuse")


# --------------------------------------------------------------------------- baking


def lambert_correction(pos: np.ndarray, nrm: np.ndarray, cam: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Per-vertex factor that turns pyrender's BRDF (metallic 0, roughness 1) into Lambert's 1/π.

    pyrender 0.1.45's mesh.frag shades a point light as nl·E·[(1−F)·0.96/π + F·G·D/(4·nl·nv + 0.001)]
    with F = 0.04 + 0.96·(1−vh)^5, D = 1/π and Smith G with k = 0.5 at roughness 1.
    Multiplying the vertex colour by (1/π) / [...] leaves nl·E·ρ/π, exact at the vertices.
    """
    v = cam - pos
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    ld = light - pos
    ld /= np.linalg.norm(ld, axis=-1, keepdims=True)
    h = v + ld
    h /= np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-12)
    nl = np.clip(np.einsum("ij,ij->i", nrm, ld), 0.001, 1.0)
    nv = np.clip(np.abs(np.einsum("ij,ij->i", nrm, v)), 0.001, 1.0)
    vh = np.clip(np.einsum("ij,ij->i", v, h), 0.0, 1.0)
    f = 0.04 + 0.96 * (1.0 - vh) ** 5
    k = 0.5
    g = nv / (nv * (1 - k) + k) * nl / (nl * (1 - k) + k)
    brdf = (1 - f) * 0.96 / math.pi + f * g * (1 / math.pi) / (4 * nl * nv + 0.001)
    return (1 / math.pi) / brdf


def _eps(scene: Scene) -> float:
    ext = max([np.abs(np.asarray(o.center)).max() + getattr(o, "radius", 0.0) for o in scene.objects] + [1.0])
    return 1e-6 * ext


def _visible_fraction(scene: Scene, p: np.ndarray, n: np.ndarray, light: SphereLight, eps: float) -> np.ndarray:
    """Fraction of the light sphere's visible cap that each point p sees unoccluded and above its horizon.

    ``LIGHT_SAMPLES`` fixed directions spread evenly (in solid angle) over the
    cone the sphere subtends from p; 0 inside the light.
    """
    c = np.asarray(light.center, dtype=np.float64)
    light_id = scene.objects.index(light) + 1
    origin = p + eps * n
    w = c - origin
    dist = np.linalg.norm(w, axis=1)
    inside = dist <= light.radius
    w /= np.maximum(dist, 1e-300)[:, None]
    cos_max = np.sqrt(np.clip(1.0 - (light.radius / np.maximum(dist, light.radius)) ** 2, 0.0, 1.0))
    t1, t2 = _frame(w)
    k = np.arange(LIGHT_SAMPLES) + 0.5
    frac = k / LIGHT_SAMPLES  # uniform in solid angle over the cap
    phi = math.pi * (1 + 5**0.5) * k
    cos_t = 1.0 - frac[None, :] * (1.0 - cos_max[:, None])
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    d = (
        sin_t[..., None] * (np.cos(phi)[None, :, None] * t1[:, None] + np.sin(phi)[None, :, None] * t2[:, None])
        + cos_t[..., None] * w[:, None]
    )
    above = np.einsum("nkj,nj->nk", d, n) > 0
    ids, _ = intersect(scene, np.repeat(origin[:, None], LIGHT_SAMPLES, axis=1).reshape(-1, 3), d.reshape(-1, 3))
    clear = (ids.reshape(len(p), LIGHT_SAMPLES) == light_id) & above
    return np.where(inside, 0.0, clear.mean(axis=1))


def _bilinear(grid: np.ndarray, st: np.ndarray, cells: tuple[int, int]) -> np.ndarray:
    """Sample a (R, C) grid of patch values (cell centres over [−1, 1]²) at local coordinates ``st``.

    Interpolation stays inside each vertex's own check cell (``cells`` = rows, cols of the check
    grid; ``st`` should lie a hair inside it): across a check edge the light can change abruptly,
    e.g. where a wall meets a partition, and must not be blurred over.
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


def _local_probe(f: _Surface) -> np.ndarray:
    """Local (s, t) of each vertex's lighting probe (a hair inside its check cell)."""
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (f.obj.center, f.obj.u, f.obj.v))
    q = (f.probe if f.probe is not None else f.pos) - c
    return np.stack([q @ u / (u @ u), q @ v / (v @ v)], axis=-1)


def _patch_grid(f: _Surface) -> tuple[np.ndarray, tuple[int, int]]:
    rows, cols = f.obj.material.grid.shape
    R, C = rows * GATHER_PER_CHECK, cols * GATHER_PER_CHECK
    sc = -1 + (2 * np.arange(C) + 1) / C
    tc = -1 + (2 * np.arange(R) + 1) / R
    ss, tt = np.meshgrid(sc, tc)
    return np.stack([ss.ravel(), tt.ravel()], axis=-1), (R, C)


SPHERE_POINTS = 32


def _bake(scene: Scene, faces: list[_Surface]) -> None:
    """Per-vertex light visibility, then a one-pass radiosity solve for environment and interreflection."""
    eps = _eps(scene)
    env = scene.environment.radiance if scene.environment is not None else 0.0
    objs = scene.objects
    # 1. per-vertex visibility of each light (drawn by pyrender's point lights)
    for f in faces:
        if f.kind in ("diffuse", "plastic"):
            for light in scene.lights:
                probe = f.probe if f.probe is not None else f.pos
                f.light[light.name] = _visible_fraction(scene, probe, f.nrm, light, eps)
    # 2. sample points: patch centres on rectangle faces, Fibonacci points on spheres
    pos, nrm, rho, slices = [], [], [], {}
    sph_dirs = _fibonacci_sphere(SPHERE_POINTS)
    for fi, f in enumerate(faces):
        start = sum(len(p) for p in pos)
        if isinstance(f.obj, Rectangle):
            st, (R, C) = _patch_grid(f)
            c, u, v = (np.asarray(a) for a in (f.obj.center, f.obj.u, f.obj.v))
            pos.append(c + st[:, :1] * u + st[:, 1:] * v)
            nrm.append(np.tile(f.nrm[0], (len(st), 1)))
            grid = f.obj.material.grid
            rows, cols = grid.shape
            r = grid[np.minimum((np.arange(R) // GATHER_PER_CHECK), rows - 1)][:, np.arange(C) // GATHER_PER_CHECK]
            rho.append(r.reshape(-1) if f.kind == "diffuse" else np.zeros(R * C))
        elif f.kind in ("diffuse", "plastic"):
            pos.append(np.asarray(f.obj.center) + f.obj.radius * sph_dirs)
            nrm.append(sph_dirs)
            mat = f.obj.material
            albedo = mat.normal_fresnel + mat.diffuse_reflectance if isinstance(mat, Plastic) else mat.reflectance
            rho.append(np.full(SPHERE_POINTS, albedo))
        else:
            continue
        slices[fi] = slice(start, start + len(pos[-1]))
    if not pos:
        for f in faces:
            f.ambient = f.rho.copy() if f.kind == "emitter" else np.zeros(len(f.pos))
        return
    P, N, RHO = np.concatenate(pos), np.concatenate(nrm), np.concatenate(rho)
    # 3. direct irradiance from the lights at the sample points (Lambert, visibility-weighted)
    e_direct = np.zeros(len(P))
    for light in scene.lights:
        lc = np.asarray(light.center)
        d = lc - P
        dist = np.linalg.norm(d, axis=1)
        cos = np.einsum("ij,ij->i", d / dist[:, None], N)
        e_direct += _visible_fraction(scene, P, N, light, eps) * light.intensity * np.maximum(cos, 0) / dist**2
    # 4. gather directions: which sample each hemisphere ray reaches (-1: environment, -2: black / light)
    local = _cosine_hemisphere(HEMI_SAMPLES)
    t1, t2 = _frame(N)
    D = local[None, :, 0:1] * t1[:, None] + local[None, :, 1:2] * t2[:, None] + local[None, :, 2:3] * N[:, None]
    orig = np.repeat((P + eps * N)[:, None], HEMI_SAMPLES, axis=1)
    ids, t = intersect(scene, orig.reshape(-1, 3), D.reshape(-1, 3))
    hitp = orig.reshape(-1, 3) + np.where(np.isfinite(t), t, 0.0)[:, None] * D.reshape(-1, 3)
    target = np.full(len(ids), -2, dtype=np.int64)
    target[ids == 0] = -1
    face_of = {}
    for fi, f in enumerate(faces):
        face_of.setdefault(f.index, []).append(fi)
    dflat = D.reshape(-1, 3)
    for k in np.unique(ids[ids > 0]):
        obj = objs[k - 1]
        m = np.nonzero(ids == k)[0]
        if isinstance(obj, SphereLight):
            continue
        if isinstance(obj, Rectangle):
            front, back = face_of[k]
            n = np.asarray(obj.normal)
            from_front = dflat[m] @ n < 0
            c, u, v = (np.asarray(a) for a in (obj.center, obj.u, obj.v))
            q = hitp[m] - c
            s_, t_ = q @ u / (u @ u), q @ v / (v @ v)
            _, (R, C) = _patch_grid(faces[front])
            jj = np.clip(((s_ + 1) / 2 * C).astype(int), 0, C - 1)
            ii = np.clip(((t_ + 1) / 2 * R).astype(int), 0, R - 1)
            for fi, sel in ((front, from_front), (back, ~from_front)):
                if fi in slices:
                    target[m[sel]] = slices[fi].start + ii[sel] * C + jj[sel]
        else:
            fi = face_of[k][0]
            if fi in slices:
                dirn = hitp[m] - np.asarray(obj.center)
                target[m] = slices[fi].start + np.argmax(dirn @ sph_dirs.T, axis=1)
    target = target.reshape(len(P), HEMI_SAMPLES)
    v_env = (target == -1).mean(axis=1)
    # 5. radiosity: outgoing radiance of every sample, iterated to convergence
    base = RHO * (e_direct / math.pi + env * v_env)
    out = base.copy()
    valid = target >= 0
    tgt = np.where(valid, target, 0)
    for _ in range(200):
        indirect = np.where(valid, out[tgt], 0.0).mean(axis=1)
        new = base + RHO * indirect
        done = np.max(np.abs(new - out)) <= 1e-7 * max(1e-12, np.max(np.abs(new)))
        out = new
        if done:
            break
    incident = env * v_env + np.where(valid, out[tgt], 0.0).mean(axis=1)  # everything but direct light
    # 6. per-vertex ambient-pass radiance
    for fi, f in enumerate(faces):
        if f.kind == "emitter":
            f.ambient = f.rho.copy()
            continue
        if fi not in slices or f.kind == "black":
            f.ambient = np.zeros(len(f.pos))
            continue
        inc = incident[slices[fi]]
        if isinstance(f.obj, Rectangle):
            _, (R, C) = _patch_grid(f)
            vert = _bilinear(inc.reshape(R, C), _local_probe(f), f.obj.material.grid.shape)
        else:
            w = np.maximum((f.nrm @ sph_dirs.T), 0.0) ** 8 + 1e-12
            vert = (w @ inc) / w.sum(axis=1)
        if f.kind == "plastic":
            f.ambient = (f.obj.material.normal_fresnel + f.rho) * vert
        else:
            f.ambient = f.rho * vert


# --------------------------------------------------------------------------- drawing


def _pyrender():
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    if not hasattr(np, "infty"):  # pyrender 0.1.45 still uses np.infty, removed in numpy 2
        np.infty = np.inf  # type: ignore[attr-defined]
    try:
        import pyrender
    except ImportError as exc:  # pragma: no cover
        raise SceneError("pyrender", f"not installed ({exc}); run: pip install pyrender") from None
    return pyrender


def _mesh(pyrender: Any, f: _Surface, colour: np.ndarray, *, lit: bool) -> Any:
    if f.kind == "plastic" and lit:
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[0.0, 0.0, 0.0, 1.0], metallicFactor=0.0, roughnessFactor=0.0
        )
    else:
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        )
    cols = np.clip(np.repeat(colour[:, None], 3, axis=1), 0.0, None).astype(np.float32)
    rgba = np.concatenate([cols, np.ones((len(cols), 1), dtype=np.float32)], axis=1)
    prim = pyrender.Primitive(
        positions=f.pos.astype(np.float32),
        normals=f.nrm.astype(np.float32),
        indices=f.tri.astype(np.uint32),
        color_0=rgba,
        material=mat,
        mode=4,
    )
    return pyrender.Mesh(primitives=[prim])


def _camera_pose(scene: Scene) -> np.ndarray:
    from scene_ir.geometry import camera_matrix

    return camera_matrix(scene.camera)


@dataclass
class PyrenderScenes:
    """The preview as pyrender objects: one scene per light, an ambient scene, a segmentation scene.

    Every scene holds the same camera. Light passes are built at exposure 1
    (point-light intensity π r² L); the ambient pass at ambient light 1 (its
    vertex colours are the ambient radiance). ``segmentation`` maps mesh nodes
    to object ids for ``RenderFlags.SEG``.
    """

    light_passes: list[tuple[Any, Any, float]]  # (pyrender.Scene, light node, intensity at exposure 1)
    ambient: Any
    segmentation: tuple[Any, dict[Any, list[int]]]
    scene: Scene  # the IR scene drawn (re-framed if it had to be)
    frame: tuple[tuple[float, float, float], float] | None
    bake_s: float


def to_pyrender(scene: Scene) -> PyrenderScenes:
    """IR -> pyrender scenes (pure: renders nothing). See the module docstring for what is baked and why."""
    t0 = time.perf_counter()
    frame = render_frame(scene)
    if frame is not None:  # far from the origin, tiny or huge: draw it re-framed (the same image)
        scene = transform(scene, *frame)
    faces: list[_Surface] = []
    for k, obj in enumerate(scene.objects, start=1):
        faces.extend(_rect_faces(obj, k) if isinstance(obj, Rectangle) else [_sphere_face(obj, k)])
    _bake(scene, faces)
    pr = _pyrender()
    cam = scene.camera
    near, far = clip_range(scene)
    camera = pr.PerspectiveCamera(
        yfov=math.radians(cam.fov_y_deg), znear=near, zfar=far, aspectRatio=cam.width / cam.height
    )
    pose = _camera_pose(scene)

    def new_scene(ambient: float) -> Any:
        sc = pr.Scene(bg_color=[0.0, 0.0, 0.0, 1.0], ambient_light=[ambient] * 3)
        sc.add(camera, pose=pose)
        return sc

    cam_pos = np.asarray(cam.origin, dtype=np.float64)
    passes = []
    for light in scene.lights:
        sc = new_scene(0.0)
        lc = np.asarray(light.center, dtype=np.float64)
        for f in faces:
            if f.kind == "diffuse":
                sc.add(
                    _mesh(pr, f, f.light[light.name] * f.rho * lambert_correction(f.pos, f.nrm, cam_pos, lc), lit=True)
                )
            elif f.kind == "plastic":
                sc.add(_mesh(pr, f, f.light[light.name], lit=True))
        lpose = np.eye(4)
        lpose[:3, 3] = light.center
        node = sc.add(pr.PointLight(color=[1.0, 1.0, 1.0], intensity=light.intensity), pose=lpose)
        passes.append((sc, node, light.intensity))
    amb = new_scene(1.0)
    for f in faces:
        amb.add(_mesh(pr, f, f.ambient, lit=False))
    seg = new_scene(0.0)
    seg_map: dict[Any, list[int]] = {}
    for f in faces:
        node = seg.add(_mesh(pr, f, np.ones(len(f.pos)), lit=False))
        seg_map[node] = [f.index & 255, (f.index >> 8) & 255, 0]
    return PyrenderScenes(passes, amb, (seg, seg_map), scene, frame, time.perf_counter() - t0)


def render_preview(scene: Scene, notice: Any = None) -> RenderResult:
    """Draw :func:`to_pyrender`'s scenes headless, bracket the exposures, and return linear luminance.

    ``notice`` (default: print to stderr) hears when the depth buffer cannot
    resolve the scene's smallest gap between parallel rectangles.
    """
    import sys

    notice = notice or (lambda m: print(m, file=sys.stderr))
    t0 = time.perf_counter()
    ps = to_pyrender(scene)
    near, far = clip_range(ps.scene)
    depth_step = far**2 / (near * 2**24)  # eye-space step of a 24-bit depth buffer at the far plane
    gap = smallest_gap(ps.scene)
    if gap is not None and depth_step > gap[0] / 4:
        notice(
            f"notice: rectangles '{gap[1]}' and '{gap[2]}' are {gap[0]:.3g} apart but the depth buffer "
            f"resolves only {depth_step:.2g} at the far plane: they may z-fight in the preview"
        )
    pr = _pyrender()
    cam = ps.scene.camera
    try:
        r = pr.OffscreenRenderer(cam.width, cam.height)
    except Exception as exc:
        raise SceneError(
            "pyrender",
            f"cannot open a headless OpenGL context ({type(exc).__name__}: {exc}); "
            "needs EGL (libegl-mesa0, libgl1-mesa-dri)",
        ) from None
    exposures = EXPOSURE_STEP ** (np.arange(N_EXPOSURES) - 4.0)
    total = np.zeros((cam.height, cam.width))
    clipped_any = np.zeros_like(total, dtype=bool)
    draws = 0
    t1 = time.perf_counter()

    def draw(sc: Any) -> np.ndarray:
        nonlocal draws
        draws += 1
        return r.render(sc)[0][..., 1]  # grey: all channels equal

    try:
        for sc, node, intensity in ps.light_passes:

            def at(e: float, sc=sc, node=node, intensity=intensity) -> np.ndarray:
                node.light.intensity = intensity * e
                return draw(sc)

            img, clip = _bracket_pass(at, exposures)
            total += img
            clipped_any |= clip

        def at_ambient(e: float) -> np.ndarray:
            ps.ambient.ambient_light = np.array([e, e, e])
            return draw(ps.ambient)

        img, clip = _bracket_pass(at_ambient, exposures)
        total += img
        clipped_any |= clip
        seg, seg_map = ps.segmentation
        colour, _ = r.render(seg, flags=pr.RenderFlags.SEG, seg_node_map=seg_map)
        ids = colour[..., 0].astype(np.int32) + 256 * colour[..., 1].astype(np.int32)
    finally:
        r.delete()
    t_draw = time.perf_counter() - t1
    lum = total.astype(np.float32)
    meta = {
        "renderer": "pyrender",
        "pyrender_version": pr.__version__ if hasattr(pr, "__version__") else "0.1.45",
        "opengl_platform": os.environ.get("PYOPENGL_PLATFORM"),
        "width": cam.width,
        "height": cam.height,
        "passes": len(ps.light_passes) + 1,
        "exposures": [float(e) for e in exposures],
        "draw_calls": draws,
        "clipped_fraction": float(clipped_any.mean()),
        "frame": None if ps.frame is None else {"offset": list(ps.frame[0]), "scale": ps.frame[1]},
        "clip_range": [near, far],
        "depth_step_far": depth_step,
        "smallest_gap": None if gap is None else {"gap": gap[0], "between": [gap[1], gap[2]]},
        "quantisation_bound": quantisation_bound(),
        "bake_s": ps.bake_s,
        "draw_s": t_draw,
        "wall_s": time.perf_counter() - t0,
    }
    return RenderResult(
        luminance=lum,
        ids=ids,
        regions=region_stats(scene, ids, lum),
        legend=legend(scene),
        meta=meta,
        approximations=approximations(scene),
    )


def _bracket_pass(render_at, exposures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One pass at every exposure; per pixel the brightest unclipped exposure, linearised.

    Returns the linear image and a mask of pixels clipped even at the lowest exposure.
    """
    out = None
    clipped0 = None
    for e in exposures:
        code = render_at(float(e))
        lin = (code.astype(np.float64) / 255.0) ** GAMMA / e
        ok = code <= CLIP_CODE
        if out is None:
            out, clipped0 = lin, ~ok
            continue
        out = np.where(ok, lin, out)
    return out, clipped0
