"""Compare two linear luminance images of one scene, per region, with error bars.

Everything is computed in linear float. Region statistics use the *interior*
pixels of each region (pixels whose neighbours within ``margin`` pixels show
the same object), so that pixels mixing two objects — through a pixel's
footprint or a reconstruction filter — do not bias a region's mean.

Standard errors come from :meth:`scene_ir.result.RenderResult.region`:
independent batches when there are any (exact for any mask), else the
per-pixel standard errors assuming independent pixels, else zero (a
deterministic image such as a rasterized preview).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SceneError
from .ir import Scene, replace
from .raycast import cell_map
from .records import JsonRecord, records_json
from .result import RenderResult
from .stats import Region, interior, region_masks, zscore
from .tol import tol

__all__ = ["compare", "image_metrics", "region_table", "cell_table", "RegionComparison"]

#: Check cells with fewer interior pixels than this are not reported.
MIN_CELL_PIXELS = 16


def image_metrics(ref: np.ndarray, test: np.ndarray, mask: np.ndarray) -> dict[str, float]:
    """Image-level error of ``test`` against ``ref`` over ``mask``.

    rel_mse: mean (t − r)² / mean r²; mare: mean |t − r| / (r + ε) with
    ε = 1% of the mean reference; within_2pct / within_5pct: fraction of
    pixels with |t − r| ≤ 0.02·r (0.05·r).
    """
    r = ref[mask].astype(np.float64)
    t = test[mask].astype(np.float64)
    if r.size == 0:
        raise SceneError("compare", "no pixel shows geometry: nothing to compare")
    eps = 0.01 * max(float(r.mean()), tol.tiny)
    d = t - r
    return {
        "pixels": int(r.size),
        "rel_mse": float(np.mean(d**2) / max(np.mean(r**2), tol.tiny)),
        "mare": float(np.mean(np.abs(d) / (np.abs(r) + eps))),
        "within_2pct": float(np.mean(np.abs(d) <= 0.02 * np.abs(r))),
        "within_5pct": float(np.mean(np.abs(d) <= 0.05 * np.abs(r))),
        "mean_ref": float(r.mean()),
        "mean_test": float(t.mean()),
    }


@dataclass(frozen=True)
class RegionComparison(JsonRecord):
    """One region of :func:`compare`: both images' mean ± SE over its interior pixels, the bias and the z-score.

    Attributes
    ----------
    kind, role, pixels
        As in :class:`scene_ir.records.RegionStat` (``pixels``: interior pixels).
    ref_mean, ref_se, test_mean, test_se
        Each image's mean and standard error (:meth:`RenderResult.region`); None without pixels.
    bias_pct, bias_se_pct
        (test − ref) in % of ref, and its standard error; None without pixels or where ref is 0.
    z
        The z-score of test against ref (:func:`scene_ir.stats.zscore`); None without an error bar.
    se_from
        How each standard error was estimated: ``{"ref": ..., "test": ...}`` ('batches', 'pixels' or 'none').
    """

    kind: str
    role: str | None
    pixels: int
    ref_mean: float | None = None
    ref_se: float | None = None
    test_mean: float | None = None
    test_se: float | None = None
    bias_pct: float | None = None
    bias_se_pct: float | None = None
    z: float | None = None
    se_from: dict[str, str] | None = None

    @classmethod
    def of(cls, reg: Region, ref: RenderResult, test: RenderResult) -> RegionComparison:
        """Measure ``reg`` (its mask) in both images."""
        n = int(reg.mask.sum())
        if not n:
            return cls(reg.kind, reg.role, 0)
        rm, rse, rhow = ref.region(reg.mask)
        tm, tse, thow = test.region(reg.mask)
        return cls(
            reg.kind,
            reg.role,
            n,
            ref_mean=rm,
            ref_se=rse,
            test_mean=tm,
            test_se=tse,
            bias_pct=100.0 * (tm - rm) / rm if rm else None,
            bias_se_pct=100.0 * math.hypot(rse, tse) / abs(rm) if rm else None,
            z=zscore(tm, tse, rm, rse),
            se_from={"ref": rhow, "test": thow},
        )

    def to_json(self) -> dict[str, Any]:
        """``{kind, role, pixels}``, and with pixels the measures (``cmp.json``'s ``regions`` entry)."""
        out: dict[str, Any] = {"kind": self.kind, "role": self.role, "pixels": self.pixels}
        if self.pixels:
            out.update(
                ref_mean=self.ref_mean,
                ref_se=self.ref_se,
                test_mean=self.test_mean,
                test_se=self.test_se,
                bias_pct=self.bias_pct,
                bias_se_pct=self.bias_se_pct,
                z=self.z,
                se_from=dict(self.se_from or {}),
            )
        return out


def compare(scene: Scene, ref: RenderResult, test: RenderResult, margin: int = 2) -> dict[str, Any]:
    """Per-region and image-level comparison of ``test`` against ``ref``.

    Returns a JSON-ready dict: ``regions`` (name -> ref mean ± SE, test mean ±
    SE, bias % of ref, z-score, pixels), ``image`` (metrics over every pixel
    that shows geometry, edges included) and ``timings`` from both sidecars.
    """
    if ref.luminance.shape != test.luminance.shape:
        raise SceneError(
            "compare",
            f"image sizes differ: reference {ref.luminance.shape[1]}x{ref.luminance.shape[0]}, "
            f"test {test.luminance.shape[1]}x{test.luminance.shape[0]}",
        )
    h, w = ref.luminance.shape
    cam = scene.camera
    if (cam.width, cam.height) != (w, h):
        if abs(cam.width / cam.height - w / h) > tol.aspect:
            raise SceneError(
                "compare",
                f"images are {w}x{h} but the scene's camera is {cam.width}x{cam.height} (another aspect ratio)",
            )
        cam = replace(cam, width=w, height=h)
    ids, cells = cell_map(scene, cam)
    keep = interior(ids, margin)
    regions = {name: RegionComparison.of(reg, ref, test) for name, reg in region_masks(scene, ids, keep).items()}
    geometry = ids > 0
    out = {
        "margin_px": margin,
        "regions": records_json(regions),
        "image": image_metrics(ref.luminance, test.luminance, geometry),
        "image_interior": image_metrics(ref.luminance, test.luminance, geometry & keep),
        "cells": check_cells(scene, ids, cells, ref, test, margin),
        "ref": {"name": ref.name, **_timing(ref.meta)},
        "test": {"name": test.name, **_timing(test.meta)},
    }
    return out


def _per_label(img: RenderResult, labels: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of ``img`` over each label 0..n−1 (labels −1 are ignored), as in RenderResult.region."""
    keep = labels >= 0
    lab = labels[keep]
    count = np.maximum(np.bincount(lab, minlength=n), 1)
    mean = np.bincount(lab, weights=img.luminance[keep].astype(np.float64), minlength=n) / count
    if img.batches is not None and len(img.batches) > 1:
        per = np.stack([np.bincount(lab, weights=b[keep].astype(np.float64), minlength=n) / count for b in img.batches])
        return mean, per.std(axis=0, ddof=1) / math.sqrt(len(per))
    if img.stderr is not None and np.isfinite(img.stderr[keep]).all():
        return mean, np.sqrt(np.bincount(lab, weights=img.stderr[keep].astype(np.float64) ** 2, minlength=n)) / count
    return mean, np.zeros(n)


def check_cells(
    scene: Scene, ids: np.ndarray, cells: np.ndarray, ref: RenderResult, test: RenderResult, margin: int
) -> dict[str, Any]:
    """Per check cell of every rectangle (interior pixels): how many are within 3%, and the worst ones."""
    key = np.where(cells >= 0, ids.astype(np.int64) * 1_000_000 + cells, -1)
    keep = interior(key, margin) & (key >= 0)
    uniq, labels = np.unique(np.where(keep, key, -1), return_inverse=True)
    labels = labels.reshape(key.shape) - (1 if uniq[0] == -1 else 0)
    uniq = uniq[uniq >= 0]
    n = len(uniq)
    pixels = np.bincount(labels[labels >= 0], minlength=n)
    rm, rse = _per_label(ref, labels, n)
    tm, tse = _per_label(test, labels, n)
    rows = []
    for i in np.nonzero((pixels >= MIN_CELL_PIXELS) & (rm > 0))[0]:
        obj = scene.objects[int(uniq[i] // 1_000_000) - 1]
        cols = obj.material.cells[1]
        c = int(uniq[i] % 1_000_000)
        se = math.hypot(rse[i], tse[i])
        rows.append(
            {
                "object": obj.name,
                "row": c // cols,
                "col": c % cols,
                "pixels": int(pixels[i]),
                "ref_mean": float(rm[i]),
                "ref_se": float(rse[i]),
                "test_mean": float(tm[i]),
                "bias_pct": float(100 * (tm[i] - rm[i]) / rm[i]),
                "bias_se_pct": float(100 * se / rm[i]),
                "z": zscore(float(tm[i]), float(tse[i]), float(rm[i]), float(rse[i])),
            }
        )
    rows.sort(key=lambda r: -abs(r["bias_pct"]))
    within = [abs(r["bias_pct"]) <= 3.0 for r in rows]
    return {
        "min_pixels": MIN_CELL_PIXELS,
        "count": len(rows),
        "within_3pct": float(np.mean(within)) if rows else None,
        "worst": rows[:10],
    }


def cell_table(result: dict[str, Any], most: int = 3) -> list[str]:
    """Lines naming the worst check cells."""
    c = result.get("cells")
    if not c or not c["count"]:
        return []
    lines = [f"  check cells ({c['count']} with >= {c['min_pixels']} interior px): {c['within_3pct']:.1%} within 3%"]
    for r in c["worst"][:most]:
        z = f", z {r['z']:.1f}" if r["z"] is not None else ""
        lines.append(
            f"    worst: {r['object']}[{r['row']},{r['col']}] {r['bias_pct']:+.2f} ± {r['bias_se_pct']:.2f}% "
            f"({r['pixels']} px{z})"
        )
    return lines


def _timing(meta: dict[str, Any] | None) -> dict[str, Any]:
    if not meta:
        return {}
    keys = ("renderer", "variant", "spp", "wall_s", "render_s", "first_batch_s", "bake_s", "draw_s", "width", "height")
    return {k: meta[k] for k in keys if k in meta}


def region_table(result: dict[str, Any], names: list[str] | None = None) -> list[str]:
    """Lines of a short per-region table (the groups and the patches by default)."""
    regs = result["regions"]
    if names is None:
        names = [n for n, r in regs.items() if r["kind"] == "group" or (r["role"] or "").endswith("patch")]
    lines = [f"  {'region':<12} {'pixels':>7} {'reference':>20} {'test':>10} {'bias %':>14} {'z':>8}"]
    for n in names:
        r = regs.get(n)
        if not r or not r["pixels"]:
            continue
        z = f"{r['z']:8.1f}" if r["z"] is not None else f"{'-':>8}"
        bias = f"{r['bias_pct']:+6.2f} ± {r['bias_se_pct']:.2f}" if r["bias_pct"] is not None else "-"
        lines.append(
            f"  {n:<12} {r['pixels']:>7} {r['ref_mean']:>11.5f} ± {r['ref_se']:.5f} "
            f"{r['test_mean']:>10.5f} {bias:>14} {z}"
        )
    return lines
