"""Rasterized preview with pyrender (headless EGL), in linear float luminance, by deferred shading.

pyrender rasterizes one pass: which object each pixel centre sees (its
segmentation buffer: rectangles as exact two-triangle quads, spheres as UV
spheres, every face drawn from both sides so that a one-sided wall seen from
behind still blocks the view). Everything else is computed per pixel on the IR:

* **Where.** The hit point on that object is the exact ray–object
  intersection of the pixel's ray (the rasterizer decides only visibility).
* **Light.** :func:`scene_ir.shade.shade` shades the point from the core light
  bake (:mod:`scene_ir.bake`): direct light of the sphere lights evaluated at
  the point with the bake's visibility (soft shadows), direct light of point
  and directional lights evaluated at the point with one shadow ray (exact hard
  shadows), the environment where it reaches and all diffuse interreflection
  from the bake's radiosity solve. Point and directional lights have no
  surface: nothing is rasterized for them and no pixel shows them.
* **Spheres.** Plastic coats show their mirror reflection of the room, the
  lamps and the environment, weighted by the Fresnel reflectance for the IR's
  index, traced per pixel on the IR (two bounces), plus the diffuse base.
* **Reflected lighting.** The objects of ``scene.reflected_lighting`` (a cue
  conflict's spheres) are shaded in the reflected scene from its own bake, so
  their reflections show the alternative lighting; the rest of the image is the
  scene's own (:func:`scene_ir.shade.shade`).
* **Output.** Linear float32, with no 8-bit step, no gamma and no exposure
  bracketing.
* **Colour.** A colour scene is baked and shaded per channel (:mod:`scene_ir.bake.channels`): linear
  Rec. 709 R, G, B for an RGB scene, spectral bands for a spectral one. ``channels`` (as the reference's
  ``render --channels``: ``Y``, ``XYZ``, ``RGB``, ``LMS``; default ``Y`` for grey, ``XYZ`` for colour) are
  computed from them; a grey scene in colour channels is its Y times the equal-energy white (exact). A grey
  scene in ``Y`` takes exactly the path it always took.

The bake is cached on disk by the scene's content hash (``cache_dir``), so a
second preview of the same scene (a new size, a new viewpoint) skips it. Every
approximation is listed by :func:`approximations` and in the sidecar.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass
from importlib.metadata import version as _version
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.bake import Bake, BakeSettings, bake_channels, cached_bake
from scene_ir.bake import bake as bake_light
from scene_ir.bake.bands import worst_error
from scene_ir.bake.channels import CHANNEL_SETS, output_channels
from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, smallest_gap, transform
from scene_ir.geometry import camera_matrix
from scene_ir.ir import (
    Camera,
    DirectionalLight,
    Disk,
    Plastic,
    PointLight,
    Rectangle,
    Scene,
    Sphere,
    SphereLight,
    not_supported,
    replace,
)
from scene_ir.kinds import dispatch
from scene_ir.raycast import camera_rays, clip_range, has_surface
from scene_ir.records import Approximation, ApproximationRecord, JsonRecord
from scene_ir.result import RenderResult
from scene_ir.shade import shade
from scene_ir.stats import channel_region_stats, legend, region_stats
from scene_ir.views import reflected_scene

__all__ = [
    "to_pyrender",
    "render_preview",
    "approximations",
    "PreviewMeta",
    "PyrenderScene",
    "BAKE",
    "SPHERE_SEGMENTS",
]

BAKE = BakeSettings()  # the light bake's resolution (scene_ir.bake)
DISK_SEGMENTS = 128  # the disk's raster polygon (its silhouette: 0.03% of the radius inside the rim)
#: The tier's name in refusals.
TIER = "the preview"
SPHERE_SEGMENTS = (96, 48)  # raster silhouette of spheres (shading uses the exact sphere)
REFLECTION_BOUNCES = 2


#: What the preview does differently from the path-traced reference, registered per kind.
RECORD = ApproximationRecord(TIER)


def approximations(scene: Scene, channels: str | None = None) -> list[Approximation]:
    """What the preview does differently from the path-traced reference (:data:`RECORD`), rendering ``channels``
    (None: the default, :func:`scene_ir.bake.channels.output_channels`)."""
    chans = output_channels(scene, channels, TIER)
    out = RECORD(scene)
    if scene.colour_model == "mono" and chans != "Y":
        out.append(
            Approximation(
                "colour-grey",
                f"grey scene as {chans}",
                f"every value is a flat spectrum, so each pixel's {chans} is its Y times the equal-energy white's",
                "none beyond float rounding",
            )
        )
    return out


@RECORD.entry(scene=lambda s: s.colour_model != "mono")
def _colour(scene: Scene) -> list[Approximation]:
    ch = bake_channels(scene)
    if ch.model == "rgb":
        return [
            Approximation(
                "colour-rgb",
                "colour (RGB scene)",
                "light bake and shading in 3 channels, linear Rec. 709: each value as its Rec. 709 RGB (a grey light "
                "as the equal-energy white's RGB, a grey reflectance as (v, v, v)); each reflection multiplies R, G, "
                "B channel by channel; XYZ from RGB by the Rec. 709 matrix",
                "exact for the RGB scene as given; light reflected more than once differs from a spectral render of "
                "the spectra the RGB stands for; LMS is refused (no spectra)",
            )
        ]
    dxy, dy = worst_error(ch.n)
    return [
        Approximation(
            "colour-bands",
            "colour (spectral scene)",
            f"light bake and shading in {ch.n} equal bands over 360-830 nm (6-7 nm each): each spectrum as its "
            "band means, each reflection multiplying band by band; X, Y, Z and L, M, S from the colour-matching "
            "functions' integral over each band; RGB from XYZ",
            f"for the 24 ColorChecker spectra under 3000 K and D65, one and two bounces against the 1 nm integral: "
            f"(x, y) within {dxy:.5f}, Y within {dy:.3%}",
        )
    ]


@RECORD.entry()
def _pixels_and_direct(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "pixels",
            "pixels",
            "one sample at each pixel centre (no reconstruction filter, no anti-aliasing)",
            "object and check edges are aliased; compare region interiors",
        ),
        Approximation(
            "direct-light",
            "direct light and shadows",
            f"sphere lights' irradiance exact at each pixel's point; visibility ({BAKE.light_samples} "
            f"points on each light's cone) baked at {BAKE.subdiv}×{BAKE.subdiv} sub-quads per check and interpolated",
            "penumbrae and shadow edges blurred over one sub-quad",
        ),
    ]


@RECORD.entry(PointLight, DirectionalLight)
def _punctual(scene: Scene, lights: list[Any]) -> list[Approximation]:
    """Record entries for point and directional lights."""
    present = {type(lt) for lt in lights}
    kinds = [k for k, t in (("point", PointLight), ("directional", DirectionalLight)) if t in present]
    return [
        Approximation(
            "punctual-direct",
            f"{' and '.join(kinds)} lights (direct)",
            "irradiance I·cosθ/d² (point) and E·cosθ (directional) evaluated at each pixel's point "
            "with one shadow ray (towards the light's position; along −direction to infinity): hard shadows",
            "none beyond float64 rounding and the 1e-6 relative ray offset",
        ),
        Approximation(
            "punctual-interreflection",
            f"{' and '.join(kinds)} lights (interreflection)",
            "their first bounce enters the radiosity solve at the gather patches' centres, one shadow "
            "ray per patch centre (hard shadow edges quantised to one gather patch in the indirect light); spheres "
            "reflect them diffusely in the solve, and plastic coats show no reflection of them (they have no surface, "
            "as in the reference)",
            "as for interreflection and environment below",
        ),
    ]


@RECORD.entry()
def _interreflection(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "interreflection",
            "interreflection and environment",
            "diffuse radiosity solved to convergence on patches "
            f"({BAKE.gather_per_check}×{BAKE.gather_per_check} per check, {BAKE.sphere_points} per sphere; "
            f"{BAKE.hemi_samples} fixed cosine-weighted gather directions), interpolated within each check cell, "
            f"with a final gather at the vertices of cells whose patches differ by more than {BAKE.refine:.0%}; "
            "spheres reflect diffusely in the solve",
            "up to a few percent where light changes fast, e.g. in cells at a wall's corner; up to 30% in "
            "a few cells partly hidden behind a patch (docs/viewer.md)",
        )
    ]


@RECORD.entry(Plastic)
def _plastic_coat(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "plastic-coat",
            "plastic spheres",
            f"mirror reflection traced per pixel ({REFLECTION_BOUNCES} bounces) × Fresnel for "
            "the IR's index, plus the base ρ(1 − F_dr)(1 − F)/((1 − F_dr,int) η²) · E/π with the baked irradiance",
            "per-pixel Fresnel without pixel-area averaging (about 1% at mid radius); beyond two bounces "
            "a sphere shows only its base",
        )
    ]


@RECORD.entry(scene=lambda s: any(o.material.specular and o.plane() is not None for o in s.shapes))
def _plastic_planes(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "plastic-coat-planar",
            "plastic rectangles and disks",
            f"mirror reflection traced per pixel ({REFLECTION_BOUNCES} bounces) × Fresnel for the IR's index, plus "
            "the base with the baked irradiance (as for the spheres); in the radiosity solve they reflect diffusely "
            "with albedo F(0) + ρ; their back faces are black",
            "the reflection's share of the interreflected light is spread diffusely in the bake",
        )
    ]


@RECORD.entry(Disk)
def _disk_silhouettes(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "disk-silhouettes",
            "disk silhouettes",
            f"rasterized as {DISK_SEGMENTS}-gons inscribed in the rim (shading uses the exact disk)",
            "pixels just inside the rim may show what lies behind",
        )
    ]


@RECORD.entry(scene=lambda s: s.reflected_lighting is not None)
def _reflected(scene: Scene) -> list[Approximation]:
    alt = scene.reflected_lighting
    return [
        Approximation(
            "reflected-lighting",
            f"{alt.label}",
            f"the pixels of {', '.join(alt.objects)} are shaded in the reflected scene "
            "(its lights, its own light bake), the rest in the scene's own",
            "as for the shading above, in each scene",
        )
    ]


@RECORD.entry(Sphere, SphereLight)
def _silhouettes(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "sphere-silhouettes",
            "sphere silhouettes",
            f"rasterized as {SPHERE_SEGMENTS[0]}×{SPHERE_SEGMENTS[1]} UV spheres (shading uses the exact sphere)",
            "silhouette pixels may show what lies behind",
        )
    ]


# --------------------------------------------------------------------------- raster


#: OpenGL platform PyOpenGL gets unless the environment names one: EGL renders headless, with no display.
OPENGL_PLATFORM = "egl"


def _prepare_pyrender_imports() -> None:
    """What pyrender and PyOpenGL need before they are imported: the one place the preview changes global state.

    * ``PYOPENGL_PLATFORM`` is set to :data:`OPENGL_PLATFORM` only if it is not set
      already (a user's ``osmesa`` or ``glx`` is kept). PyOpenGL reads it once, when
      ``OpenGL`` is first imported, so this must run before anything imports OpenGL
      (pyrender does, on import); set later, it has no effect.
    * ``numpy.infty``: pyrender 0.1.45 still uses it and numpy 2 removed it, so the
      alias ``np.infty = np.inf`` is added when it is missing.

    Idempotent; :func:`_pyrender` calls it before every import of pyrender.
    """
    if "PYOPENGL_PLATFORM" not in os.environ:
        os.environ["PYOPENGL_PLATFORM"] = OPENGL_PLATFORM
    if not hasattr(np, "infty"):
        np.infty = np.inf  # type: ignore[attr-defined]


def _pyrender() -> Any:
    """The ``pyrender`` module, imported after :func:`_prepare_pyrender_imports` (SceneError when it is missing)."""
    _prepare_pyrender_imports()
    try:
        import pyrender
    except ImportError as exc:  # pragma: no cover
        raise SceneError("pyrender", f"not installed ({exc}); run: pip install pyrender") from None
    return pyrender


#: The mesh each shape kind is rasterized with (its silhouette; shading uses the exact shape).
_raster_mesh = dispatch(TIER)
_raster_mesh.register(Rectangle, lambda obj: obj.mesh())  # two triangles
_raster_mesh.register(Sphere | SphereLight, lambda obj: obj.mesh(SPHERE_SEGMENTS))
_raster_mesh.register(Disk, lambda obj: obj.mesh(DISK_SEGMENTS, 1))


def _object_mesh(pr: Any, obj: Any) -> Any:
    """Triangles of one object, both windings (visible from either side)."""
    mesh = _raster_mesh(obj)
    tri = np.concatenate([mesh.triangles, mesh.triangles[:, ::-1]])
    prim = pr.Primitive(positions=mesh.world.astype(np.float32), indices=tri.astype(np.uint32), mode=4)
    return pr.Mesh(primitives=[prim])


@dataclass
class PyrenderScene:
    """The preview's raster pass: a pyrender scene, its segmentation map (node -> id colour), the IR drawn."""

    scene: Any
    seg_map: dict[Any, list[int]]
    ir: Scene  # the IR scene drawn (re-framed if it had to be)
    frame: tuple[tuple[float, float, float], float] | None


def to_pyrender(scene: Scene) -> PyrenderScene:
    """IR -> the pyrender scene of the id pass (pure: renders nothing)."""
    frame = render_frame(scene)
    if frame is not None:  # far from the origin, tiny or huge: draw it re-framed (the same image)
        scene = transform(scene, *frame)
    pr = _pyrender()
    cam = scene.camera
    near, far = clip_range(scene)
    sc = pr.Scene(bg_color=[0.0, 0.0, 0.0, 1.0], ambient_light=[0.0] * 3)
    sc.add(_pyrender_camera(pr, cam, near, far), pose=camera_matrix(cam))
    seg_map: dict[Any, list[int]] = {}
    for k, obj in enumerate(scene.objects, start=1):
        if has_surface(obj):  # point and directional lights: nothing to draw
            seg_map[sc.add(_object_mesh(pr, obj))] = [k & 255, (k >> 8) & 255, 0]
    return PyrenderScene(sc, seg_map, scene, frame)


def _pyrender_camera(pr: Any, cam: Camera, near: float, far: float) -> Any:
    """pyrender's camera for ``cam``: centred, or (``shift_x`` ≠ 0, an off-axis eye) intrinsics with cx moved.

    With fx = W / (2·tan(fov_x/2)) and cx = W·(1/2 − shift_x), pyrender's projection puts a point at
    x_ndc = x / (z·tan(fov_x/2)) − 2·shift_x, the ray of :func:`scene_ir.raycast.camera_rays`.
    """
    if cam.shift_x == 0.0:
        return pr.PerspectiveCamera(
            yfov=math.radians(cam.fov_y_deg), znear=near, zfar=far, aspectRatio=cam.width / cam.height
        )
    tx, ty = math.tan(math.radians(cam.fov_x_deg) / 2), math.tan(math.radians(cam.fov_y_deg) / 2)
    return pr.IntrinsicsCamera(
        fx=cam.width / (2 * tx),
        fy=cam.height / (2 * ty),
        cx=cam.width * (0.5 - cam.shift_x),
        cy=cam.height / 2,
        znear=near,
        zfar=far,
    )


def _raster_ids(ps: PyrenderScene) -> np.ndarray:
    """Object id at each pixel centre, from pyrender's segmentation pass (one draw)."""
    pr = _pyrender()
    cam = ps.ir.camera
    try:
        r = pr.OffscreenRenderer(cam.width, cam.height)
    except Exception as exc:
        raise SceneError(
            "pyrender",
            f"cannot open a headless OpenGL context ({type(exc).__name__}: {exc}); "
            "needs EGL (libegl-mesa0, libgl1-mesa-dri)",
        ) from None
    try:
        colour, _ = r.render(ps.scene, flags=pr.RenderFlags.SEG, seg_node_map=ps.seg_map)
    finally:
        r.delete()
    ids = colour[..., 0].astype(np.int32) + 256 * colour[..., 1].astype(np.int32)
    return np.where(ids <= len(ps.ir.objects), ids, 0)


def _hit_points(scene: Scene, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(points (N, 3), dirs (N, 3)): each pixel ray's exact intersection with the object the raster saw there."""
    o, d = camera_rays(scene.camera)
    dirs = d.reshape(-1, 3)
    flat = ids.reshape(-1)
    t = np.zeros(len(flat))
    for k in np.unique(flat[flat > 0]):
        m = flat == k
        obj = scene.objects[k - 1]
        if not has_surface(obj):
            raise not_supported(obj, TIER)
        t[m] = obj.hit_distance(o, dirs[m])  # rectangles: the plane; spheres: closest approach on a near miss
    return o + np.nan_to_num(t, posinf=0.0, neginf=0.0)[:, None] * dirs, dirs


# --------------------------------------------------------------------------- preview


def _bake_for(scene: Scene, cache_dir: str | Path | None) -> tuple[Bake, bool | None]:
    if cache_dir is None:
        return bake_light(scene, BAKE), None
    return cached_bake(scene, cache_dir, BAKE)


@dataclass(frozen=True)
class PreviewMeta(JsonRecord):
    """A preview's settings and timings: the sidecar's ``renderer`` … ``wall_s``.

    Attributes
    ----------
    pyrender_version, opengl_platform
        The rasterizer and its OpenGL platform (``PYOPENGL_PLATFORM``).
    width, height
        Image size, pixels.
    frame
        The re-framing the scene was drawn in (:func:`scene_ir.frame.render_frame`), or None.
    depth
        The depth buffer's numbers (:func:`_depth_notice`): ``clip_range``, ``depth_step_far``, ``smallest_gap``.
    bake_cache
        ``'hit'``, ``'miss'`` or None (not cached).
    setup_s, bake_s, bake_compute_s, draw_s, shade_s, wall_s
        Times of the steps and of the whole call (s); ``bake_compute_s`` is the bake's own time when it was made.
    """

    pyrender_version: str
    opengl_platform: str | None
    width: int
    height: int
    frame: tuple[tuple[float, float, float], float] | None
    depth: dict[str, Any]
    bake_cache: str | None
    setup_s: float
    bake_s: float
    bake_compute_s: float
    draw_s: float
    shade_s: float
    wall_s: float
    renderer: str = "pyrender"
    shading: str = "deferred: exact hit points, scene_ir.shade from the light bake (scene_ir.bake)"
    draw_calls: int = 1

    def to_json(self) -> dict[str, Any]:
        """The sidecar's fields, in the sidecar's order."""
        return {
            "renderer": self.renderer,
            "shading": self.shading,
            "pyrender_version": self.pyrender_version,
            "opengl_platform": self.opengl_platform,
            "width": self.width,
            "height": self.height,
            "draw_calls": self.draw_calls,
            "frame": None if self.frame is None else {"offset": list(self.frame[0]), "scale": self.frame[1]},
            **self.depth,
            "bake_cache": self.bake_cache,
            "setup_s": self.setup_s,
            "bake_s": self.bake_s,
            "bake_compute_s": self.bake_compute_s,
            "draw_s": self.draw_s,
            "shade_s": self.shade_s,
            "wall_s": self.wall_s,
        }


def _depth_notice(scene: Scene, notice: Any) -> dict[str, Any]:
    """A notice when the depth buffer cannot separate the closest parallel rectangles; the numbers for the sidecar."""
    near, far = clip_range(scene)
    depth_step = far**2 / (near * 2**24)  # eye-space step of a 24-bit depth buffer at the far plane
    gap = smallest_gap(scene)
    if gap is not None and depth_step > gap[0] / 4:
        notice(
            f"notice: rectangles '{gap[1]}' and '{gap[2]}' are {gap[0]:.3g} apart but the depth buffer "
            f"resolves only {depth_step:.2g} at the far plane: they may z-fight in the preview"
        )
    return {
        "clip_range": [near, far],
        "depth_step_far": depth_step,
        "smallest_gap": None if gap is None else {"gap": gap[0], "between": [gap[1], gap[2]]},
    }


@dataclass(frozen=True)
class PreviewOptions:
    """The preview's options (the ``preview`` tier's, ``scene_ir_app.tiers``).

    Attributes
    ----------
    notice
        Hears when the depth buffer cannot resolve the scene's smallest gap (None: the ``exporters.preview``
        logger, which the CLI prints).
    cache_dir
        Where light bakes are kept by scene content hash (None: bake every time).
    channels
        ``Y``, ``XYZ``, ``RGB`` or ``LMS`` (:func:`scene_ir.bake.channels.output_channels`; None: ``Y`` for grey,
        ``XYZ`` for colour).
    """

    notice: Any = None
    cache_dir: str | Path | None = None
    channels: str | None = None


def render_preview(
    scene: Scene, notice: Any = None, cache_dir: str | Path | None = None, channels: str | None = None
) -> RenderResult:
    """Rasterize the id pass, shade every pixel from the (cached) light bake, return linear luminance.

    ``notice`` (default: print to stderr) hears when the depth buffer cannot
    resolve the scene's smallest gap. ``cache_dir``: where bakes are kept by
    content hash (None: bake every time). ``channels``: ``Y``, ``XYZ``, ``RGB`` or ``LMS`` (a colour result has
    ``channels`` and ``colour`` (C, H, W); its ``luminance`` is Y).
    """
    chans = output_channels(scene, channels, TIER)

    notice = notice or logging.getLogger("exporters.preview").warning  # the CLI prints it
    t0 = time.perf_counter()
    ps = to_pyrender(scene)
    depth = _depth_notice(ps.ir, notice)
    tb = time.perf_counter()
    b, hit = _bake_for(replace(ps.ir, reflected_lighting=None), cache_dir)
    alt = None if ps.ir.reflected_lighting is None else _bake_for(reflected_scene(ps.ir), cache_dir)[0]
    t1 = time.perf_counter()
    ids = _raster_ids(ps)
    t2 = time.perf_counter()
    points, dirs = _hit_points(ps.ir, ids)
    lum = shade(b, ps.ir, ids.reshape(-1), points, dirs, REFLECTION_BOUNCES, reflected=alt)
    colour = None
    if chans == "Y" and b.channels.grey:  # a grey luminance preview: the path it always took
        lum = lum.reshape(ids.shape).astype(np.float32)
    else:
        lum, colour = b.channels.image(lum, chans, ids.shape)
    t3 = time.perf_counter()
    cam = ps.ir.camera
    meta = PreviewMeta(
        pyrender_version=_version("pyrender"),
        opengl_platform=os.environ.get("PYOPENGL_PLATFORM"),
        width=cam.width,
        height=cam.height,
        frame=ps.frame,
        depth=depth,
        bake_cache=None if hit is None else ("hit" if hit else "miss"),
        setup_s=tb - t0,
        bake_s=t1 - tb,
        bake_compute_s=b.time_s,
        draw_s=t2 - t1,
        shade_s=t3 - t2,
        wall_s=time.perf_counter() - t0,
    )
    if colour is None:
        return RenderResult(
            lum, ids, region_stats(scene, ids, lum), legend(scene), meta, approximations=approximations(scene, chans)
        )
    names = CHANNEL_SETS[chans]
    lum_b = None if "Y" in names else lum[None]
    regions = channel_region_stats(scene, ids, colour[None], names, luminance=lum_b)
    return RenderResult(
        lum, ids, regions, legend(scene), meta, approximations=approximations(scene, chans), channels=names,
        colour=colour,
    )  # fmt: skip
