"""``scene-ir study --dry-run``: the conditions of designs, with the time and disk each will take, from a calibration.

Nothing is written under the study folder. Each condition's first view (one camera, or the left eye of a
stereo pair: the eyes cost the same) is rendered once, small (:data:`CAL_WIDTH` pixels wide, aspect kept)
and short (:data:`CAL_BATCHES` batches of :data:`CAL_SPP_PER_BATCH` samples), with the design's renderer
(the comparison response's integrator when it asks for one), into a temporary folder that is deleted.
From it:

* **time per sample**: the batches' median time (the first batch, which compiles the kernels, left out)
  per sample and pixel, times the design's pixels;
* **samples**: the design's ``spp``, or for a ``target_se`` the samples at which the patches' relative SE
  reaches it: SE ∝ 1/√(spp · pixels of a patch), so spp = spp_cal · (SE_cal / target)² · pixels_cal /
  pixels, reached by the rounds ``render --target-se`` takes (played out on that prediction, so their
  overshoot is counted);
* **disk**: the calibration bundle's bytes, scaled by the pixels (and the batches for the batch files);
* **preview**: the calibration preview's bake time plus its drawing and shading scaled by the pixels.

The estimate is for one worker process (Mitsuba already uses every core); N workers on N machines
divide it by up to N.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scene_ir.ir import replace
from scene_ir.views import views

from .study_design import Design, builder_function, conditions

__all__ = ["CAL_WIDTH", "CAL_SPP_PER_BATCH", "CAL_BATCHES", "Estimate", "plan", "plan_lines"]

#: Calibration image width, pixels (height from the aspect ratio).
CAL_WIDTH = 48
#: Calibration samples per batch, and batches (16 batches: the patch SE it measures is good to about ±18%,
#: so the samples a target SE needs are good to about ±36%).
CAL_SPP_PER_BATCH = 16
CAL_BATCHES = 16


@dataclass(frozen=True)
class Estimate:
    """One condition's plan: what it renders and what that will cost.

    Attributes
    ----------
    study, id, factors
        The design's name, the condition's id and factor values.
    views
        Cameras rendered: 1, or 2 for a stereo pair.
    spp
        Samples per pixel of each view's reference (None: no reference).
    time_s
        Estimated wall time of the condition on one worker, s.
    disk_bytes
        Estimated bytes of its files.
    """

    study: str
    id: str
    factors: dict[str, Any]
    views: int
    spp: int | None
    time_s: float
    disk_bytes: int


def _calibration_scene(scene: Any) -> Any:
    """The first view of ``scene`` at the calibration size."""
    view = views(scene)[0][1]
    cam = view.camera
    w = min(CAL_WIDTH, cam.width)
    h = max(1, round(w * cam.height / cam.width))
    return replace(view, camera=replace(cam, width=w, height=h))


def _bytes(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_size for p in folder.iterdir() if p.is_file()}


def _calibrate_reference(design: Design, scene: Any, folder: Path) -> dict[str, Any]:
    """Render and write one small reference bundle of ``scene``; its timings, patch SE and file sizes."""
    from scene_ir.raycast import id_map
    from scene_ir.stats import patch_rel_se

    from .study_condition import reference_options, tier_bundle
    from .tiers import tier

    ref = design.outputs.reference.model_copy(
        update={"spp": CAL_SPP_PER_BATCH * CAL_BATCHES, "batches": CAL_BATCHES, "target_se": None}
    )
    t0 = time.perf_counter()
    result, _ = tier_bundle(tier("reference"), reference_options(ref), scene, folder / "ref")
    wall = time.perf_counter() - t0
    steady = statistics.median(result.meta["batch_s"][1:])
    ids, _ = id_map(scene)
    return {
        "s_per_sample_px": steady / (CAL_SPP_PER_BATCH * scene.camera.width * scene.camera.height),
        "overhead_s": wall - steady * CAL_BATCHES,
        "rel_se": patch_rel_se(scene, ids, result.batches),
        "bytes": _bytes(folder),
    }


def _spp(design: Design, cal: dict[str, Any], pixel_ratio: float) -> int:
    """Samples per pixel the design's reference will take (``pixel_ratio``: calibration pixels / design pixels).

    For a ``target_se``, the rounds of ``render --target-se`` (exporters.mitsuba.reference) played out on the
    predicted error, SE(n) = SE_cal · √(n_cal · pixel_ratio / n), so their overshoot is counted too.
    """
    from exporters.mitsuba.options import MIN_TARGET_BATCHES, PILOT_SPP

    ref = design.outputs.reference
    if ref.target_se is None:
        return int(ref.spp)
    slots = max(ref.batches, MIN_TARGET_BATCHES)
    n_cal = CAL_SPP_PER_BATCH * CAL_BATCHES * pixel_ratio

    def se(per_slot: int) -> float:
        return cal["rel_se"] * math.sqrt(n_cal / (per_slot * slots))

    n, add = 0, PILOT_SPP
    while n * slots < (ref.max_spp or math.inf):
        n += add
        if se(n) <= ref.target_se:
            break
        add = max(math.ceil(1.1 * n * (se(n) / ref.target_se) ** 2) - n, math.ceil(n / 2))
    return n * slots


def _disk(sizes: dict[str, int], pixel_ratio: float, batch_ratio: float) -> int:
    """Bytes of a full-size bundle from a calibration bundle's (batch files also scale with the batch count)."""
    return int(sum(b / pixel_ratio * (batch_ratio if ".batches." in n else 1.0) for n, b in sizes.items()))


def _estimate(design: Design, cond: dict[str, Any], cache: str | None) -> Estimate:
    """Calibrate one condition and scale the measurement to the design's size, samples and outputs."""
    scene = builder_function(design.builder)(**design.fixed, **cond["factors"])
    nviews = len(views(scene))
    cal_scene = _calibration_scene(scene)
    pixel_ratio = (cal_scene.camera.width * cal_scene.camera.height) / (scene.camera.width * scene.camera.height)
    time_s, disk, spp = 0.0, 0, None
    with tempfile.TemporaryDirectory(prefix="scene-ir-plan-") as tmp:
        ref = design.outputs.reference
        if ref is not None and "reference" in design.outputs.tier_names:
            cal = _calibrate_reference(design, cal_scene, Path(tmp))
            spp = _spp(design, cal, pixel_ratio)
            time_s += cal["overhead_s"] + cal["s_per_sample_px"] * spp * scene.camera.width * scene.camera.height
            disk += _disk(cal["bytes"], pixel_ratio, ref.batches / CAL_BATCHES)
        if "preview" in design.outputs.tier_names:
            from exporters.preview import PreviewOptions

            from .study_condition import tier_bundle
            from .tiers import tier

            prev = Path(tmp) / "prev"
            prev.mkdir()
            options = PreviewOptions(notice=lambda m: None, cache_dir=cache)
            result, _ = tier_bundle(tier("preview"), options, cal_scene, prev / "prev")
            m = result.meta
            time_s += m.setup_s + m.bake_s + (m.draw_s + m.shade_s) / pixel_ratio
            disk += _disk(_bytes(prev), pixel_ratio, 1.0)
    return Estimate(design.name, cond["id"], cond["factors"], nviews, spp, time_s * nviews, disk * nviews + 10_000)


def plan(designs: list[Design], cache: str | None = None) -> list[Estimate]:
    """Every condition of every design, with its estimated time and disk (see the module docstring)."""
    return [_estimate(d, c, cache) for d in designs for c in conditions(d)]


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} GB"


def plan_lines(estimates: list[Estimate], calibration_s: float) -> list[str]:
    """The dry run's printout: one line per condition, then the totals and the projection for N workers."""
    lines = []
    for e in estimates:
        factors = ", ".join(f"{k}={v}" for k, v in e.factors.items())
        spp = "no reference" if e.spp is None else f"{e.spp} spp"
        eyes = "" if e.views == 1 else f" x {e.views} eyes"
        lines.append(f"{e.study} {e.id} ({factors}): {spp}{eyes}, ~{e.time_s:.0f} s, ~{_size(e.disk_bytes)}")
    total = sum(e.time_s for e in estimates)
    lines.append(
        f"total: {len(estimates)} conditions, {sum(e.views for e in estimates)} views, ~{total / 60:.1f} min on one "
        f"worker (~{total / 120:.1f} min on 2, ~{total / 480:.1f} min on 8 machines), ~{_size(sum(e.disk_bytes for e in estimates))}"
    )
    lines.append(
        f"estimated from a {CAL_WIDTH}-pixel-wide calibration of each condition ({CAL_BATCHES} x {CAL_SPP_PER_BATCH} "
        f"spp, {calibration_s:.0f} s); nothing was written"
    )
    return lines
