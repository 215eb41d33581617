"""Rasterized preview with pyrender (headless EGL), in linear luminance.

pyrender draws what it can (perspective raster, per-pixel Lambert + GGX shading
of point lights with 1/d² fall-off, 4× MSAA); what it cannot, this module
computes once per scene on the IR with the analytic ray caster and hands to
pyrender as per-vertex data. Every such step is listed in
:func:`approximations` and in the preview's sidecar.

* **Units.** A sphere light of radiance L and radius r is a pyrender point
  light of intensity π r² L at its centre (exact irradiance wherever the whole
  sphere is above the horizon).
* **Light bake.** Visibility, environment and interreflection come from the
  renderer-neutral core bake (:mod:`scene_ir.bake`); this module only draws it.
* **Shadows.** pyrender point lights cast no shadows, so light would pass
  through the partition walls. Instead each vertex carries the fraction of
  the light sphere it sees (the bake's ``visibility``): no light reaches a
  surface the light cannot reach.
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
from dataclasses import dataclass
from typing import Any

import numpy as np

from scene_ir.bake import Bake, BakedFace, BakeSettings
from scene_ir.bake import bake as bake_light
from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, smallest_gap, transform
from scene_ir.ir import Plastic, Scene, SphereLight
from scene_ir.raycast import clip_range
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

BAKE = BakeSettings()  # the light bake's resolution (scene_ir.bake)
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
            "approximation": f"per-vertex fraction of each light sphere visible ({BAKE.light_samples} "
            f"points, ray cast), {BAKE.subdiv}×{BAKE.subdiv} sub-quads per check, interpolated across each sub-quad",
            "error": "penumbrae and shadow edges blurred over one sub-quad",
        },
        {
            "item": "interreflection",
            "approximation": "diffuse radiosity solved to convergence on patches "
            f"({BAKE.gather_per_check}×{BAKE.gather_per_check} per check, {BAKE.sphere_points} per sphere; "
            f"{BAKE.hemi_samples} fixed "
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
                f"environment ({BAKE.hemi_samples} directions), drawn as an ambient pass",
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


# --------------------------------------------------------------------------- shading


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


def _mesh(pyrender: Any, f: BakedFace, colour: np.ndarray, *, lit: bool) -> Any:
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
        positions=f.positions.astype(np.float32),
        normals=f.normals.astype(np.float32),
        indices=f.triangles.astype(np.uint32),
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


def ambient_radiance(f: BakedFace) -> np.ndarray:
    """Per-vertex radiance of the ambient pass: what a face reflects of everything but the lights' direct light.

    Diffuse: ρ · incident; plastic: (F(0) + ρ) · incident (no mirror image); emitters: L; black backs: 0.
    """
    if f.kind == "emitter":
        return f.albedo.copy()
    if f.kind == "black":
        return np.zeros(len(f.positions))
    if f.kind == "plastic":
        return (f.obj.material.normal_fresnel + f.albedo) * f.incident
    return f.albedo * f.incident


def _light_pass(pr: Any, new_scene: Any, faces: list[BakedFace], light: SphereLight, cam_pos: np.ndarray) -> Any:
    """One light's pass: its point light over vertex colours visibility · ρ · (Lambert / pyrender BRDF)."""
    sc = new_scene(0.0)
    lc = np.asarray(light.center, dtype=np.float64)
    for f in faces:
        vis = f.visibility.get(light.name)
        if f.kind == "diffuse":
            sc.add(_mesh(pr, f, vis * f.albedo * lambert_correction(f.positions, f.normals, cam_pos, lc), lit=True))
        elif f.kind == "plastic":
            sc.add(_mesh(pr, f, vis, lit=True))
    lpose = np.eye(4)
    lpose[:3, 3] = light.center
    node = sc.add(pr.PointLight(color=[1.0, 1.0, 1.0], intensity=light.intensity), pose=lpose)
    return sc, node, light.intensity


def to_pyrender(scene: Scene, bake: Bake | None = None) -> PyrenderScenes:
    """IR (and its light bake) -> pyrender scenes (pure: renders nothing). See the module docstring.

    ``bake`` is :func:`scene_ir.bake.bake` of the scene as drawn (re-framed if
    :func:`scene_ir.frame.render_frame` says so); it is computed when absent.
    """
    t0 = time.perf_counter()
    frame = render_frame(scene)
    if frame is not None:  # far from the origin, tiny or huge: draw it re-framed (the same image)
        scene = transform(scene, *frame)
    bake = bake or bake_light(scene, BAKE)
    faces = bake.faces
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
    passes = [_light_pass(pr, new_scene, faces, light, cam_pos) for light in scene.lights]
    amb = new_scene(1.0)
    for f in faces:
        amb.add(_mesh(pr, f, ambient_radiance(f), lit=False))
    seg = new_scene(0.0)
    seg_map: dict[Any, list[int]] = {}
    for f in faces:
        node = seg.add(_mesh(pr, f, np.ones(len(f.positions)), lit=False))
        seg_map[node] = [f.index & 255, (f.index >> 8) & 255, 0]
    return PyrenderScenes(passes, amb, (seg, seg_map), scene, frame, time.perf_counter() - t0)


def _depth_notice(ps: PyrenderScenes, notice: Any) -> tuple[float, float, float, Any]:
    """(near, far, depth step at the far plane, smallest gap); a notice when they may z-fight."""
    near, far = clip_range(ps.scene)
    depth_step = far**2 / (near * 2**24)  # eye-space step of a 24-bit depth buffer at the far plane
    gap = smallest_gap(ps.scene)
    if gap is not None and depth_step > gap[0] / 4:
        notice(
            f"notice: rectangles '{gap[1]}' and '{gap[2]}' are {gap[0]:.3g} apart but the depth buffer "
            f"resolves only {depth_step:.2g} at the far plane: they may z-fight in the preview"
        )
    return near, far, depth_step, gap


def _offscreen(pr: Any, cam: Any) -> Any:
    try:
        return pr.OffscreenRenderer(cam.width, cam.height)
    except Exception as exc:
        raise SceneError(
            "pyrender",
            f"cannot open a headless OpenGL context ({type(exc).__name__}: {exc}); "
            "needs EGL (libegl-mesa0, libgl1-mesa-dri)",
        ) from None


def _draw_all(
    pr: Any, r: Any, ps: PyrenderScenes, exposures: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Every light pass and the ambient pass, bracketed, summed; then the id map. Returns (lum, clipped, ids, draws)."""
    cam = ps.scene.camera
    total = np.zeros((cam.height, cam.width))
    clipped_any = np.zeros_like(total, dtype=bool)
    draws = 0

    def draw(sc: Any) -> np.ndarray:
        nonlocal draws
        draws += 1
        return r.render(sc)[0][..., 1]  # grey: all channels equal

    def at_light(sc: Any, node: Any, intensity: float):
        def at(e: float) -> np.ndarray:
            node.light.intensity = intensity * e
            return draw(sc)

        return at

    def at_ambient(e: float) -> np.ndarray:
        ps.ambient.ambient_light = np.array([e, e, e])
        return draw(ps.ambient)

    for render_at in [at_light(*p) for p in ps.light_passes] + [at_ambient]:
        img, clip = _bracket_pass(render_at, exposures)
        total += img
        clipped_any |= clip
    seg, seg_map = ps.segmentation
    colour, _ = r.render(seg, flags=pr.RenderFlags.SEG, seg_node_map=seg_map)
    ids = colour[..., 0].astype(np.int32) + 256 * colour[..., 1].astype(np.int32)
    return total.astype(np.float32), clipped_any, ids, draws


def render_preview(scene: Scene, notice: Any = None) -> RenderResult:
    """Draw :func:`to_pyrender`'s scenes headless, bracket the exposures, and return linear luminance.

    ``notice`` (default: print to stderr) hears when the depth buffer cannot
    resolve the scene's smallest gap between parallel rectangles.
    """
    import sys

    notice = notice or (lambda m: print(m, file=sys.stderr))
    t0 = time.perf_counter()
    ps = to_pyrender(scene)
    near, far, depth_step, gap = _depth_notice(ps, notice)
    pr = _pyrender()
    cam = ps.scene.camera
    r = _offscreen(pr, cam)
    exposures = EXPOSURE_STEP ** (np.arange(N_EXPOSURES) - 4.0)
    t1 = time.perf_counter()
    try:
        lum, clipped_any, ids, draws = _draw_all(pr, r, ps, exposures)
    finally:
        r.delete()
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
        "draw_s": time.perf_counter() - t1,
        "wall_s": time.perf_counter() - t0,
    }
    regions = region_stats(scene, ids, lum)
    return RenderResult(lum, ids, regions, legend(scene), meta, approximations=approximations(scene))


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
