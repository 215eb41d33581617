"""Studies: every condition of a design rendered reproducibly and resumably, on Dask (local or a cluster).

A design file (TOML) names a builder, the factors (full factorial) and the
fixed keyword arguments, and what to render. Each condition gets a stable id
(a hash of its factor values) and a folder ``conditions/<id>/`` holding
``scene.json``, the reference bundle (``ref.*``), the preview bundle
(``prev.*``), the exports, and ``condition.json``, written last: a condition
whose ``condition.json`` names the same scene hash and whose files all exist is
done and is skipped by a rerun.

Execution is Dask's (``dask.distributed``): by default a local cluster of one
worker process (Mitsuba already uses every core, so one render at a time);
``scheduler="tcp://HOST:8786"`` submits to an existing cluster whose workers
have this package installed. A failing condition is retried, then reported
failed with its one-line error; a condition whose worker dies is re-run
elsewhere by Dask. Outputs are written atomically, so nothing is ever half
written and a re-run never duplicates a finished condition.

The design file and its conditions are :mod:`scene_ir_app.study_design`'s
(re-exported here). Nothing here changes process-wide state: an
application calls :func:`quiet_third_party_loggers` itself.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import EYES
from scene_ir.outputs import atomic_outputs
from scene_ir_app.study_design import (
    BUILDERS,
    Design,
    Reference,
    builder_function,
    condition_id,
    conditions,
    load_design,
    parse_design,
)

__all__ = [
    "BUILDERS",
    "Design",
    "StudyJob",
    "StudyResult",
    "condition_id",
    "conditions",
    "load_design",
    "parse_design",
    "print_progress",
    "quiet_third_party_loggers",
    "run_condition",
    "run_studies",
    "run_study",
    "study_folders",
    "write_display",
    "write_manifest",
    "write_side_by_side",
    "write_summary",
]

#: Loggers of the libraries under Dask that :func:`quiet_third_party_loggers` silences.
THIRD_PARTY_LOGGERS = ("distributed", "tornado", "bokeh")


def quiet_third_party_loggers() -> None:
    """Silence Dask's, Tornado's and Bokeh's loggers in this process (the study reports failures itself).

    For an application to call once, before :func:`run_study`: it changes
    process-wide logging state, so the library never calls it. It imports
    ``distributed`` first, because that import sets those loggers' levels.
    """
    try:
        import distributed  # noqa: F401
    except ImportError:  # pragma: no cover
        return
    for name in THIRD_PARTY_LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL)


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
        The reference render, or None for none.
    preview : bool
        Whether to render the preview bundle.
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
    preview: bool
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
            preview=design.outputs.preview,
            exports=design.outputs.exports,
            folder=str((out / "conditions" / condition["id"]).resolve()),
            force=force,
            cache=None if cache is None else str(cache),
        )


# --------------------------------------------------------------------------- one condition (runs on a worker)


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
    """Reference bundles, preview bundles and exports of one condition (each written atomically).

    A scene with a stereo rig gets one reference and one preview bundle per eye (``ref.left.*``,
    ``ref.right.*``, ``prev.left.*``, ``prev.right.*``), rendered with the same seeds.
    """
    from scene_ir.views import views
    from scene_ir_app.eyes import eye_record

    names: list[str] = ["scene.json"]
    rendered: list[tuple[str | None, Any, Any]] = []
    ref_meta: dict[str, Any] | None = None
    for eye, view in views(scene):
        suffix = "" if eye is None else f".{eye}"
        if job.reference is not None:
            result, files = _reference(job.reference, view, folder, f"ref{suffix}", eye_record(scene, eye))
            names += files
            rendered.append((eye, result, view))
            meta = {k: result.meta[k] for k in ("variant", "spp", "batches", "seeds", "wall_s")}
            ref_meta = meta if eye is None else {**(ref_meta or {}), eye: meta}
        if job.preview:
            from exporters.preview import render_preview
            from scene_ir.bundle import bundle_paths, write_bundle

            paths = bundle_paths(folder / f"prev{suffix}", error_bars=False)
            prev = render_preview(view, notice=lambda m: None, cache_dir=job.cache)
            write_bundle(paths, prev, view, extra=eye_record(scene, eye))
            names += [p.name for p in paths.values()]
    for ext in job.exports:
        import exporters

        exporters.export(scene, folder / f"scene.{ext}")
        names.append(f"scene.{ext}")
    return {"names": names, "patches": _patches(rendered) if rendered else {}, "reference_meta": ref_meta}


def _reference(
    ref: Reference, scene: Any, folder: Path, stem: str, record: dict[str, Any] | None = None
) -> tuple[Any, list[str]]:
    """One view's reference bundle ``<stem>.*`` (with the comparison response's files when asked); (result, names).

    ``record``: further sidecar keys (an eye's, :func:`scene_ir_app.eyes.eye_record`).
    """
    from exporters.mitsuba import MAX_SPP, TargetSE, render_reference
    from scene_ir.bundle import bundle_paths, write_bundle

    paths = bundle_paths(folder / stem, error_bars=True)
    target = None
    if ref.target_se is not None:
        target = TargetSE(ref.target_se, max_spp=ref.max_spp or MAX_SPP, max_time_s=ref.max_time_s)
    extra: tuple[dict, dict] = ({}, {})
    if ref.comparison_response:
        from exporters.mitsuba.response import render_response
        from scene_ir_app.cmd_comparison import response_files

        result, response = render_response(
            scene, spp=ref.spp, batches=ref.batches, target=target, notice=lambda m: None
        )
        extra = response_files(folder / stem, response)
    else:
        result = render_reference(scene, spp=ref.spp, batches=ref.batches, target=target, notice=lambda m: None)
    write_bundle(
        paths, result, scene, str(folder / "scene.json"), extra={**extra[0], **(record or {})}, extra_files=extra[1]
    )
    return result, [p.name for p in paths.values()] + [Path(p).name for p in extra[1]]


# --------------------------------------------------------------------------- the study


@dataclass
class StudyResult:
    """What a study did.

    Attributes
    ----------
    rows : list of dict
        Every condition's record (the manifest's rows), in design order.
    wall_s : float
        The study's wall time (s).
    scheduler : str
        Where it ran: the scheduler's address, or ``'local'``.
    folder : str
        The study's folder under the output folder (``''``: the output folder itself; one study of several: its name).
    """

    rows: list[dict[str, Any]]
    wall_s: float
    scheduler: str
    folder: str = ""

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The records of the conditions that failed."""
        return [r for r in self.rows if r["status"] == "failed"]


def _client(scheduler: str | None) -> tuple[Any, Any]:
    """A Dask client: on ``scheduler``, or on a local cluster of one worker process bound to 127.0.0.1."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise SceneError("study", "dask.distributed is not installed; run: pip install 'dask[distributed]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise SceneError("--scheduler", f"cannot reach {scheduler} ({exc})") from None
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def _error_line(exc: BaseException) -> str:
    """The first line of a condition's error (prefixed with its type unless it is a :class:`SceneError`)."""
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    return first if isinstance(exc, SceneError) else f"{type(exc).__name__}: {first}"[:300]


def run_study(design: Design, out: str | Path, **options: Any) -> StudyResult:
    """Render every condition of ``design`` under ``out`` and write the manifest and the summary.

    Parameters
    ----------
    design : Design
        The design (:func:`load_design`).
    out : str or Path
        The study folder: ``conditions/<id>/``, ``manifest.*``, ``summary.*``.
    **options
        As for :func:`run_studies`: ``scheduler``, ``retries``, ``force``, ``cache``, ``display``, ``progress``.

    Returns
    -------
    StudyResult
        Every condition's record, the wall time and where it ran.
    """
    return run_studies([design], out, **options)[0]


def run_studies(
    designs: list[Design],
    out: str | Path,
    *,
    scheduler: str | None = None,
    retries: int = 2,
    force: bool = False,
    cache: str | Path | None = None,
    display: Any = None,
    progress: Any = None,
) -> list[StudyResult]:
    """Render every condition of every design on one Dask client; one design's outputs as :func:`run_study`'s.

    Several designs (e.g. the three experiments) share the workers: every condition is submitted at once,
    each study's files go to ``out/<study name>/``, their display images share one scale factor, and
    ``out/summary.csv`` / ``out/summary.png`` put the studies side by side (:func:`write_side_by_side`).

    Parameters
    ----------
    designs : list of Design
        The designs; with more than one, their names must differ.
    out : str or Path
        The output folder.
    scheduler : str, optional
        A Dask scheduler's address; None: a local cluster of one worker process.
    retries : int
        How many times a failing condition is tried again before it is reported failed.
    force : bool
        Render every condition, even those whose outputs exist for the same scene.
    cache : str or Path, optional
        The light-bake cache folder of the previews.
    display : scene_ir.display.Display, optional
        Also write each condition's display image (:func:`write_display`).
    progress : callable, optional
        Called as ``progress(row, done, total)`` when a condition finishes (see :func:`print_progress`).
    """
    from dask.distributed import as_completed

    out = Path(out)
    folders = study_folders(designs)
    t0 = time.perf_counter()
    client, cluster = _client(scheduler)
    try:
        futures = {}
        for i, design in enumerate(designs):
            for c in conditions(design):
                job = StudyJob.of(design, c, out / folders[i], force=force, cache=cache)
                key = f"condition-{folders[i]}-{c['id']}".replace("--", "-")
                futures[client.submit(run_condition, job, key=key, retries=retries, pure=False)] = (i, c)
        rows: dict[tuple[int, str], dict[str, Any]] = {}
        for fut in as_completed(futures):
            i, c = futures[fut]
            rows[(i, c["id"])] = _row(c, fut, out / folders[i])
            if progress:
                progress(rows[(i, c["id"])], len(rows), len(futures))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - t0
    results = [
        StudyResult([rows[(i, c["id"])] for c in conditions(d)], wall, scheduler or "local", folders[i])
        for i, d in enumerate(designs)
    ]
    scale = _shared_scale(out, results, display) if display is not None and len(designs) > 1 else None
    for design, result in zip(designs, results, strict=True):
        if display is not None:
            write_display(out, result, display, scale)
        write_manifest(out / result.folder, design, result)
        write_summary(out / result.folder, design, result)
    if len(designs) > 1:
        write_side_by_side(out, designs, results)
    return results


def study_folders(designs: list[Design]) -> list[str]:
    """Each design's folder under the output: ``''`` for a single design, else its name (which must be unique)."""
    if len(designs) == 1:
        return [""]
    names = [d.name for d in designs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SceneError("study", f"two designs are both called {twice[0]!r}: their folders would collide")
    return names


def _shared_scale(out: Path, results: list[StudyResult], display: Any) -> float | None:
    """One display scale factor for every study's images (the 99.5th percentile over all of them)."""
    from scene_ir.display import study_scale

    images = [img for srcs in display_images(out, results).values() for *_, img in srcs]
    return study_scale(display, images) if images else None


def _row(c: dict[str, Any], fut: Any, out: Path) -> dict[str, Any]:
    """A condition's manifest row from its finished (or failed) future, with the attempts its log counts."""
    folder = out / "conditions" / c["id"]
    try:
        attempts = len((folder / "attempts.log").read_text().splitlines())
    except OSError:
        attempts = 0
    if fut.status == "finished":
        return {**fut.result(), "attempts": attempts, "folder": str(folder.relative_to(out))}
    return {
        "id": c["id"],
        "factors": c["factors"],
        "status": "failed",
        "error": _error_line(fut.exception()),
        "attempts": attempts,
        "folder": str(folder.relative_to(out)),
        "files": [],
        "patches": {},
    }


# --------------------------------------------------------------------------- display images


def _display_sources(folder: Path) -> list[tuple[str, Path]]:
    """(view suffix, image) of a condition's display images: the reference's (the preview's when there is none),
    ``[("", ref.exr)]`` for one camera and ``[(".left", …), (".right", …)]`` for a stereo pair."""
    for stem in ("ref", "prev"):
        if (folder / f"{stem}.exr").is_file():
            return [("", folder / f"{stem}.exr")]
        eyes = [(f".{eye}", folder / f"{stem}.{eye}.exr") for eye in EYES]
        if all(p.is_file() for _, p in eyes):
            return eyes
    return []


def display_images(out: Path, results: list[StudyResult]) -> dict[tuple[int, str], list[tuple[str, Path, Any]]]:
    """(study index, condition id) -> its display sources with their luminance, for every finished condition."""
    from scene_ir.images import read_exr

    images = {}
    for i, result in enumerate(results):
        for r in result.rows:
            sources = _display_sources(out / result.folder / r["folder"]) if r["status"] != "failed" else []
            if sources:
                images[(i, r["id"])] = [(v, p, read_exr(p)) for v, p in sources]
    return images


def write_display(out: Path, result: StudyResult, display: Any, scale: float | None = None) -> None:
    """Every finished condition's display image(s) with one scale factor; display.json records the mapping.

    The image is the reference's luminance (the preview's when there is no
    reference), one per eye for a stereo pair (``display.left.png``,
    ``display.right.png``): 16-bit PNG codes for 10- and 16-bit displays,
    dithered 8-bit for 8-bit displays. ``scale`` (cd/m² per scene unit): the
    one several studies share (default: this study's own,
    :func:`scene_ir.display.study_scale`).
    """
    import imageio.v3 as iio

    from scene_ir.display import drive_values, study_scale, to_cd

    images = {cid: srcs for (_, cid), srcs in display_images(out, [result]).items()}
    if not images:
        return
    k = scale if scale is not None else study_scale(display, [img for srcs in images.values() for *_, img in srcs])
    record: dict[str, Any] = {
        "display": display.record(),
        "scale_cd_m2_per_unit": k,
        "mapping": "cd/m2 = black + k * L; k maps the 99.5th percentile of all conditions' luminance to peak white",
        "encoding": "8-bit PNG, dithered (uniform, seeded by condition)"
        if display.bit_depth == 8
        else f"16-bit PNG holding {display.bit_depth}-bit codes unscaled",
        "conditions": {},
    }
    folder = out / result.folder
    with atomic_outputs() as outs:
        for i, r in enumerate(result.rows):
            for view, src, lum in images.get(r["id"], []):
                codes, clipped = drive_values(display, to_cd(display, lum, k), dither=display.bit_depth == 8, seed=i)
                arr = codes.astype(np.uint8 if display.bit_depth == 8 else np.uint16)
                png = f"display{view}.png"
                outs.write(folder / r["folder"] / png, lambda p, a=arr: iio.imwrite(str(p), a, extension=".png"))
                entry = {"png": png, "source": src.name, "clipped_fraction": clipped}
                r.setdefault("display", entry if not view else {})
                if view:
                    r["display"][view[1:]] = entry
            if r["id"] in images:
                record["conditions"][r["id"]] = r["display"]
        text = json.dumps(record, indent=1)
        outs.write(folder / "display.json", lambda p: p.write_text(text, encoding="utf-8"))


# --------------------------------------------------------------------------- manifest and summary


def _flat(r: dict[str, Any]) -> dict[str, Any]:
    """A condition's record as one manifest.csv row."""
    row: dict[str, Any] = {"id": r["id"], **{f"factor.{k}": v for k, v in r["factors"].items()}}
    for key in ("standard", "comparison", "ratio"):
        p = r.get("patches", {}).get(key, {})
        row[f"{key}_mean"], row[f"{key}_se"] = p.get("mean"), p.get("se")
    row.update(
        scene_sha256=r.get("scene_sha256"),
        status=r["status"],
        attempts=r.get("attempts"),
        wall_s=r.get("wall_s"),
        folder=r["folder"],
        files=" ".join(r.get("files", [])),
        display_clipped_fraction=_clipped(r.get("display", {})),
        error=r.get("error", ""),
    )
    return row


def _clipped(display: dict[str, Any]) -> float | None:
    """A condition's clipped fraction of display codes (the larger eye's for a stereo pair)."""
    if "clipped_fraction" in display:
        return display["clipped_fraction"]
    return max((v["clipped_fraction"] for v in display.values() if isinstance(v, dict)), default=None)


def write_manifest(out: Path, design: Design, result: StudyResult) -> None:
    """Write ``manifest.json`` and ``manifest.csv`` (atomically).

    Parameters
    ----------
    out : Path
        The study folder.
    design : Design
        The study's design (recorded in manifest.json).
    result : StudyResult
        Every condition's record: manifest.json holds them whole, manifest.csv one row each.
    """
    rows = [_flat(r) for r in result.rows]
    doc = {
        "study": design.name,
        "design": design.record(),
        "scheduler": result.scheduler,
        "wall_s": result.wall_s,
        "conditions": result.rows,
    }

    def write_csv(p: Path) -> None:
        with p.open("w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    with atomic_outputs() as outs:
        outs.write(out / "manifest.json", lambda p: p.write_text(json.dumps(doc, indent=1), encoding="utf-8"))
        outs.write(out / "manifest.csv", write_csv)


#: summary.csv's columns after the id and the factors.
SUMMARY_COLUMNS = ("standard_mean", "standard_se", "comparison_mean", "comparison_se", "ratio_mean", "ratio_se")


def write_summary(out: Path, design: Design, result: StudyResult) -> None:
    """Write ``summary.csv`` and ``summary.png`` (atomically): the standard patch and the ratio (± 2 SE).

    The plot's x axis is ``standard_depth`` when it is a factor (else the
    first numeric factor); every combination of the other factors is one
    series. Failed conditions are left out.

    Parameters
    ----------
    out : Path
        The study folder.
    design : Design
        The study's design.
    result : StudyResult
        Every condition's record.
    """
    rows = [_flat(r) for r in result.rows if r["status"] != "failed"]
    cols = ["id", *[f"factor.{k}" for k in design.factors], *SUMMARY_COLUMNS]

    def write_csv(p: Path) -> None:
        with p.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(cols)
            w.writerows([_csv_value(r.get(c)) for c in cols] for r in rows)

    with atomic_outputs() as outs:
        outs.write(out / "summary.csv", write_csv)
        outs.write(out / "summary.png", lambda p: _plot_summary(p, design, rows))


def write_side_by_side(out: Path, designs: list[Design], results: list[StudyResult]) -> None:
    """Write ``out/summary.csv`` and ``out/summary.png`` for several studies: one panel per study, side by side.

    Each panel is that study's illumination profile, the standard patch's luminance against
    ``standard_depth`` (± 2 SE), one series per combination of its other factors, on one shared luminance
    axis. summary.csv has a ``study`` column, then the columns of each study's own summary.csv.
    """
    tables = [[_flat(r) for r in res.rows if r["status"] != "failed"] for res in results]
    factor_names = list(dict.fromkeys(k for d in designs for k in d.factors))
    cols = ["study", "id", *[f"factor.{k}" for k in factor_names], *SUMMARY_COLUMNS]

    def write_csv(p: Path) -> None:
        with p.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(cols)
            for d, rows in zip(designs, tables, strict=True):
                w.writerows([d.name, *[_csv_value(r.get(c)) for c in cols[1:]]] for r in rows)

    def plot(p: Path) -> None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.2 * len(designs), 4), dpi=100)
        axes = fig.subplots(1, len(designs), sharey=True, squeeze=False)[0]
        for ax, d, rows in zip(axes, designs, tables, strict=True):
            _plot_series(ax, d, rows, "standard")
            ax.set_title(d.name, fontsize=10)
        axes[0].set_ylabel("standard patch luminance (scene units), ± 2 SE")
        fig.suptitle("illumination profiles: what a perfect luminance meter reports at the standard patch")
        fig.tight_layout()
        fig.savefig(str(p), format="png")

    with atomic_outputs() as outs:
        outs.write(out / "summary.csv", write_csv)
        outs.write(out / "summary.png", plot)


def _csv_value(v: Any) -> str:
    """A summary.csv field: booleans as TOML writes them (true, false), None empty, the rest as ``str`` writes it."""
    if v is None:
        return ""
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def _x_factor(design: Design) -> str | None:
    """The x axis of a summary plot: ``standard_depth`` when it is a factor, else the first numeric factor."""
    numeric = [
        k for k, v in design.factors.items() if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ]
    return "standard_depth" if "standard_depth" in design.factors else (numeric[0] if numeric else None)


def _plot_series(ax: Any, design: Design, rows: list[dict[str, Any]], q: str) -> None:
    """Quantity ``q`` (``standard`` or ``ratio``) ± 2 SE against the x factor, one series per other factors' values."""
    xname = _x_factor(design)
    others = [k for k in design.factors if k != xname]
    series: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        series.setdefault(tuple(r[f"factor.{k}"] for k in others), []).append(r)
    for key, rs in series.items():
        label = ", ".join(f"{k}={v}" for k, v in zip(others, key, strict=True)) or "all"
        rs = sorted(rs, key=lambda r: r[f"factor.{xname}"] if xname else 0)
        x = [r[f"factor.{xname}"] if xname else i for i, r in enumerate(rs)]
        y = [r[f"{q}_mean"] if r[f"{q}_mean"] is not None else np.nan for r in rs]
        e = [2 * (r[f"{q}_se"] or 0.0) for r in rs]
        ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=label)
    ax.set_xlabel(xname or "condition")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _plot_summary(path: Path, design: Design, rows: list[dict[str, Any]]) -> None:
    """summary.png: the standard patch (left) and the standard/comparison ratio (right) against the x factor."""
    from matplotlib.figure import Figure  # a figure of its own: no pyplot state, no backend switch

    fig = Figure(figsize=(10, 4), dpi=100)
    axes = fig.subplots(1, 2)
    for ax, q in zip(axes, ("standard", "ratio"), strict=True):
        _plot_series(ax, design, rows, q)
    axes[0].set_ylabel("standard patch luminance (scene units), ± 2 SE")
    axes[1].set_ylabel("standard / comparison luminance, ± 2 SE")
    fig.suptitle(f"{design.name}: what a perfect luminance meter reports")
    fig.tight_layout()
    fig.savefig(str(path), format="png")


def print_progress(row: dict[str, Any], done: int, total: int) -> None:
    """Print one line per finished condition on stderr.

    Parameters
    ----------
    row : dict
        The condition's record.
    done, total : int
        Conditions finished so far, and in all.
    """
    extra = f": {row['error']}" if row["status"] == "failed" else ""
    t = f" in {row['wall_s']:.1f} s" if row.get("wall_s") is not None else ""
    print(f"study: {done}/{total} {row['id']} {row['status']}{t}{extra}", file=sys.stderr, flush=True)
