"""A study's tables and plots: ``manifest.json`` / ``manifest.csv`` (every condition's record) and
``summary.csv`` / ``summary.png`` (the patches ± SE against the factors; several studies side by side)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scene_ir.outputs import atomic_outputs
from scene_ir_app.study_design import Design

if TYPE_CHECKING:
    from scene_ir_app.study_runner import StudyResult

__all__ = ["SUMMARY_COLUMNS", "write_manifest", "write_summary", "write_side_by_side"]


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
