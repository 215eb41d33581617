"""The physically based reference render: linear luminance in independent batches, with per-pixel and
per-region standard errors, at a fixed spp or grown to a target standard error."""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.frame import render_frame, transform
from scene_ir.ir import Scene
from scene_ir.raycast import id_map
from scene_ir.result import RenderResult
from scene_ir.stats import (
    PATCH_ROLES,
    Batches,
    batch_seed,
    channel_region_stats,
    legend,
    patch_rel_se,
    pixel_stats,
    region_stats,
)

from .channels import ChannelPlan, channel_plan
from .limits import warn_limits
from .meta import ReferenceMeta
from .options import GUIDED_INTEGRATOR, MAX_SPP, MIN_TARGET_BATCHES, MitsubaOptions, TargetSE, guide_training
from .session import MitsubaSession
from .spectra import approximations
from .variant import resolve_variant

__all__ = ["render_reference", "SEED_SCHEME"]

#: How the sidecar's ``seeds`` were made (:func:`scene_ir.stats.batch_seed`).
SEED_SCHEME = "batch b: (seed * 100003 + b) mod 2^32; --target-se round r slot j is batch r * batches + j"


def _stderr(msg: str) -> None:
    """The default notice: a message on the ``exporters`` logger (the CLI prints it; a library user decides)."""
    logging.getLogger("exporters.mitsuba").warning(msg)


def render_reference(
    scene: Scene,
    *,
    spp: int | None = None,
    seed: int | None = None,
    batches: int = 16,
    options: MitsubaOptions | None = None,
    target: TargetSE | None = None,
    progress: bool = False,
    notice: Callable[[str], None] | None = None,
    variant: str | None = None,
    threads: int | None = None,
    sampler: str | None = None,
    rfilter: str | None = None,
    target_se: float | None = None,
    max_spp: int | None = None,
    max_time_s: float | None = None,
) -> RenderResult:
    """Path-trace ``scene`` with Mitsuba 3 and attach Monte Carlo error bars.

    The ``spp`` samples per pixel are split into ``batches`` independent
    renders of ``ceil(spp / batches)`` samples, seeded by
    :func:`scene_ir.stats.batch_seed`; the spread of the batches gives the
    per-pixel and per-region standard errors. With a ``target`` (:class:`TargetSE`)
    ``spp`` is not used: at least 4 equal batches grow in rounds until every patch
    region's relative standard error is at or below it (:func:`_render_to_target`).
    With ``options.integrator`` ``guidedpath`` (``render --guided``) a guide is
    trained first on seeds of its own (:func:`_set_guide`).

    Parameters
    ----------
    options
        How to render (:class:`MitsubaOptions`, default the reference's); the
        sidecar records the resolved copy.
    variant, threads, sampler, rfilter
        Shorthands that override those fields of ``options``.
    target_se, max_spp, max_time_s
        Shorthand for ``target=TargetSE(target_se, max_spp, max_time_s)`` (``max_time_s`` in s).
    notice
        Hears one-line notices (default: printed on stderr).

    Returns a :class:`scene_ir.result.RenderResult` with ``stderr`` and ``batches``; its ``meta`` is a
    :class:`~exporters.mitsuba.meta.ReferenceMeta`.
    """
    if target is None and target_se is not None:
        target = TargetSE(target_se, max_spp=max_spp or MAX_SPP, max_time_s=max_time_s)
    opts = (options or MitsubaOptions()).overridden(variant=variant, threads=threads, sampler=sampler, rfilter=rfilter)
    return _render(scene, spp, seed, batches, opts, target, progress, notice or _stderr)


def _counts(scene: Scene, spp: int | None, seed: int | None, batches: int) -> tuple[int, int, int, int]:
    """(spp, seed, batches, spp per batch) of a render: None takes the scene's hint; bad counts are one line."""
    spp = scene.render.spp if spp is None else spp
    seed = scene.render.seed if seed is None else seed
    if spp < 1:
        raise SceneError("render", f"spp must be >= 1 (got {spp})")
    if batches < 1:
        raise SceneError("render", f"batches must be >= 1 (got {batches})")
    batches = min(batches, spp)
    return spp, seed, batches, -(-spp // batches)


def _render(
    scene: Scene,
    spp: int | None,
    seed: int | None,
    batches: int,
    opts: MitsubaOptions,
    target: TargetSE | None,
    progress: bool,
    notice: Callable[[str], None],
) -> RenderResult:
    """:func:`render_reference` once its arguments are resolved: re-frame, load, (train,) render the batches."""
    spp, seed, batches, per_batch = _counts(scene, spp, seed, batches)
    need = channel_plan(scene, "auto", opts.channels)
    opts = opts.overridden(variant=resolve_variant(opts.variant, notice, need.kind), channels=need.channels)
    frame = render_frame(scene)
    # A scene far from the origin, or very small or large, is rendered re-framed
    # (same image; see scene_ir.frame): Mitsuba's float32 ray offsets would
    # otherwise swallow small gaps.
    rscene = transform(scene, *frame) if frame else scene
    warn_limits(scene, rscene, batches, notice)
    t0 = time.perf_counter()
    with MitsubaSession.of_scene(rscene, opts, spp=per_batch) as session:
        t_load = time.perf_counter() - t0
        guide = None
        if session.options.integrator == GUIDED_INTEGRATOR:
            guide = _set_guide(session, scene, seed, None if target else per_batch * batches, batches, target)
        plan = channel_plan(rscene, session.options.variant, session.options.channels)
        render = None if plan.plain else (lambda s, n: plan.convert(session.render_image(s, n)))
        out, rounds, achieved = _render_loop(scene, session, seed, per_batch, batches, target, progress, render)
    run = {
        "guide": guide,
        "spp_requested": spp,
        "seed": seed,
        "frame": frame,
        "target": target,
        "achieved_patch_rel_se": achieved,
        "target_rounds_spp_per_batch": rounds,
        "load_s": t_load,
    }
    if not plan.plain:
        run["colour_approximations"] = approximations(scene, plan.kind, plan.channels)
    return _result(scene, session, out, run, t0, plan)


def _set_guide(
    session: MitsubaSession, scene: Scene, seed: int, spp: int | None, batches: int, target: TargetSE | None
) -> dict:
    """Train the guide of ``session``'s ``guidedpath`` integrator (:func:`exporters.mitsuba.options.guide_training`
    for ``spp``; None: a target-SE render) and set it; returns its sidecar record. Its seeds must be none of the
    batch seeds the render can use, so that the batches stay independent of the guide and of each other."""
    from .guided import set_trained_guide

    settings = guide_training(scene.camera.width * scene.camera.height, spp)
    used = batches if target is None else max(batches, MIN_TARGET_BATCHES) + target.max_spp // target.pilot_spp
    seeds = (batch_seed(seed, b) for b in range(used))
    table = set_trained_guide(session.mitsuba_scene, seeds, "render --guided", **settings)
    return {**settings, **table.meta, "voxel_grid": list(table.res)}


def _result(
    scene: Scene, session: MitsubaSession, out: Batches, run: dict, t0: float, plan: ChannelPlan | None = None
) -> RenderResult:
    """The render result of finished batches: mean, per-pixel SE, regions and the sidecar record.

    Batches of (H, W, 1 + C) images (a colour render: Y, then the ``plan``'s channels) give the result's
    ``channels``, ``colour``, ``colour_stderr`` and ``colour_batches`` and per-channel regions."""
    imgs = out.stack()
    colour = None
    if imgs.ndim == 4:
        imgs, colour = imgs[..., 0], np.ascontiguousarray(np.moveaxis(imgs[..., 1:], -1, 1))  # (B, C, H, W)
    mean, se = pixel_stats(imgs)
    ids, _ = id_map(scene)
    meta = ReferenceMeta(
        versions=session.versions,
        options=session.options,
        spp=out.spp_per_batch * len(imgs),
        batches=len(imgs),
        spp_per_batch=out.spp_per_batch,
        seeds=out.seeds,
        seed_scheme=SEED_SCHEME,
        width=scene.camera.width,
        height=scene.camera.height,
        batch_s=out.times_s,
        wall_s=time.perf_counter() - t0,
        **run,
    )
    if colour is None:
        return RenderResult(
            luminance=mean.astype(np.float32),
            stderr=se.astype(np.float32),
            batches=imgs,
            ids=ids,
            regions=region_stats(scene, ids, imgs),
            legend=legend(scene),
            meta=meta,
        )
    names = plan.names
    cmean, cse = pixel_stats(colour)
    return RenderResult(
        luminance=mean.astype(np.float32),
        stderr=se.astype(np.float32),
        batches=imgs,
        ids=ids,
        regions=channel_region_stats(scene, ids, colour, names, None if "Y" in names else imgs),
        legend=legend(scene),
        meta=meta,
        channels=names,
        colour=cmean.astype(np.float32),
        colour_stderr=cse.astype(np.float32),
        colour_batches=colour,
    )


def _render_loop(
    scene: Scene,
    session: MitsubaSession,
    seed: int,
    per_batch: int,
    batches: int,
    target: TargetSE | None,
    progress: bool,
    render: Callable[[int, int], np.ndarray] | None = None,
) -> tuple[Batches, list[int] | None, float | None]:
    """``batches`` batches of ``per_batch`` samples, or (``target``) adaptive rounds; with a progress bar on request.

    ``render``: what renders one batch (default the session's luminance); it may return (H, W, C) images whose
    channel 0 is the luminance that ``target`` is measured on (the comparison response's channels ride along).
    """
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=None if target else batches * per_batch, unit="spp", desc="mitsuba", file=sys.stderr, leave=False
        )
    tick = (lambda b: bar.update(b.spp_per_batch)) if bar else None
    try:
        if target is None:
            return session.batches(seed, per_batch, batches, on_batch=tick, render=render), None, None
        return _render_to_target(scene, session, seed, max(batches, MIN_TARGET_BATCHES), target, tick, render)
    finally:
        if bar:
            bar.close()


def _render_to_target(
    scene: Scene,
    session: MitsubaSession,
    seed: int,
    slots: int,
    target: TargetSE,
    on_batch: Callable[[Batches], None] | None,
    render: Callable[[int, int], np.ndarray] | None = None,
) -> tuple[Batches, list[int], float]:
    """``--target-se``: grow ``slots`` equal-weight batches in rounds until every patch's relative SE ≤ target.

    Round 0 gives each slot ``target.pilot_spp`` samples. After each round the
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
    add, achieved = target.pilot_spp, math.inf
    max_time = target.max_time_s
    while True:
        done = 0 if acc is None else acc.spp_per_batch * slots
        over_spp = done + add * slots > target.max_spp
        if over_spp or (max_time is not None and rounds and time.perf_counter() - t0 > max_time):
            bound = f"{target.max_spp} spp" if over_spp else f"{max_time:g} s"
            raise SceneError(
                "render --target-se",
                f"target {target.target:g} not reached within {bound} (relative SE {achieved:.3g} after {done} spp)",
            )
        new = session.batches(seed, add, slots, first=len(rounds) * slots, on_batch=on_batch, render=render)
        acc = new if acc is None else _merge(acc, new)
        rounds.append(add)
        stack = acc.stack()
        achieved = patch_rel_se(scene, ids, stack if stack.ndim == 3 else stack[..., 0])
        if achieved <= target.target:
            return acc, rounds, achieved
        n = acc.spp_per_batch
        add = max(math.ceil(1.1 * n * (achieved / target.target) ** 2) - n, math.ceil(n / 2))


def _merge(a: Batches, b: Batches) -> Batches:
    """Slot-wise sample-weighted mean of two rounds (the slots keep equal sample counts; images of any shape)."""
    na, nb = a.spp_per_batch, b.spp_per_batch
    imgs = [(x * na + y * nb) / (na + nb) for x, y in zip(a.images, b.images, strict=True)]
    return Batches(na + nb, imgs, a.seeds + b.seeds, a.times_s + b.times_s)
