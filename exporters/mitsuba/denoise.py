"""The denoised tier (biased, opt-in): box-filtered path tracing, Intel Open Image Denoise with albedo and
normal guides, then a Gaussian blur that brings the image back to the reference's filter."""

from __future__ import annotations

import math
import time
from typing import Any, cast

import numpy as np

from scene_ir.colour import require_grey
from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, transform
from scene_ir.ir import Scene
from scene_ir.records import Approximation
from scene_ir.result import RenderResult
from scene_ir.stats import region_stats

from .meta import DenoisedMeta, ReferenceMeta
from .options import MitsubaOptions
from .reference import render_reference
from .scene import to_mitsuba_dict
from .session import MitsubaSession

__all__ = [
    "GUIDE_SPP",
    "FILTER_MATCH_SIGMA_PX",
    "render_guides",
    "denoise_luminance",
    "denoised_image",
    "render_denoised",
]

#: Samples per pixel of the albedo / normal guide images (primary rays only: cheap).
GUIDE_SPP = 64
#: Mitsuba's Gaussian reconstruction filter has σ = 0.5 px; a box-filtered image blurred by a Gaussian of
#: σ² = 0.5² − 1/12 (the box's own variance) has the same second moment, so the denoised image is brought
#: back to the reference's filter (measured: halves the whole-image relative MSE, docs/bench).
FILTER_MATCH_SIGMA_PX = math.sqrt(0.25 - 1.0 / 12.0)
#: The guides: Mitsuba's ``aov`` integrator, albedo then shading normal.
GUIDE_INTEGRATOR = {"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"}


def render_guides(
    scene: Scene, spp: int = GUIDE_SPP, options: MitsubaOptions | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(albedo (H, W, 3), shading normal (H, W, 3)) from Mitsuba's ``aov`` integrator, box filter, float32.

    ``options``: only its ``variant`` and ``threads`` are used (default: the active variant).
    """
    frame = render_frame(scene)
    plain = to_mitsuba_dict(transform(scene, *frame) if frame else scene, spp=spp, rfilter="box")
    opts = (options or MitsubaOptions(variant=None)).overridden(rfilter="box")
    with MitsubaSession({**plain, "integrator": GUIDE_INTEGRATOR}, opts) as session:
        img = session.render_image(0, spp)
    return np.ascontiguousarray(img[..., 0:3]), np.ascontiguousarray(img[..., 3:6])


def denoise_luminance(lum: np.ndarray, albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Intel Open Image Denoise (RT filter, HDR, high quality) on a luminance image fed as three equal channels."""
    try:
        import pyoidn
    except ImportError:
        raise SceneError("--denoise", "needs Intel Open Image Denoise: pip install pyoidn") from None
    col = np.ascontiguousarray(np.repeat(np.maximum(lum, 0.0)[..., None], 3, axis=2), dtype=np.float32)
    return pyoidn.denoise(col, albedo=albedo, normal=normal, hdr=True, quality="high").mean(axis=2)


def denoised_image(
    scene: Scene, lum: np.ndarray, options: MitsubaOptions | None = None
) -> tuple[np.ndarray, dict[str, float]]:
    """A box-filtered render of ``scene`` denoised: guides, OIDN, filter match; and the steps' times (s).

    ``options``: variant and threads of the guide render (:func:`render_guides`).
    """
    from scipy.ndimage import gaussian_filter

    t0 = time.perf_counter()
    albedo, normal = render_guides(scene, options=options)
    t1 = time.perf_counter()
    den = denoise_luminance(lum, albedo, normal)
    t2 = time.perf_counter()
    out = gaussian_filter(den, FILTER_MATCH_SIGMA_PX, mode="nearest", truncate=4.0).astype(np.float32)
    return out, {"guides_s": t1 - t0, "denoise_s": t2 - t1}


def render_denoised(scene: Scene, *, spp: int | None = None, **options: Any) -> RenderResult:
    """A denoised render (biased): box-filtered path tracing, OIDN with albedo and normal guides, filter match.

    ``options`` are :func:`exporters.mitsuba.render_reference`'s keywords (its ``rfilter`` is always box).
    The box filter keeps pixel noise independent, which the denoiser needs: on Mitsuba's Gaussian
    filter's correlated noise OIDN changes almost nothing (measured: mean |change| 0.6% against 17%
    noise at 16 spp). The raw render's regions (with standard errors) stay in ``meta.raw_regions`` (a :class:`DenoisedMeta`);
    the denoised image has no standard error.
    """
    require_grey(scene, "--denoise", "denoises")  # a luminance denoiser (for now: #25)
    raw = render_reference(scene, spp=spp, **{**options, "rfilter": "box"})
    raw_meta = cast(ReferenceMeta, raw.meta)
    t0 = time.perf_counter()
    used = MitsubaOptions(variant=raw_meta.options.variant, threads=raw_meta.options.threads)
    lum, times = denoised_image(scene, raw.luminance, used)
    meta = DenoisedMeta(
        raw=raw_meta,
        raw_regions=raw.regions,
        guide_spp=GUIDE_SPP,
        filter_match_sigma_px=FILTER_MATCH_SIGMA_PX,
        times=times,
        wall_s=raw_meta.wall_s + (time.perf_counter() - t0),
    )
    approx = [
        Approximation(
            "denoising",
            "denoising",
            "box-filtered path tracing, then Intel Open Image Denoise with albedo and normal "
            f"guides ({GUIDE_SPP} spp), then a Gaussian blur of sigma {FILTER_MATCH_SIGMA_PX:.3f} px to match the "
            "reference's reconstruction filter",
            "biased: see docs/bench for per-region bias and edge-pixel error; no standard errors",
        )
    ]
    regions = region_stats(scene, raw.ids, lum)
    return RenderResult(lum, raw.ids, regions, raw.legend, meta, approximations=approx)
