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
    "run_study",
    "write_display",
    "write_manifest",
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


def _patches(result: Any, scene: Any) -> dict[str, Any]:
    """Standard and comparison patch means ± SE, and their ratio ± SE (delta method with the batches' covariance)."""
    from scene_ir.stats import PATCH_ROLES, mean_se

    out: dict[str, Any] = {}
    per: dict[str, np.ndarray] = {}
    for k, obj in enumerate(scene.objects, start=1):
        key = (obj.role or "").split("_")[0]
        mask = result.ids == k
        if obj.role in PATCH_ROLES and key not in per and mask.any():
            per[key] = result.batches[:, mask].astype(np.float64).mean(axis=1)
            mean, se = mean_se(per[key])
            out[key] = {"mean": mean, "se": se, "pixels": int(mask.sum())}
    if "standard" in per and "comparison" in per:
        s, c = per["standard"], per["comparison"]
        ms, mc = s.mean(), c.mean()
        cov = np.cov(np.stack([s, c])) / len(s)
        grad = np.array([1 / mc, -ms / mc**2])
        out["ratio"] = {"mean": float(ms / mc), "se": float(math.sqrt(max(grad @ cov @ grad, 0.0)))}
    return out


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
    """Reference bundle, preview bundle and exports of one condition (each written atomically)."""
    from scene_ir.bundle import bundle_paths, write_bundle

    names: list[str] = ["scene.json"]
    patches: dict[str, Any] = {}
    ref_meta: dict[str, Any] | None = None
    ref = job.reference
    if ref is not None:
        from exporters.mitsuba import MAX_SPP, TargetSE, render_reference

        paths = bundle_paths(folder / "ref", error_bars=True)
        target = None
        if ref.target_se is not None:
            target = TargetSE(ref.target_se, max_spp=ref.max_spp or MAX_SPP, max_time_s=ref.max_time_s)
        result = render_reference(scene, spp=ref.spp, batches=ref.batches, target=target, notice=lambda m: None)
        write_bundle(paths, result, scene, str(folder / "scene.json"))
        names += [p.name for p in paths.values()]
        patches = _patches(result, scene)
        ref_meta = {k: result.meta[k] for k in ("variant", "spp", "batches", "seeds", "wall_s")}
    if job.preview:
        from exporters.preview import render_preview

        paths = bundle_paths(folder / "prev", error_bars=False)
        write_bundle(paths, render_preview(scene, notice=lambda m: None, cache_dir=job.cache), scene)
        names += [p.name for p in paths.values()]
    for ext in job.exports:
        import exporters

        exporters.export(scene, folder / f"scene.{ext}")
        names.append(f"scene.{ext}")
    return {"names": names, "patches": patches, "reference_meta": ref_meta}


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
    """

    rows: list[dict[str, Any]]
    wall_s: float
    scheduler: str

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


def run_study(
    design: Design,
    out: str | Path,
    *,
    scheduler: str | None = None,
    retries: int = 2,
    force: bool = False,
    cache: str | Path | None = None,
    display: Any = None,
    progress: Any = None,
) -> StudyResult:
    """Render every condition of ``design`` under ``out`` and write the manifest and the summary.

    Parameters
    ----------
    design : Design
        The design (:func:`load_design`).
    out : str or Path
        The study folder: ``conditions/<id>/``, ``manifest.*``, ``summary.*``.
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

    Returns
    -------
    StudyResult
        Every condition's record, the wall time and where it ran.
    """
    from dask.distributed import as_completed

    out = Path(out)
    t0 = time.perf_counter()
    conds = conditions(design)
    client, cluster = _client(scheduler)
    try:
        futures = {}
        for c in conds:
            job = StudyJob.of(design, c, out, force=force, cache=cache)
            fut = client.submit(run_condition, job, key=f"condition-{c['id']}", retries=retries, pure=False)
            futures[fut] = c
        rows: dict[str, dict[str, Any]] = {}
        for fut in as_completed(futures):
            c = futures[fut]
            rows[c["id"]] = _row(c, fut, out)
            if progress:
                progress(rows[c["id"]], len(rows), len(conds))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    result = StudyResult([rows[c["id"]] for c in conds], time.perf_counter() - t0, scheduler or "local")
    if display is not None:
        write_display(out, result, display)
    write_manifest(out, design, result)
    write_summary(out, design, result)
    return result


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


def write_display(out: Path, result: StudyResult, display: Any) -> None:
    """Every finished condition's display image with one study-wide scale factor; display.json records the mapping.

    The image is the reference's luminance (the preview's when there is no
    reference): 16-bit PNG codes for 10- and 16-bit displays, dithered 8-bit
    for 8-bit displays.
    """
    import imageio.v3 as iio

    from scene_ir.display import drive_values, study_scale, to_cd
    from scene_ir.images import read_exr

    images = {}
    for r in result.rows:
        folder = out / r["folder"]
        src = next((folder / f for f in ("ref.exr", "prev.exr") if (folder / f).is_file()), None)
        if r["status"] != "failed" and src is not None:
            images[r["id"]] = (src.name, read_exr(src))
    if not images:
        return
    k = study_scale(display, [img for _, img in images.values()])
    record: dict[str, Any] = {
        "display": display.record(),
        "scale_cd_m2_per_unit": k,
        "mapping": "cd/m2 = black + k * L; k maps the 99.5th percentile of all conditions' luminance to peak white",
        "encoding": "8-bit PNG, dithered (uniform, seeded by condition)"
        if display.bit_depth == 8
        else f"16-bit PNG holding {display.bit_depth}-bit codes unscaled",
        "conditions": {},
    }
    with atomic_outputs() as outs:
        for i, r in enumerate(result.rows):
            if r["id"] not in images:
                continue
            src, lum = images[r["id"]]
            codes, clipped = drive_values(display, to_cd(display, lum, k), dither=display.bit_depth == 8, seed=i)
            arr = codes.astype(np.uint8 if display.bit_depth == 8 else np.uint16)
            outs.write(out / r["folder"] / "display.png", lambda p, a=arr: iio.imwrite(str(p), a, extension=".png"))
            r["display"] = {"png": "display.png", "source": src, "clipped_fraction": clipped}
            record["conditions"][r["id"]] = r["display"]
        text = json.dumps(record, indent=1)
        outs.write(out / "display.json", lambda p: p.write_text(text, encoding="utf-8"))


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
        display_clipped_fraction=r.get("display", {}).get("clipped_fraction"),
        error=r.get("error", ""),
    )
    return row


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


def _csv_value(v: Any) -> str:
    """A summary.csv field: booleans as TOML writes them (true, false), None empty, the rest as ``str`` writes it."""
    if v is None:
        return ""
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def _plot_summary(path: Path, design: Design, rows: list[dict[str, Any]]) -> None:
    """summary.png: the standard patch (left) and the standard/comparison ratio (right) against the x factor."""
    from matplotlib.figure import Figure  # a figure of its own: no pyplot state, no backend switch

    numeric = [
        k for k, v in design.factors.items() if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ]
    xname = "standard_depth" if "standard_depth" in design.factors else (numeric[0] if numeric else None)
    others = [k for k in design.factors if k != xname]
    fig = Figure(figsize=(10, 4), dpi=100)
    axes = fig.subplots(1, 2)
    series: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        series.setdefault(tuple(r[f"factor.{k}"] for k in others), []).append(r)
    for key, rs in series.items():
        label = ", ".join(f"{k}={v}" for k, v in zip(others, key, strict=True)) or "all"
        rs = sorted(rs, key=lambda r: r[f"factor.{xname}"] if xname else 0)
        x = [r[f"factor.{xname}"] if xname else i for i, r in enumerate(rs)]
        for ax, q in zip(axes, ("standard", "ratio"), strict=True):
            y = [r[f"{q}_mean"] if r[f"{q}_mean"] is not None else np.nan for r in rs]
            e = [2 * (r[f"{q}_se"] or 0.0) for r in rs]
            ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=label)
    axes[0].set_ylabel("standard patch luminance (scene units), ± 2 SE")
    axes[1].set_ylabel("standard / comparison luminance, ± 2 SE")
    for ax in axes:
        ax.set_xlabel(xname or "condition")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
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
