"""``render --comparison-response``: the reference render split by reflections off the comparison patch.

One render with the ``stimuluspath`` integrator (:mod:`.stimulus`, Mitsuba's
``path`` estimator that also returns C0 … C3) gives the usual reference (their
sum, with its batches and error bars) and the channels from which
:func:`scene_ir.response.synthesize` makes the image at any albedo of the patch.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from scene_ir.colour import require_grey
from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, transform
from scene_ir.ir import Scene
from scene_ir.response import comparison_patch
from scene_ir.result import RenderResult
from scene_ir.stats import Batches

from .limits import warn_limits
from .options import MitsubaOptions, TargetSE
from .reference import _render_loop, _result, _stderr
from .scene import STIMULUS_INTEGRATOR
from .session import MitsubaSession
from .variant import resolve_variant

__all__ = ["Response", "render_response", "CHANNEL_NAMES"]

#: Channel names: paths with k = 0, 1, 2 and ≥ 3 (lumped) diffuse reflections off the comparison patch.
CHANNEL_NAMES = ("C0", "C1", "C2", "C3")


@dataclass(frozen=True)
class Response:
    """The comparison patch's response of one render.

    Attributes
    ----------
    patch
        The comparison patch's name.
    albedo0
        Its albedo α₀ in the rendered scene.
    batches
        (B, K, H, W) float32: channel k of each batch (:data:`CHANNEL_NAMES`).
    """

    patch: str
    albedo0: float
    batches: np.ndarray

    @property
    def mean(self) -> np.ndarray:
        """(K, H, W) float32: the per-pixel means over the batches."""
        return self.batches.mean(axis=0, dtype=np.float64).astype(np.float32)

    def to_json(self) -> dict:
        """The sidecar's record."""
        return {
            "patch": self.patch,
            "albedo0": self.albedo0,
            "channels": list(CHANNEL_NAMES),
            "batches": int(len(self.batches)),
            "synthesis": "I(a) = sum_k C_k (a/albedo0)^k; C3 holds k >= 3 (lumped, scaled by (a/albedo0)^3)",
        }


def render_response(
    scene: Scene,
    *,
    spp: int | None = None,
    seed: int | None = None,
    batches: int = 16,
    options: MitsubaOptions | None = None,
    target: TargetSE | None = None,
    progress: bool = False,
    notice: Callable[[str], None] | None = None,
) -> tuple[RenderResult, Response]:
    """The reference of ``scene`` (as :func:`exporters.mitsuba.render_reference`) and its response.

    With a ``target`` the batches grow in rounds until every patch's relative SE is at most it (as
    ``render --target-se``); the channels are merged with the same sample weights as the image.
    The integrator is ``stimuluspath`` whatever ``options.integrator`` says; the reference image is the
    sum of the channels. Raises :class:`SceneError` for a scene without one uniform diffuse comparison patch.
    """
    notice = notice or _stderr
    require_grey(scene, "--comparison-response", "renders")  # its channels are luminance (for now: #25)
    name, albedo0 = comparison_patch(scene)
    spp = scene.render.spp if spp is None else spp
    seed = scene.render.seed if seed is None else seed
    if spp < 1 or batches < 2:
        raise SceneError("render --comparison-response", f"needs spp >= 1 and batches >= 2 (got {spp}, {batches})")
    batches = min(batches, spp)
    per_batch = -(-spp // batches)
    opts = (options or MitsubaOptions()).overridden(integrator=STIMULUS_INTEGRATOR, integrator_props=(("patch", name),))
    opts = opts.overridden(variant=resolve_variant(opts.variant, notice))
    if str(opts.variant).startswith("scalar"):
        raise SceneError("render --comparison-response", f"needs an llvm_* or cuda_* variant (got {opts.variant})")
    frame = render_frame(scene)
    rscene = transform(scene, *frame) if frame else scene
    warn_limits(scene, rscene, batches, notice)
    k = len(CHANNEL_NAMES)
    t0 = time.perf_counter()
    with MitsubaSession.of_scene(rscene, opts, spp=per_batch) as session:
        t_load = time.perf_counter() - t0

        def render(s: int, n: int) -> np.ndarray:
            return session.render_image(s, n)[..., : 1 + k]  # (H, W, 1 + K): Y, then the AOVs

        out, rounds, achieved = _render_loop(scene, session, seed, per_batch, batches, target, progress, render)
    stack = out.stack()  # (B, H, W, 1 + K)
    run = {
        "spp_requested": spp,
        "seed": seed,
        "frame": frame,
        "target": target,
        "achieved_patch_rel_se": achieved,
        "target_rounds_spp_per_batch": rounds,
        "load_s": t_load,
    }
    image = Batches(out.spp_per_batch, list(stack[..., 0]), out.seeds, out.times_s)
    channels = np.moveaxis(stack[..., 1:], -1, 1).astype(np.float32)  # (B, K, H, W)
    return _result(scene, session, image, run, t0), Response(name, albedo0, channels)
