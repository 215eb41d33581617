"""Mitsuba 3: IR -> scene dict / XML file, and the physically based reference render.

* :func:`to_mitsuba_dict` is a pure function of the IR: the dict that
  ``mitsuba.load_dict`` takes.
* :func:`write_xml` writes the same scene as an XML file (``mitsuba.load_file``
  renders it to the same image for the same seed; load it with
  ``optimize=False``, see :func:`load`) with each check grid as a
  small float32 EXR beside it.
* :func:`render_reference` renders linear luminance in independent batches and
  returns the image, a per-pixel standard error and per-region statistics.

Lights: a sphere light is an emitting ``sphere`` (``area`` emitter, black
diffuse BSDF); a point light is Mitsuba's ``point`` emitter (``position``,
``intensity``: radiant intensity, W/sr up to the scene's scale); a directional
light is Mitsuba's ``directional`` emitter (``direction``, ``irradiance``).
Neither of the last two has a surface, as in the IR.

Check grids reach Mitsuba exactly: the (rows, cols) array itself, as a
``bitmap`` texture with nearest filtering and ``raw`` (no gamma), mapped with
the rectangle's uv — never an upsampled image. Mitsuba stores it as float32,
its working precision.
"""

from __future__ import annotations

import glob
import math
import os
import re
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.frame import extent as scene_extent
from scene_ir.frame import render_frame, smallest_gap, transform
from scene_ir.ir import Diffuse, DirectionalLight, Plastic, PointLight, Rectangle, Scene, Sphere, SphereLight
from scene_ir.raycast import id_map
from scene_ir.result import RenderResult
from scene_ir.stats import PATCH_ROLES, Batches, legend, patch_rel_se, pixel_stats, region_stats, render_batches
from scene_ir.tol import tol

__all__ = [
    "VARIANTS",
    "choose_variant",
    "llvm_library",
    "to_mitsuba_dict",
    "write_xml",
    "write",
    "load",
    "render_reference",
    "render_denoised",
    "denoised_image",
    "render_guides",
    "denoise_luminance",
    "ray_offset",
    "lamp_power",
]

#: Variants this exporter supports (monochrome scenes: rgb and mono give the same luminance).
VARIANTS = ("scalar_rgb", "llvm_ad_rgb", "llvm_ad_mono", "cuda_ad_rgb", "cuda_ad_mono")
MIN_LLVM = 16
#: Mitsuba 3.9.1 offsets secondary rays by (1 + max|p|) times this along the normal (scene units).
RAY_OFFSET_PER_UNIT = 8.94e-5
#: Relative precision of a float32 solid angle near 1 (Mitsuba samples a sphere light's cone in float32).
FLOAT32_CONE_PRECISION = 1.2e-7
#: Warn about a light whose irradiance float32 cone sampling makes uncertain by more than this (relative).
TINY_LIGHT_NOTICE = 1e-3
#: Emitter-sampling weight of the uniform environment in the reference. 0: light samples go to the sphere
#: lights only, and the environment is reached by BSDF-sampled rays, which Mitsuba then weights 1 (MIS),
#: so the estimate stays unbiased. Measured on the default room at 128², 4 × 1024 spp per weight:
#: standard patch −0.23% (z −0.62), comparison +0.76% (z 1.75) against weight 1, and 1.21-1.25x the
#: efficiency (1 / (mean per-pixel variance × time)). For a uniform environment over diffuse surfaces
#: cosine-weighted BSDF sampling is already its ideal sampler. Scenes without a lamp keep weight 1.
ENV_SAMPLING_WEIGHT = 0.0
#: Russian-roulette start depth of the path tracer (Mitsuba's default; docs/bench measures others).
RR_DEPTH = 5
#: Lamp emitter-sampling weights: 'uniform' (Mitsuba's default) or 'power' (docs/bench).
LIGHT_WEIGHTS = "uniform"
#: Samples per batch slot in the first round of ``--target-se``.
PILOT_SPP = 4
#: Near clip of the perspective sensor (scene units).
NEAR_CLIP = 1e-3
_LLVM_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/local/lib", "/usr/lib64")


def _import_mitsuba():
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SceneError("mitsuba", f"not installed ({exc}); run: pip install mitsuba") from None
    return mi, dr


def llvm_library() -> str | None:
    """Path of a libLLVM ≥ 16 that Dr.Jit's llvm backend can use, or None.

    ``DRJIT_LIBLLVM_PATH`` wins when it is set. Older libLLVM (Debian 12's
    14/15) make llvm renders abort the process (``Cannot select ... fminimum``),
    so they are not offered.
    """
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env:
        return env if os.path.exists(env) else None
    best: tuple[int, str] | None = None
    for d in _LLVM_DIRS:
        for path in glob.glob(os.path.join(d, "libLLVM*.so*")):
            m = re.search(r"libLLVM(?:-|\.so\.)(\d+)", os.path.basename(path))
            if m and int(m.group(1)) >= MIN_LLVM and (best is None or int(m.group(1)) > best[0]):
                best = (int(m.group(1)), path)
    return best[1] if best else None


def cuda_usable() -> bool:
    """True when Dr.Jit finds a CUDA device and this Mitsuba build has the cuda_ad_mono variant."""
    mi, dr = _import_mitsuba()
    try:
        return "cuda_ad_mono" in mi.variants() and bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # an old or broken driver: no GPU
        return False


def choose_variant(requested: str = "auto", notice: Callable[[str], None] | None = None) -> str:
    """Pick and activate a Mitsuba variant.

    ``auto`` takes ``cuda_ad_mono`` when a CUDA device is usable
    (:func:`cuda_usable`), else ``llvm_ad_mono`` when a libLLVM ≥ 16 is present (2.9–3.6×
    faster than the published scalar configuration at equal error on 2 cores,
    same expected image; see docs/bench), else
    ``scalar_rgb`` with a one-line notice. Asking for an llvm variant without
    the library is an error, not a crash.
    """
    if requested != "auto" and requested not in VARIANTS:
        raise SceneError("variant", f"unknown variant {requested!r}; choose auto or one of {', '.join(VARIANTS)}")
    lib = llvm_library()
    if requested == "auto" and cuda_usable():
        requested = "cuda_ad_mono"  # a usable CUDA device: the GPU variant (same luminance, grey IR)
    if requested == "auto":
        # llvm_ad_mono: the IR is grey, so mono gives the rgb variant's luminance
        # bit for bit, and measured fastest of the unbiased configurations (docs/bench).
        requested = "llvm_ad_mono" if lib else "scalar_rgb"
        if not lib and notice:
            notice("notice: no libLLVM >= 16 found; rendering with scalar_rgb (slower). apt-get install libllvm19")
    if requested.startswith("llvm"):
        if not lib:
            raise SceneError("variant", f"{requested} needs libLLVM >= {MIN_LLVM} (apt-get install libllvm19)")
        os.environ.setdefault("DRJIT_LIBLLVM_PATH", lib)
    mi, _ = _import_mitsuba()
    if requested not in mi.variants():
        raise SceneError("variant", f"{requested} is not in this Mitsuba build ({', '.join(mi.variants())})")
    try:
        mi.set_variant(requested)
    except Exception as exc:  # e.g. cuda without a GPU
        raise SceneError("variant", f"{requested} cannot be used here: {exc}") from None
    return requested


def _ensure_variant(variant: str | None) -> Any:
    mi, _ = _import_mitsuba()
    if variant:
        if mi.variant() != variant:
            choose_variant(variant)
    elif mi.variant() is None:
        choose_variant("auto")
    return mi


def load(d: dict[str, Any]) -> Any:
    """``mitsuba.load_dict`` without shape merging, and with a check of the scene's bounds.

    Mitsuba 3.9.1 merges shapes that share an identical BSDF when it loads a
    scene (``optimize=True``), and the merged shape reports an invalid bounding
    box. When the scene's box then comes from the other shapes only, the
    constant environment's bounding sphere is too small, its shadow rays are
    too short, and environment light passes through walls (measured: a closed
    box under radiance 100 showed 0.67 inside instead of 0; tests/hard).
    """
    mi, _ = _import_mitsuba()
    scene = mi.load_dict(d, optimize=False)
    if scene.shapes() and not scene.bbox().valid():
        raise SceneError("mitsuba", "the loaded scene has an invalid bounding box")
    return scene


def _rect_to_world(r: Rectangle) -> np.ndarray:
    """4×4 matrix taking Mitsuba's rectangle ([−1, 1]² in z=0, normal +z) onto c ± u ± v."""
    m = np.eye(4)
    m[:3, 0] = r.u
    m[:3, 1] = r.v
    m[:3, 2] = r.normal
    m[:3, 3] = r.center
    return m


def _bsdf(mat: Diffuse | Plastic, mi: Any, texture: str | np.ndarray | None) -> dict[str, Any]:
    if isinstance(mat, Plastic):
        return {
            "type": "plastic",
            "diffuse_reflectance": {"type": "rgb", "value": float(mat.diffuse_reflectance)},
            "int_ior": float(mat.int_ior),
            "ext_ior": float(mat.ext_ior),
        }
    if mat.is_uniform:
        refl: Any = {"type": "rgb", "value": float(mat.reflectance)}
    else:
        refl = {"type": "bitmap", "filter_type": "nearest", "wrap_mode": "clamp", "raw": True}
        if isinstance(texture, str):
            refl["filename"] = texture
        else:
            # Bitmap row 0 maps to uv v in [0, 1/rows): the rectangle's −v edge,
            # which is where the IR puts grid row 0. No flip needed.
            refl["bitmap"] = mi.Bitmap(np.ascontiguousarray(mat.grid, dtype=np.float32))
    d = {"type": "diffuse", "reflectance": refl}
    return {"type": "twosided", "bsdf": d} if mat.two_sided else d


def to_mitsuba_dict(
    scene: Scene,
    *,
    spp: int | None = None,
    max_depth: int | None = None,
    sampler: str = "independent",
    rfilter: str = "gaussian",
    variant: str | None = None,
    textures: dict[str, str] | None = None,
    env_sampling_weight: float = ENV_SAMPLING_WEIGHT,
    rr_depth: int = RR_DEPTH,
    light_weights: str = LIGHT_WEIGHTS,
    integrator: str = "path",
) -> dict[str, Any]:
    """The Mitsuba scene dict for ``scene``.

    Parameters
    ----------
    spp, max_depth
        Override the scene's render hints.
    sampler
        Mitsuba sampler plugin (the published stimulus used ``independent``).
    rfilter
        Film reconstruction filter: ``gaussian`` (Mitsuba's default, used by
        the published stimulus) or ``box`` (per-pixel estimates independent).
    variant
        Mitsuba variant to activate if none is (or another is) active.
    textures
        Rectangle name -> file path for check grids (used by :func:`write_xml`);
        absent names get in-memory bitmaps.
    env_sampling_weight
        Emitter-sampling weight of the uniform environment (see
        :data:`ENV_SAMPLING_WEIGHT`; 1 is Mitsuba's default and the published one).
    rr_depth
        Path depth at which Russian roulette starts (Mitsuba's default 5; unbiased at any value).
    light_weights
        'uniform' (Mitsuba's default: every lamp equally likely) or 'power': each lamp's emitter-sampling
        weight is its power (:func:`lamp_power`; unbiased either way; equal lamps make the two identical).
    integrator
        'path' (Mitsuba's C++ path tracer) or 'prb' (the same estimator written in Python on Dr.Jit,
        ``mi.ad.integrators.prb``, rendering the primal image).
    """
    mi = _ensure_variant(variant)
    cam = scene.camera
    hints = scene.render
    d: dict[str, Any] = {
        "type": "scene",
        "integrator": {
            "type": integrator,
            "max_depth": int(hints.max_depth if max_depth is None else max_depth),
            "rr_depth": int(rr_depth),
        },
        "sensor": {
            "type": "perspective",
            "fov": float(cam.fov_deg),
            "fov_axis": cam.fov_axis,
            "near_clip": NEAR_CLIP,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[float(x) for x in cam.origin],
                target=[float(x) for x in cam.target],
                up=[float(x) for x in cam.up],
            ),
            "film": {
                "type": "hdrfilm",
                "width": int(cam.width),
                "height": int(cam.height),
                "pixel_format": "luminance",
                "component_format": "float32",
                "rfilter": {"type": rfilter},
            },
            "sampler": {"type": sampler, "sample_count": int(hints.spp if spp is None else spp)},
        },
    }
    if scene.environment is not None:
        d["environment"] = {
            "type": "constant",
            "radiance": {"type": "rgb", "value": float(scene.environment.radiance)},
            # weight 0 needs another emitter to sample (Mitsuba refuses a scene with no emitter mass)
            "sampling_weight": float(env_sampling_weight)
            if any(lamp_power(scene, lt) > 0 for lt in scene.lights)
            else 1.0,
        }
    textures = textures or {}
    for obj in scene.shapes:
        d[obj.name] = _shape_entry(obj, mi, textures.get(obj.name))
    powers = [lamp_power(scene, lt) for lt in scene.lights]
    top = max(powers, default=0.0)
    for light, power in zip(scene.lights, powers, strict=True):
        d[light.name] = _light_entry(light, power / top if light_weights == "power" and top > 0 else None)
    return d


def _shape_entry(obj: Rectangle | Sphere, mi: Any, texture: str | None) -> dict[str, Any]:
    """The Mitsuba shape of a rectangle or sphere, with its BSDF."""
    if isinstance(obj, Rectangle):
        entry: dict[str, Any] = {"type": "rectangle", "to_world": mi.ScalarTransform4f(_rect_to_world(obj))}
    elif isinstance(obj, Sphere):
        entry = {"type": "sphere", "center": [float(x) for x in obj.center], "radius": float(obj.radius)}
    else:
        raise SceneError(obj.label, f"{type(obj).__name__} is not supported here")
    entry["bsdf"] = _bsdf(obj.material, mi, texture)
    return entry


def _light_entry(light: SphereLight | PointLight | DirectionalLight, weight: float | None) -> dict[str, Any]:
    """The Mitsuba object of one light: an emitting black sphere, a ``point`` or a ``directional`` emitter.

    ``weight``: emitter-sampling weight (None: Mitsuba's default 1).
    """
    if isinstance(light, SphereLight):
        emitter: dict[str, Any] = {"type": "area", "radiance": {"type": "rgb", "value": float(light.radiance)}}
        out = {
            "type": "sphere",
            "center": [float(x) for x in light.center],
            "radius": float(light.radius),
            "emitter": emitter,
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}},
        }
    elif isinstance(light, PointLight):
        emitter = out = {
            "type": "point",
            "position": [float(x) for x in light.position],
            "intensity": {"type": "rgb", "value": float(light.intensity)},
        }
    elif isinstance(light, DirectionalLight):
        emitter = out = {
            "type": "directional",
            "direction": [float(x) for x in light.unit_direction],
            "irradiance": {"type": "rgb", "value": float(light.irradiance)},
        }
    else:
        raise SceneError(light.label, f"{type(light).__name__} is not supported here")
    if weight is not None:
        emitter["sampling_weight"] = float(weight)
    return out


def lamp_power(scene: Scene, light: SphereLight | PointLight | DirectionalLight) -> float:
    """Radiant power of a light in the scene's units (radiance × area × sr).

    Sphere light 4π·πr²L; point light 4π·I; directional light E·πR², R the radius of the sphere around
    the scene's surfaces and camera (what Mitsuba's ``directional`` emitter spreads its power over).
    """
    if isinstance(light, SphereLight):
        return 4.0 * math.pi * light.intensity
    if isinstance(light, PointLight):
        return 4.0 * math.pi * light.intensity
    if isinstance(light, DirectionalLight):
        _, diag, _ = scene_extent(scene)
        return light.irradiance * math.pi * (diag / 2.0) ** 2
    raise SceneError(light.label, f"{type(light).__name__} is not supported here")


def write_xml(scene: Scene, path: str | os.PathLike[str], *, variant: str | None = None, **options: Any) -> list[Path]:
    """Write ``scene`` as a Mitsuba XML file; check grids go to ``<stem>_textures/<name>.exr``.

    All files appear together or not at all. Returns the paths written.
    """
    from scene_ir.outputs import atomic_outputs

    mi = _ensure_variant(variant)
    path = Path(path)
    tex_dir = path.with_name(path.stem + "_textures")
    grids = [s for s in scene.shapes if isinstance(s.material, Diffuse) and not s.material.is_uniform]
    rel = {s.name: f"{tex_dir.name}/{s.name}.exr" for s in grids}
    written: list[Path] = []
    with atomic_outputs() as outs:
        for s in grids:
            arr = np.ascontiguousarray(s.material.grid, dtype=np.float32)
            written.append(outs.write(tex_dir / f"{s.name}.exr", lambda p, a=arr: _write_exr_mi(mi, a, p)))
        d = to_mitsuba_dict(scene, textures=rel, **options)
        parsed = mi.parser.parse_dict(mi.parser.ParserConfig(mi.variant()), d)
        written.append(outs.write(path, lambda p: mi.parser.write_file(parsed, str(p))))
    return written


def write(scene: Scene, path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Write the Mitsuba XML scene (see :func:`write_xml`); returns the approximations record."""
    write_xml(scene, path)
    return [
        {
            "item": "check grids",
            "approximation": "float32 EXR textures beside the XML (Mitsuba's precision)",
            "error": "float32 rounding, relative error < 6e-8",
        },
        {"item": "transforms", "approximation": "Mitsuba stores transforms as float32", "error": "float32 rounding"},
    ]


def _write_exr_mi(mi: Any, arr: np.ndarray, p: Path) -> None:
    # Mitsuba picks the format from the extension: write to a .exr name, then move.
    tmp = p.with_name(p.name + ".exr")
    mi.Bitmap(arr).write(str(tmp))
    os.replace(tmp, p)


def ray_offset(scene: Scene) -> float:
    """Mitsuba 3.9.1's secondary-ray offset at the scene's largest coordinate: (1 + max|p|)·8.94e-5."""
    _, _, biggest = scene_extent(scene)
    return (1.0 + biggest) * RAY_OFFSET_PER_UNIT


def _warn_limits(scene: Scene, rscene: Scene, batches: int, notice: Callable[[str], None]) -> None:
    """Notices for what this renderer cannot fix: gaps under its ray offset, tiny lights, few batches."""
    gap = smallest_gap(rscene)
    if gap is not None and gap[0] < ray_offset(rscene):
        notice(
            f"notice: rectangles '{gap[1]}' and '{gap[2]}' are {gap[0]:.3g} apart, less than Mitsuba's ray "
            f"offset ({ray_offset(rscene):.2g}) at these coordinates: light may leak between them "
            "(docs/hard_cases.md)"
        )
    _, diag, _ = scene_extent(scene)
    for light in scene.lights:
        if isinstance(light, (PointLight, DirectionalLight)):
            continue  # delta lights: no cone to sample
        if not isinstance(light, SphereLight):
            raise SceneError(light.label, f"{type(light).__name__} is not supported here")
        # Mitsuba samples a sphere light's cone in float32: 1 − cos(theta_max) ≈ (r/d)²/2 keeps
        # ~ulp(1)/(that) relative precision in the solid angle (measured in tests/hard/test_lights.py).
        # d: the light's distance to what the camera looks at.
        d = min(diag, float(np.linalg.norm(np.subtract(light.center, scene.camera.target))))
        ratio = light.radius / max(d, light.radius)
        err = FLOAT32_CONE_PRECISION / max(ratio**2, tol.tiny)
        if err > TINY_LIGHT_NOTICE:
            notice(
                f"notice: light '{light.name}' subtends only {ratio:.2g} rad from the camera target: Mitsuba's "
                f"float32 cone sampling makes its irradiance uncertain by about {err:.1%}; a larger radius "
                "with the same pi r^2 L gives the same light to far surfaces"
            )
    spheres_lit = any(isinstance(lt, SphereLight) for lt in scene.lights)  # point/directional: no mirror image
    if batches < 16 and spheres_lit and any(isinstance(getattr(o, "material", None), Plastic) for o in scene.shapes):
        notice(
            f"notice: {batches} batches: smooth plastic shapes reflect the small lights, and the rare bright "
            "caustic paths make standard errors from few batches optimistic (docs/hard_cases.md); use 16 or more"
        )


def _render_to_target(
    scene: Scene,
    one: Callable[[int, int], np.ndarray],
    seed: int,
    slots: int,
    target: float,
    max_spp: int,
    max_time: float | None,
    on_batch: Any,
) -> tuple[Batches, list[int], float]:
    """``--target-se``: grow ``slots`` equal-weight batches in rounds until every patch's relative SE ≤ target.

    Round 0 gives each slot ``PILOT_SPP`` samples. After each round the
    samples every slot still needs are predicted from the measured error
    (SE ∝ 1/√spp), with 10% to spare and at least half again what the slot has,
    and the next round adds them to every slot (a sample-weighted mean, so the
    slots stay independent and of equal weight). Slot b of round r is batch
    r·slots + b of the seed scheme. Returns (the slots, spp added per round, the achieved SE).
    """
    ids, _ = id_map(scene)
    if not any(obj.role in PATCH_ROLES and (ids == k).any() for k, obj in enumerate(scene.objects, start=1)):
        raise SceneError("render --target-se", "the scene shows no standard_patch or comparison_patch region")
    t0 = time.perf_counter()
    acc: Batches | None = None
    rounds: list[int] = []
    add, achieved = PILOT_SPP, math.inf
    while True:
        done = 0 if acc is None else acc.spp_per_batch * slots
        if done + add * slots > max_spp or (max_time is not None and rounds and time.perf_counter() - t0 > max_time):
            bound = f"{max_spp} spp" if done + add * slots > max_spp else f"{max_time:g} s"
            raise SceneError(
                "render --target-se",
                f"target {target:g} not reached within {bound} (relative SE {achieved:.3g} after {done} spp)",
            )
        new = render_batches(one, seed, add, slots, first=len(rounds) * slots, on_batch=on_batch)
        acc = new if acc is None else _merge(acc, new)
        rounds.append(add)
        achieved = patch_rel_se(scene, ids, acc.stack())
        if achieved <= target:
            return acc, rounds, achieved
        n = acc.spp_per_batch
        add = max(math.ceil(1.1 * n * (achieved / target) ** 2) - n, math.ceil(n / 2))


def _merge(a: Batches, b: Batches) -> Batches:
    """Slot-wise sample-weighted mean of two rounds (the slots keep equal sample counts)."""
    na, nb = a.spp_per_batch, b.spp_per_batch
    imgs = [(x * na + y * nb) / (na + nb) for x, y in zip(a.images, b.images, strict=True)]
    return Batches(na + nb, imgs, a.seeds + b.seeds, a.times_s + b.times_s)


def render_reference(
    scene: Scene,
    *,
    spp: int | None = None,
    seed: int | None = None,
    batches: int = 16,
    variant: str = "auto",
    threads: int | None = None,
    sampler: str = "independent",
    rfilter: str = "gaussian",
    progress: bool = False,
    notice: Callable[[str], None] | None = None,
    target_se: float | None = None,
    max_spp: int | None = None,
    max_time_s: float | None = None,
) -> RenderResult:
    """Path-trace ``scene`` with Mitsuba 3 and attach Monte Carlo error bars.

    The ``spp`` samples per pixel are split into ``batches`` independent
    renders of ``ceil(spp / batches)`` samples, seeded by
    :func:`scene_ir.stats.batch_seed`; the spread of the batches gives the
    per-pixel and per-region standard errors.

    With ``target_se`` (a relative standard error, e.g. 0.002), ``spp`` is not
    used: ``batches`` (at least 4) equal batches grow in rounds, sized from the
    measured error, until the relative standard error of every patch region's
    mean luminance (roles ``standard_patch`` and ``comparison_patch``) is at or
    below it (see :func:`_render_to_target`); ``max_spp`` (default 2^20) and
    ``max_time_s`` bound the work, and reaching a bound first raises
    :class:`SceneError`.

    Returns a :class:`scene_ir.result.RenderResult` with ``stderr`` and ``batches``.
    """
    notice = notice or (lambda msg: print(msg, file=sys.stderr))
    spp = scene.render.spp if spp is None else spp
    seed = scene.render.seed if seed is None else seed
    if spp < 1:
        raise SceneError("render", f"spp must be >= 1 (got {spp})")
    if batches < 1:
        raise SceneError("render", f"batches must be >= 1 (got {batches})")
    batches = min(batches, spp)
    per_batch = -(-spp // batches)
    used_variant = choose_variant(variant, notice=notice)
    frame = render_frame(scene)
    # A scene far from the origin, or very small or large, is rendered re-framed
    # (same image; see scene_ir.frame): Mitsuba's float32 ray offsets would
    # otherwise swallow small gaps.
    rscene = transform(scene, *frame) if frame else scene
    _warn_limits(scene, rscene, batches, notice)
    mi, dr = _import_mitsuba()
    n_threads = threads or os.cpu_count() or 1
    dr.set_thread_count(n_threads)
    t0 = time.perf_counter()
    mscene = load(to_mitsuba_dict(rscene, spp=per_batch, sampler=sampler, rfilter=rfilter))
    t_load = time.perf_counter() - t0
    target = None if target_se is None else (target_se, max_spp or 2**20, max_time_s)
    out, rounds, achieved = _render_loop(scene, mi, mscene, seed, per_batch, batches, target, progress)
    imgs = out.stack()
    per_batch = out.spp_per_batch
    mean, se = pixel_stats(imgs)
    ids, _ = id_map(scene)
    meta = {
        "renderer": "mitsuba",
        "mitsuba_version": mi.__version__,
        "drjit_version": dr.__version__,
        "variant": used_variant,
        "threads": n_threads,
        "integrator": "path",
        "max_depth": scene.render.max_depth,
        "sampler": sampler,
        "rfilter": rfilter,
        "env_sampling_weight": ENV_SAMPLING_WEIGHT,
        "rr_depth": RR_DEPTH,
        "light_weights": LIGHT_WEIGHTS,
        "spp": per_batch * len(imgs),
        "spp_requested": spp,
        "batches": len(imgs),
        "spp_per_batch": per_batch,
        "seed": seed,
        "seeds": out.seeds,
        "seed_scheme": "batch b: (seed * 100003 + b) mod 2^32; --target-se round r slot j is batch r * batches + j",
        "frame": None if frame is None else {"offset": list(frame[0]), "scale": frame[1]},
        "target_se": target_se,
        "achieved_patch_rel_se": achieved,
        "target_rounds_spp_per_batch": rounds,
        "width": scene.camera.width,
        "height": scene.camera.height,
        "load_s": t_load,
        "batch_s": out.times_s,
        "first_batch_s": out.times_s[0],
        "render_s": sum(out.times_s),
        "wall_s": time.perf_counter() - t0,
    }
    return RenderResult(
        luminance=mean.astype(np.float32),
        stderr=se.astype(np.float32),
        batches=imgs,
        ids=ids,
        regions=region_stats(scene, ids, imgs),
        legend=legend(scene),
        meta=meta,
    )


def _render_loop(
    scene: Scene, mi: Any, mscene: Any, seed: int, per_batch: int, batches: int, target: Any, progress: bool
) -> tuple[Batches, list[int] | None, float | None]:
    """``batches`` batches of ``per_batch`` samples, or (``target``) adaptive rounds; with a progress bar on request."""
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=None if target else batches * per_batch, unit="spp", desc="mitsuba", file=sys.stderr, leave=False
        )

    def one(s: int, n: int) -> np.ndarray:
        return np.asarray(mi.render(mscene, seed=s, spp=n), dtype=np.float32)[..., 0]  # forces evaluation

    tick = (lambda b: bar.update(b.spp_per_batch)) if bar else None
    try:
        if target is None:
            return render_batches(one, seed, per_batch, batches, on_batch=tick), None, None
        return _render_to_target(scene, one, seed, max(batches, 4), *target, tick)
    finally:
        if bar:
            bar.close()


# --------------------------------------------------------------------------- denoised tier (biased, opt-in)

#: Samples per pixel of the albedo / normal guide images (primary rays only: cheap).
GUIDE_SPP = 64
#: Mitsuba's Gaussian reconstruction filter has σ = 0.5 px; a box-filtered image blurred by a Gaussian of
#: σ² = 0.5² − 1/12 (the box's own variance) has the same second moment, so the denoised image is brought
#: back to the reference's filter (measured: halves the whole-image relative MSE, docs/bench).
FILTER_MATCH_SIGMA_PX = math.sqrt(0.25 - 1.0 / 12.0)


def render_guides(scene: Scene, spp: int = GUIDE_SPP) -> tuple[np.ndarray, np.ndarray]:
    """(albedo (H, W, 3), shading normal (H, W, 3)) from Mitsuba's ``aov`` integrator, box filter, float32."""
    mi, _ = _import_mitsuba()
    frame = render_frame(scene)
    d = to_mitsuba_dict(transform(scene, *frame) if frame else scene, spp=spp, rfilter="box")
    d["integrator"] = {"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"}
    img = np.asarray(mi.render(load(d), spp=spp), dtype=np.float32)
    return np.ascontiguousarray(img[..., 0:3]), np.ascontiguousarray(img[..., 3:6])


def denoise_luminance(lum: np.ndarray, albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Intel Open Image Denoise (RT filter, HDR, high quality) on a luminance image fed as three equal channels."""
    try:
        import pyoidn
    except ImportError:
        raise SceneError("--denoise", "needs Intel Open Image Denoise: pip install pyoidn") from None
    col = np.ascontiguousarray(np.repeat(np.maximum(lum, 0.0)[..., None], 3, axis=2), dtype=np.float32)
    return pyoidn.denoise(col, albedo=albedo, normal=normal, hdr=True, quality="high").mean(axis=2)


def denoised_image(scene: Scene, lum: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """A box-filtered render of ``scene`` denoised: guides, OIDN, filter match; and the steps' times (s)."""
    from scipy.ndimage import gaussian_filter

    t0 = time.perf_counter()
    albedo, normal = render_guides(scene)
    t1 = time.perf_counter()
    den = denoise_luminance(lum, albedo, normal)
    t2 = time.perf_counter()
    out = gaussian_filter(den, FILTER_MATCH_SIGMA_PX, mode="nearest", truncate=4.0).astype(np.float32)
    return out, {"guides_s": t1 - t0, "denoise_s": t2 - t1}


def render_denoised(scene: Scene, *, spp: int | None = None, **options: Any) -> RenderResult:
    """A denoised render (biased): box-filtered path tracing, OIDN with albedo and normal guides, filter match.

    The box filter keeps pixel noise independent, which the denoiser needs: on Mitsuba's Gaussian
    filter's correlated noise OIDN changes almost nothing (measured: mean |change| 0.6% against 17%
    noise at 16 spp). The raw render's regions (with standard errors) stay in ``meta['raw_regions']``;
    the denoised image has no standard error.
    """
    raw = render_reference(scene, spp=spp, rfilter="box", **options)
    t0 = time.perf_counter()
    lum, times = denoised_image(scene, raw.luminance)
    meta = {
        **raw.meta,
        "denoised": True,
        "denoiser": "Intel Open Image Denoise (pyoidn), RT filter, hdr, quality high, albedo + normal guides",
        "guide_spp": GUIDE_SPP,
        "filter_match_sigma_px": FILTER_MATCH_SIGMA_PX,
        "standard_errors": "not applicable: the denoised image is biased and its pixels are not independent; "
        "raw_regions gives the undenoised render's means ± SE",
        "raw_regions": raw.regions,
        **times,
        "wall_s": raw.meta["wall_s"] + (time.perf_counter() - t0),
    }
    approx = [
        {
            "item": "denoising",
            "approximation": "box-filtered path tracing, then Intel Open Image Denoise with albedo and normal "
            f"guides ({GUIDE_SPP} spp), then a Gaussian blur of sigma {FILTER_MATCH_SIGMA_PX:.3f} px to match the "
            "reference's reconstruction filter",
            "error": "biased: see docs/bench for per-region bias and edge-pixel error; no standard errors",
        }
    ]
    regions = region_stats(scene, raw.ids, lum)
    return RenderResult(lum, raw.ids, regions, raw.legend, meta, approximations=approx)
