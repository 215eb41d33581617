"""``render --comparison-response``: the reference render split by reflections off the comparison patch.

One render with the ``stimuluspath`` integrator (:mod:`.stimulus`, Mitsuba's
``path`` estimator that also returns C0 … C3) gives the usual reference (their
sum, with its batches and error bars) and the channels from which
:func:`scene_ir.response.synthesize` makes the image at any albedo of the patch.

A colour render (:class:`.channels.ChannelPlan` not plain) splits each bin further (``stimuluspath``'s
``split``): per R, G, B in an rgb variant, per (box band, film response function) in a spectral one
(:data:`scene_ir.response.RESPONSE_BANDS` bands), or in luminance where the film records Y. Its record
carries what :func:`scene_ir.response.synthesize_colour` needs: the components, the film bands, the band
edges and the render's linear map from film bands to its channels.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, transform
from scene_ir.ir import Scene
from scene_ir.response import RESPONSE_BANDS, comparison_patch, patch_value, value_json
from scene_ir.result import RenderResult
from scene_ir.stats import Batches

from .bins import BAND_NM, split_names
from .channels import ChannelPlan, channel_plan
from .limits import warn_limits
from .options import MitsubaOptions, TargetSE
from .reference import _render_loop, _result, _stderr
from .scene import STIMULUS_INTEGRATOR
from .session import MitsubaSession
from .spectra import approximations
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
        (B, K, H, W) float32: channel k of each batch (:data:`CHANNEL_NAMES`); a colour response
        (B, K, M, H, W), component m of ``colour["components"]``.
    colour
        None for a grey render; else the colour record (:func:`colour_record`) the sidecar adds.
    """

    patch: str
    albedo0: float
    batches: np.ndarray
    colour: dict[str, Any] | None = field(default=None)

    @property
    def mean(self) -> np.ndarray:
        """(K, H, W) float32: the per-pixel means over the batches."""
        return self.batches.mean(axis=0, dtype=np.float64).astype(np.float32)

    def to_json(self) -> dict:
        """The sidecar's record."""
        out = {
            "patch": self.patch,
            "albedo0": self.albedo0,
            "channels": list(CHANNEL_NAMES),
            "batches": int(len(self.batches)),
            "synthesis": "I(a) = sum_k C_k (a/albedo0)^k; C3 holds k >= 3 (lumped, scaled by (a/albedo0)^3)",
        }
        if self.colour is not None:
            out.update(self.colour)
            out["synthesis"] = _COLOUR_SYNTHESIS
        return out


_COLOUR_SYNTHESIS = (
    "film band f = sum_k sum_m C_{k,m} factor_{k,m}, factor = (rho_c/rho0_c)^k per RGB channel, or in a spectral "
    "render the S_f-weighted mean of (R/R0)^k over box band j (1 nm grid); channels = film bands @ to_channels"
)


def colour_record(plan: ChannelPlan, value0: Any) -> dict[str, Any]:
    """What a colour response's sidecar adds: split, components, film bands, band edges, the linear map."""
    split = "bands" if plan.kind == "spectral" else "Y" if plan.film_bands == ("Y",) else "RGB"
    bands = RESPONSE_BANDS if split == "bands" else 0
    names = split_names(split, bands, plan.film_bands)
    comps = ["Y"] if split == "Y" else [n[3:] for n in names if n.startswith("C0_")]
    eye = np.eye(len(plan.film_bands), dtype=np.float64)[:, None, :]  # F pixels of one unit film band each
    to = np.asarray(plan.convert(eye), dtype=np.float64).reshape(len(plan.film_bands), -1)
    edges = np.linspace(*BAND_NM, bands + 1)
    return {
        "reflectance0": value_json(value0),
        "split": split,
        "components": comps,
        "film_bands": list(plan.film_bands),
        "bands": bands,
        "bands_nm": [[float(a), float(b)] for a, b in zip(edges[:-1], edges[1:], strict=True)] if bands else [],
        "render_channels": list(plan.names),
        "to_channels": to.tolist(),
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
    name, albedo0 = comparison_patch(scene)
    spp = scene.render.spp if spp is None else spp
    seed = scene.render.seed if seed is None else seed
    if spp < 1 or batches < 2:
        raise SceneError("render --comparison-response", f"needs spp >= 1 and batches >= 2 (got {spp}, {batches})")
    batches = min(batches, spp)
    per_batch = -(-spp // batches)
    opts, plan = _options(scene, name, options or MitsubaOptions(), notice)
    if str(opts.variant).startswith("scalar"):
        raise SceneError("render --comparison-response", f"needs an llvm_* or cuda_* variant (got {opts.variant})")
    record = None if plan.plain else colour_record(plan, patch_value(scene)[1])
    frame = render_frame(scene)
    rscene = transform(scene, *frame) if frame else scene
    warn_limits(scene, rscene, batches, notice)
    k = len(CHANNEL_NAMES)
    t0 = time.perf_counter()
    session = MitsubaSession.of_scene(rscene, opts, spp=per_batch)
    if plan.kind == "spectral":
        _pad_film(session._dict["sensor"]["film"], len(plan.film_bands))
    with session:
        t_load = time.perf_counter() - t0
        if record is None:  # (H, W, 1 + K): Y, then the AOVs
            render = lambda s, n: session.render_image(s, n)[..., : 1 + k]  # noqa: E731
        else:
            render = _colour_render(session, plan, k * len(record["components"]))
        out, rounds, achieved = _render_loop(scene, session, seed, per_batch, batches, target, progress, render)
    stack = out.stack()  # (B, H, W, 1 + K) grey; (B, H, W, 1 + C + K·M) colour
    run = {
        "spp_requested": spp,
        "seed": seed,
        "frame": frame,
        "target": target,
        "achieved_patch_rel_se": achieved,
        "target_rounds_spp_per_batch": rounds,
        "load_s": t_load,
    }
    if record is None:
        image = Batches(out.spp_per_batch, list(stack[..., 0]), out.seeds, out.times_s)
        channels = np.moveaxis(stack[..., 1:], -1, 1).astype(np.float32)  # (B, K, H, W)
        return _result(scene, session, image, run, t0), Response(name, albedo0, channels)
    return _colour_result(scene, session, out, run, t0, plan, Response(name, albedo0, stack, record))


def _colour_result(
    scene: Scene, session: MitsubaSession, out: Batches, run: dict, t0: float, plan: ChannelPlan, raw: Response
) -> tuple[RenderResult, Response]:
    """A colour response's result and response from the stacked batches (``raw.batches``: (B, H, W, 1 + C + K·M))."""
    stack, record = raw.batches, raw.colour
    run["colour_approximations"] = approximations(scene, plan.kind, plan.channels)
    c = 1 + (0 if plan.channels == "Y" else len(plan.names))
    image = Batches(out.spp_per_batch, list(stack[..., :c] if c > 1 else stack[..., 0]), out.seeds, out.times_s)
    aovs = np.moveaxis(stack[..., c:], -1, 1).astype(np.float32)  # (B, K·M, H, W)
    channels = aovs.reshape(len(aovs), len(CHANNEL_NAMES), len(record["components"]), *aovs.shape[2:])
    result = _result(scene, session, image, run, t0, plan)
    return result, Response(raw.patch, raw.albedo0, channels, record)


def _options(
    scene: Scene, patch: str, options: MitsubaOptions, notice: Callable[[str], None]
) -> tuple[MitsubaOptions, ChannelPlan]:
    """The response's options (``stimuluspath`` with the patch and, for colour, its split) and channel plan."""
    need = channel_plan(scene, "auto", options.channels)
    if need.plain:  # exactly the grey response of old
        opts = options.overridden(integrator=STIMULUS_INTEGRATOR, integrator_props=(("patch", patch),))
        return opts.overridden(variant=resolve_variant(opts.variant, notice)), need
    variant = resolve_variant(options.variant, notice, need.kind)
    plan = channel_plan(scene, variant, need.channels)
    split = "bands" if plan.kind == "spectral" else "Y" if plan.film_bands == ("Y",) else "RGB"
    props: tuple = (("patch", patch), ("split", split))
    if split == "bands":
        props += (("bands", RESPONSE_BANDS), ("srfs", ",".join(plan.film_bands)))
    if plan.kind == "spectral":
        _, value0 = patch_value(scene)
        if not isinstance(value0, (int, float)) and value0.model == "rgb":
            raise SceneError(
                "render --comparison-response",
                "the comparison patch is RGB in a spectral render (Mitsuba upsamples it, so its spectrum is not "
                "known here): give it a grey value or a spectrum",
            )
    opts = options.overridden(integrator=STIMULUS_INTEGRATOR, integrator_props=props, variant=variant)
    return opts.overridden(channels=plan.channels), plan


#: Mitsuba 3.9 writes a Python integrator's AOVs from film channel 4 on (after R, G, B, W), whatever the film: a
#: specfilm (bands, AOVs, W) must have 4 bands for its AOVs to land in their own channels.
_FILM_CHANNELS = 4


def _pad_film(film: dict[str, Any], n: int) -> None:
    """Add ``4 - n`` padding bands (ȳ again) to a specfilm dict of ``n`` bands (:data:`_FILM_CHANNELS`).

    The padding changes only the film's wavelength sampling density (the sum of its bands), which the film and
    the AOVs both divide by: every band and AOV stays unbiased."""
    from scene_ir.colour import cmfs

    from .spectra import regular

    for i in range(n, _FILM_CHANNELS):
        film[f"band{i}_pad{i}"] = regular(cmfs("xyz")[:, 1])


def _colour_render(session: MitsubaSession, plan: ChannelPlan, n_aovs: int) -> Callable[[int, int], np.ndarray]:
    """One batch of a colour response: the film converted to Y and the channels, then the AOVs, (H, W, …)."""
    f = len(plan.film_bands)

    def render(s: int, n: int) -> np.ndarray:
        img = session.render_image(s, n)
        film = plan.convert(img[..., :f])
        film = film[..., None] if film.ndim == 2 else film
        first = _FILM_CHANNELS if plan.kind == "spectral" else f
        return np.concatenate([film, img[..., first : first + n_aovs]], axis=-1)

    return render
