"""One condition of a study, as its (Dask) worker runs it: build the scene, render every tier, export.

A condition's folder ``conditions/<id>/`` holds ``scene.json``, one bundle per tier the design names
(``ref.*`` for the reference, ``prev.*`` for the preview, …; :data:`scene_ir_app.tiers.TIERS`), the exports,
and ``condition.json``, written last: a condition whose ``condition.json`` names the same scene hash and
whose files all exist is done and is skipped by a rerun.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exporters.preview import PreviewOptions
from scene_ir.outputs import atomic_outputs
from scene_ir_app.study_design import Design, Reference, builder_function
from scene_ir_app.tiers import Tier, ViewerOptions, tier

__all__ = ["StudyJob", "run_condition", "reference_options", "tier_options", "tier_bundle"]


@dataclass(frozen=True)
class StudyJob:
    """One condition as its worker gets it: what to build and render, and where.

    Attributes
    ----------
    id : str
        The condition's id (:func:`condition_id`).
    builder : str
        The builder's name (a key of :data:`BUILDERS`).
    factors, fixed : dict
        The condition's factor values and the study's fixed arguments.
    reference : Reference or None
        The reference render's request (the ``reference`` and ``denoised`` tiers' options), or None.
    tiers : tuple of str
        The tiers to render, by name (:data:`scene_ir_app.tiers.TIERS`), each to its bundle ``<stem>.*``.
    exports : tuple of str
        Scene formats to export.
    folder : str
        The condition's folder (absolute).
    force : bool
        Render even when the folder holds the outputs of the same scene.
    cache : str or None
        The light-bake cache folder of the preview.
    """

    id: str
    builder: str
    factors: dict[str, Any]
    fixed: dict[str, Any]
    reference: Reference | None
    tiers: tuple[str, ...]
    exports: tuple[str, ...]
    folder: str
    force: bool = False
    cache: str | None = None

    @classmethod
    def of(
        cls, design: Design, condition: dict[str, Any], out: Path, *, force: bool, cache: str | Path | None
    ) -> StudyJob:
        """The job of one condition (an item of :func:`conditions`) of ``design``, in ``out/conditions/<id>``."""
        return cls(
            id=condition["id"],
            builder=design.builder,
            factors=condition["factors"],
            fixed=design.fixed,
            reference=design.outputs.reference,
            tiers=design.outputs.tier_names,
            exports=design.outputs.exports,
            folder=str((out / "conditions" / condition["id"]).resolve()),
            force=force,
            cache=None if cache is None else str(cache),
        )


def _patch_batches(result: Any, scene: Any) -> dict[str, tuple[np.ndarray, int]]:
    """Per patch (``standard``, ``comparison``): its region's batch means (B,) and its pixel count."""
    from scene_ir.stats import PATCH_ROLES

    per: dict[str, tuple[np.ndarray, int]] = {}
    for k, obj in enumerate(scene.objects, start=1):
        key = (obj.role or "").split("_")[0]
        mask = result.ids == k
        if obj.role in PATCH_ROLES and key not in per and mask.any():
            per[key] = (result.batches[:, mask].astype(np.float64).mean(axis=1), int(mask.sum()))
    return per


def _patch_stats(per: dict[str, tuple[np.ndarray, int]]) -> dict[str, Any]:
    """Patch means ± SE from their batch means, and their ratio ± SE (delta method with the batches' covariance)."""
    from scene_ir.stats import mean_se

    out: dict[str, Any] = {}
    for key, (b, pixels) in per.items():
        mean, se = mean_se(b)
        out[key] = {"mean": mean, "se": se, "pixels": pixels}
    if "standard" in per and "comparison" in per:
        s, c = per["standard"][0], per["comparison"][0]
        ms, mc = s.mean(), c.mean()
        cov = np.cov(np.stack([s, c])) / len(s)
        grad = np.array([1 / mc, -ms / mc**2])
        out["ratio"] = {"mean": float(ms / mc), "se": float(math.sqrt(max(grad @ cov @ grad, 0.0)))}
    return out


def _patches(views: list[tuple[str | None, Any, Any]]) -> dict[str, Any]:
    """Standard and comparison patch means ± SE and their ratio, from each view's (eye, result, scene).

    One camera: that view's. A stereo pair: the two eyes' batch means averaged batch by batch (both eyes
    render with the same seeds, so the spread of those averages is the SE of the pair's mean), and each
    eye's own under ``eyes``.
    """
    per = [(eye, _patch_batches(result, scene)) for eye, result, scene in views]
    if len(per) == 1:
        return _patch_stats(per[0][1])
    keys = set.intersection(*(set(p) for _, p in per))
    both = {k: (np.mean([p[k][0] for _, p in per], axis=0), sum(p[k][1] for _, p in per)) for k in keys}
    return {**_patch_stats(both), "eyes": {eye: _patch_stats(p) for eye, p in per}}


def _done(folder: Path, scene_hash: str) -> dict[str, Any] | None:
    """The condition record if the condition is complete for this scene, else None."""
    rec_path = folder / "condition.json"
    try:
        rec = json.loads(rec_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if rec.get("scene_sha256") != scene_hash or rec.get("status") != "done":
        return None
    if not all((folder / f).is_file() for f in rec.get("files", [])):
        return None
    return rec


def run_condition(job: StudyJob) -> dict[str, Any]:
    """Build, render, preview and export one condition into its folder.

    Parameters
    ----------
    job : StudyJob
        The condition.

    Returns
    -------
    dict
        The condition's record (as ``condition.json`` holds it); status
        ``'skipped'`` when the folder already held the complete outputs of
        the same scene (unless ``job.force``).

    Raises
    ------
    Exception
        Whatever the build or a render raised (Dask retries the condition).
    """
    from scene_ir.scenefile import dumps, scene_hash

    t0 = time.perf_counter()
    folder = Path(job.folder)
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "attempts.log").open("a") as f:  # one line per attempt, for the manifest
        f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')}\n")
    scene = builder_function(job.builder)(**job.fixed, **job.factors)
    h = scene_hash(scene)
    if not job.force:
        rec = _done(folder, h)
        if rec is not None:
            return {**rec, "status": "skipped"}
    files = _render_outputs(job, scene, folder)
    rec = {
        "id": job.id,
        "factors": job.factors,
        "scene_sha256": h,
        "status": "done",
        "files": sorted(files["names"]),
        "patches": files["patches"],
        "reference": files["reference_meta"],
        "wall_s": time.perf_counter() - t0,
    }
    with atomic_outputs() as outs:
        outs.write(folder / "scene.json", lambda p: p.write_text(dumps(scene), encoding="utf-8"))
        outs.write(folder / "condition.json", lambda p: p.write_text(json.dumps(rec, indent=1), encoding="utf-8"))
    return rec


def _render_outputs(job: StudyJob, scene: Any, folder: Path) -> dict[str, Any]:
    """Every tier's bundles and the exports of one condition (each written atomically).

    Each tier of ``job.tiers`` writes ``<its stem>.*`` (``ref.*``, ``prev.*``, …); a scene with a stereo rig
    gets one bundle per eye and tier (``ref.left.*``, ``ref.right.*``, …), rendered with the same seeds.
    The patches are the reference's.
    """
    from scene_ir.views import views
    from scene_ir_app.eyes import eye_record

    names: list[str] = ["scene.json"]
    rendered: list[tuple[str | None, Any, Any]] = []
    ref_meta: dict[str, Any] | None = None
    for eye, view in views(scene):
        for name in job.tiers:
            result, files = _tier_bundle(tier(name), job, view, folder, eye, eye_record(scene, eye))
            names += files
            if name == "reference":
                rendered.append((eye, result, view))
                meta = {k: result.meta[k] for k in ("variant", "spp", "batches", "seeds", "wall_s")}
                ref_meta = meta if eye is None else {**(ref_meta or {}), eye: meta}
    for ext in job.exports:
        import exporters

        exporters.export(scene, folder / f"scene.{ext}")
        names.append(f"scene.{ext}")
    return {"names": names, "patches": _patches(rendered) if rendered else {}, "reference_meta": ref_meta}


def _quiet(message: str) -> None:
    """A condition's notices are not reported (its record and files are)."""


def reference_options(ref: Reference) -> Any:
    """The ``reference`` (and ``denoised``) tier's options of a design's ``outputs.reference``."""
    from exporters.mitsuba.options import MAX_SPP, ReferenceOptions, TargetSE

    target = None
    if ref.target_se is not None:
        target = TargetSE(ref.target_se, max_spp=ref.max_spp or MAX_SPP, max_time_s=ref.max_time_s)
    return ReferenceOptions(
        spp=ref.spp,
        batches=ref.batches,
        target=target,
        comparison_response=ref.comparison_response,
        notice=_quiet,
    )


def tier_options(name: str, job: StudyJob) -> Any:
    """The options a condition's tier ``name`` renders with, from the design's ``outputs``."""
    if name in ("reference", "denoised"):
        return reference_options(job.reference)
    if name == "preview":
        return PreviewOptions(notice=_quiet, cache_dir=job.cache)
    return ViewerOptions(cache_dir=job.cache)


def _tier_bundle(
    t: Tier, job: StudyJob, scene: Any, folder: Path, eye: str | None, record: dict[str, Any]
) -> tuple[Any, list[str]]:
    """One view's bundle of tier ``t`` at ``<stem>[.<eye>].*``; (result, file names).

    ``record``: further sidecar keys (an eye's, :func:`scene_ir_app.eyes.eye_record`).
    """
    from scene_ir.bundle import eye_prefix

    # As ever: the reference's sidecar names the condition's scene file, the other tiers' name none.
    scene_file = str(folder / "scene.json") if t.name == "reference" else None
    prefix = eye_prefix(folder / t.stem, eye)
    return tier_bundle(t, tier_options(t.name, job), scene, prefix, record=record, scene_file=scene_file)


def tier_bundle(
    t: Tier,
    options: Any,
    scene: Any,
    prefix: Path,
    *,
    record: dict[str, Any] | None = None,
    scene_file: str | None = None,
) -> tuple[Any, list[str]]:
    """Render ``scene`` with tier ``t`` and write its bundle at ``prefix`` (with the comparison response's
    files when it has one); (result, file names). ``record``: further sidecar keys."""
    from scene_ir.bundle import bundle_paths, response_files, write_bundle

    paths = bundle_paths(prefix, error_bars=t.error_bars)
    result = t.render(scene, options)
    extra: tuple[dict, dict] = ({}, {}) if result.response is None else response_files(prefix, result.response)
    write_bundle(paths, result, scene, scene_file, extra={**extra[0], **(record or {})}, extra_files=extra[1])
    return result, [p.name for p in paths.values()] + [Path(p).name for p in extra[1]]
