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
"""

from __future__ import annotations

import csv
import hashlib
import inspect
import json
import logging
import math
import sys
import time
import tomllib
from dataclasses import asdict, dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError, read_text
from scene_ir.outputs import atomic_outputs

__all__ = [
    "BUILDERS",
    "Design",
    "load_design",
    "conditions",
    "condition_id",
    "run_condition",
    "run_study",
    "StudyResult",
]

#: Builders a design may name: name -> "module:function". Their keyword arguments are the factors.
BUILDERS = {"snyder2005": "scene_ir.snyder2005:snyder2005"}
EXPORTS = ("glb", "gltf", "usda", "usdc", "usdz", "xml")
REFERENCE_KEYS = {"spp": int, "target_se": float, "batches": int, "max_spp": int, "max_time_s": float}


@dataclass(frozen=True)
class Design:
    """A study design, validated. ``factors``: name -> list of levels (full factorial, in file order)."""

    name: str
    builder: str
    factors: dict[str, list[Any]]
    fixed: dict[str, Any] = field(default_factory=dict)
    reference: dict[str, Any] | None = field(default_factory=lambda: {"spp": 256})
    preview: bool = False
    exports: tuple[str, ...] = ()


# --------------------------------------------------------------------------- design


def _builder(name: str):
    import importlib

    module, func = BUILDERS[name].split(":")
    return getattr(importlib.import_module(module), func)


def _check_value(where: str, value: Any, default: Any) -> Any:
    """A level or fixed value of the type of the builder's default (ints are accepted for floats)."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        value = float(value) if ok else value
    else:
        ok = True
    if not ok:
        raise SceneError(where, f"expected {type(default).__name__} (got {value!r})")
    return value


def _parse_outputs(where: str, out: Any) -> tuple[dict[str, Any] | None, bool, tuple[str, ...]]:
    if not isinstance(out, dict):
        raise SceneError(where, "must be a table")
    unknown = set(out) - {"reference", "preview", "exports"}
    if unknown:
        raise SceneError(f"{where}.{sorted(unknown)[0]}", "unknown output (known: reference, preview, exports)")
    ref = out.get("reference")
    if ref is not None:
        if not isinstance(ref, dict) or not ({"spp", "target_se"} & set(ref)):
            raise SceneError(f"{where}.reference", "must be a table with spp or target_se, e.g. { spp = 1024 }")
        for k, v in ref.items():
            if k not in REFERENCE_KEYS:
                raise SceneError(f"{where}.reference.{k}", f"unknown key (known: {', '.join(REFERENCE_KEYS)})")
            t = REFERENCE_KEYS[k]
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or (t is int and not isinstance(v, int))
                or v <= 0
            ):
                raise SceneError(f"{where}.reference.{k}", f"expected a positive {t.__name__} (got {v!r})")
    preview = out.get("preview", False)
    if not isinstance(preview, bool):
        raise SceneError(f"{where}.preview", f"expected true or false (got {preview!r})")
    exports = out.get("exports", [])
    if not isinstance(exports, list) or any(e not in EXPORTS for e in exports):
        raise SceneError(f"{where}.exports", f"expected a list of {', '.join(EXPORTS)} (got {exports!r})")
    return ref, preview, tuple(exports)


def parse_design(data: dict[str, Any], where: str = "design") -> Design:
    """Validate a design table (see the module docstring); every error names its key."""
    unknown = set(data) - {"study", "factors", "fixed", "outputs"}
    if unknown:
        raise SceneError(f"{where}: {sorted(unknown)[0]}", "unknown table (known: study, factors, fixed, outputs)")
    study = data.get("study")
    if not isinstance(study, dict) or not isinstance(study.get("name"), str) or not study["name"]:
        raise SceneError(f"{where}: study.name", 'missing: every design needs [study] name = "..."')
    builder = study.get("builder")
    if builder not in BUILDERS:
        raise SceneError(f"{where}: study.builder", f"no builder {builder!r} (known: {', '.join(BUILDERS)})")
    params = {n: p.default for n, p in inspect.signature(_builder(builder)).parameters.items()}
    factors = data.get("factors")
    if not isinstance(factors, dict) or not factors:
        raise SceneError(f"{where}: factors", "missing: a design needs at least one factor")
    fixed = data.get("fixed", {})
    out_f: dict[str, list[Any]] = {}
    for name, levels in factors.items():
        key = f"{where}: factors.{name}"
        if name not in params:
            raise SceneError(key, f"unknown factor: {builder} takes {', '.join(params)}")
        if not isinstance(levels, list) or not levels:
            raise SceneError(key, f"expected a non-empty list of levels (got {levels!r})")
        out_f[name] = [_check_value(f"{key}[{i}]", v, params[name]) for i, v in enumerate(levels)]
        if len(set(map(repr, out_f[name]))) != len(levels):
            raise SceneError(key, "the same level is listed twice")
    out_x = {}
    for name, value in fixed.items():
        key = f"{where}: fixed.{name}"
        if name not in params:
            raise SceneError(key, f"unknown argument: {builder} takes {', '.join(params)}")
        if name in out_f:
            raise SceneError(key, "is also a factor")
        out_x[name] = _check_value(key, value, params[name])
    ref, preview, exports = _parse_outputs(f"{where}: outputs", data.get("outputs", {"reference": {"spp": 256}}))
    return Design(study["name"], builder, out_f, out_x, ref, preview, exports)


def load_design(path: str | Path) -> Design:
    try:
        data = tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(str(path), f"not valid TOML ({exc})") from None
    return parse_design(data, str(path))


def condition_id(factors: dict[str, Any]) -> str:
    """Stable id of a condition: the first 12 hex digits of the SHA-256 of its factor values (canonical JSON)."""
    canon = json.dumps(factors, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canon.encode()).hexdigest()[:12]


def conditions(design: Design) -> list[dict[str, Any]]:
    """Every condition of the full factorial, in file order: {id, factors}."""
    names = list(design.factors)
    out = []
    for levels in product(*(design.factors[n] for n in names)):
        f = dict(zip(names, levels, strict=True))
        out.append({"id": condition_id(f), "factors": f})
    return out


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


def run_condition(job: dict[str, Any]) -> dict[str, Any]:
    """Build, render, preview and export one condition into its folder; returns its record.

    Skips the work (status 'skipped') when the folder already holds the
    complete outputs of the same scene. Raises on failure (Dask retries it).
    """
    from scene_ir.scenefile import dumps, scene_hash

    t0 = time.perf_counter()
    folder = Path(job["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "attempts.log").open("a") as f:  # one line per attempt, for the manifest
        f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')}\n")
    scene = _builder(job["builder"])(**job["fixed"], **job["factors"])
    h = scene_hash(scene)
    if not job.get("force"):
        rec = _done(folder, h)
        if rec is not None:
            return {**rec, "status": "skipped"}
    files = _render_outputs(job, scene, folder)
    rec = {
        "id": job["id"],
        "factors": job["factors"],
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


def _render_outputs(job: dict[str, Any], scene: Any, folder: Path) -> dict[str, Any]:
    """Reference bundle, preview bundle and exports of one condition (each written atomically)."""
    from scene_ir.bundle import bundle_paths, write_bundle

    names: list[str] = ["scene.json"]
    patches: dict[str, Any] = {}
    ref_meta: dict[str, Any] | None = None
    ref = job["reference"]
    if ref is not None:
        from exporters.mitsuba import render_reference

        paths = bundle_paths(folder / "ref", error_bars=True)
        opts = {k: v for k, v in ref.items() if k != "max_time_s"}
        result = render_reference(scene, notice=lambda m: None, max_time_s=ref.get("max_time_s"), **opts)
        write_bundle(paths, result, scene, str(folder / "scene.json"))
        names += [p.name for p in paths.values()]
        patches = _patches(result, scene)
        ref_meta = {k: result.meta[k] for k in ("variant", "spp", "batches", "seeds", "wall_s")}
    if job["preview"]:
        from exporters.preview import render_preview

        paths = bundle_paths(folder / "prev", error_bars=False)
        write_bundle(paths, render_preview(scene, notice=lambda m: None, cache_dir=job.get("cache")), scene)
        names += [p.name for p in paths.values()]
    for ext in job["exports"]:
        import exporters

        exporters.export(scene, folder / f"scene.{ext}")
        names.append(f"scene.{ext}")
    return {"names": names, "patches": patches, "reference_meta": ref_meta}


# --------------------------------------------------------------------------- the study


@dataclass
class StudyResult:
    """Records of every condition (manifest rows), the study's wall time (s) and where it ran."""

    rows: list[dict[str, Any]]
    wall_s: float
    scheduler: str

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] == "failed"]


def _client(scheduler: str | None) -> tuple[Any, Any]:
    """A Dask client: on ``scheduler``, or on a local cluster of one worker process bound to 127.0.0.1."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise SceneError("study", "dask.distributed is not installed; run: pip install 'dask[distributed]'") from None
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise SceneError("--scheduler", f"cannot reach {scheduler} ({exc})") from None
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def _error_line(exc: BaseException) -> str:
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

    ``display`` (a :class:`scene_ir.display.Display`) adds each condition's display image.
    """
    from dask.distributed import as_completed

    out = Path(out)
    t0 = time.perf_counter()
    conds = conditions(design)
    client, cluster = _client(scheduler)
    try:
        futures = {}
        for c in conds:
            job = {
                **asdict(design),
                "id": c["id"],
                "factors": c["factors"],
                "folder": str((out / "conditions" / c["id"]).resolve()),
                "force": force,
                "cache": None if cache is None else str(cache),
            }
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


def _flat(design: Design, r: dict[str, Any]) -> dict[str, Any]:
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
    """manifest.json (the design, every condition's record, the study's time) and manifest.csv (one row each)."""
    rows = [_flat(design, r) for r in result.rows]
    doc = {
        "study": design.name,
        "design": asdict(design),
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


def write_summary(out: Path, design: Design, result: StudyResult) -> None:
    """summary.csv and summary.png: the standard patch and the standard/comparison ratio (± 2 SE) per condition.

    The x axis is ``standard_depth`` when it is a factor (else the first numeric
    factor); every combination of the other factors is one series.
    """
    rows = [_flat(design, r) for r in result.rows if r["status"] != "failed"]
    cols = ["id", *[f"factor.{k}" for k in design.factors]]
    cols += ["standard_mean", "standard_se", "comparison_mean", "comparison_se", "ratio_mean", "ratio_se"]
    text = ",".join(cols) + "\n" + "".join(",".join(_csv(r.get(c)) for c in cols) + "\n" for r in rows)
    with atomic_outputs() as outs:
        outs.write(out / "summary.csv", lambda p: p.write_text(text, encoding="utf-8"))
        outs.write(out / "summary.png", lambda p: _plot_summary(p, design, rows))


def _csv(v: Any) -> str:
    if v is None:
        return ""
    return "true" if v is True else "false" if v is False else str(v)


def _plot_summary(path: Path, design: Design, rows: list[dict[str, Any]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    numeric = [
        k for k, v in design.factors.items() if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ]
    xname = "standard_depth" if "standard_depth" in design.factors else (numeric[0] if numeric else None)
    others = [k for k in design.factors if k != xname]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=100)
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
    plt.close(fig)


def print_progress(row: dict[str, Any], done: int, total: int) -> None:
    """One line per finished condition on stderr."""
    extra = f": {row['error']}" if row["status"] == "failed" else ""
    t = f" in {row['wall_s']:.1f} s" if row.get("wall_s") is not None else ""
    print(f"study: {done}/{total} {row['id']} {row['status']}{t}{extra}", file=sys.stderr, flush=True)


__all__ += ["parse_design", "write_manifest", "write_summary", "print_progress", "write_display"]
