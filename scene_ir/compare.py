"""Compare two linear luminance images of one scene, per region, with error bars.

Everything is computed in linear float. Region statistics use the *interior*
pixels of each region (pixels whose neighbours within ``margin`` pixels show
the same object), so that pixels mixing two objects — through a pixel's
footprint or a reconstruction filter — do not bias a region's mean.

Standard errors come from :meth:`scene_ir.result.RenderResult.region`:
independent batches when there are any (exact for any mask), else the
per-pixel standard errors assuming independent pixels, else zero (a
deterministic image such as a rasterized preview).

Colour
------
Two results with colour channels (:attr:`RenderResult.channels`) are compared per channel as well: every region
gets, for each channel both have (Y always among them), each image's mean ± SE, the relative difference and the
z-score; where both give XYZ (X, Y, Z, or linear Rec. 709 R, G, B through its matrix) also each image's CIE 1931
(x, y) ± SE, Δ(x, y) and CIEDE2000 ΔE₀₀ (colour-science's ``XYZ_to_Lab`` and ``delta_E(..., "CIE 2000")``) against
the white of :func:`lab_white`, recorded in the result's ``colour`` entry. A grey image against a colour one is
compared in Y only (the luminance comparison), which ``colour.note`` says; two grey images give exactly what they
gave before colour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import replace as with_fields
from typing import Any

import numpy as np

from .errors import SceneError
from .ir import Scene, replace
from .raycast import cell_map
from .records import JsonRecord, records_json
from .result import RenderResult
from .stats import Region, chromaticity, interior, region_masks, zscore
from .tol import tol

__all__ = ["compare", "image_metrics", "region_table", "cell_table", "RegionComparison", "lab_white", "LAB_WHITE"]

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
    channels
        Colour comparisons only: channel → ``{ref_mean, ref_se, test_mean, test_se, rel_diff_pct,
        rel_diff_se_pct, z}`` (relative difference (test − ref)/ref in %); None otherwise.
    chromaticity
        Where both images give XYZ: ``{ref: {x: [x, se], y: [y, se]}, test: …, delta_xy, delta_xy_se, ref_lab,
        test_lab, delta_e00}`` (Δ(x, y) the distance of the two chromaticities, its SE to first order; L*a*b*
        and ΔE₀₀ against :func:`lab_white`); None otherwise.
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
    channels: dict[str, dict[str, float | None]] | None = None
    chromaticity: dict[str, Any] | None = None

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
            for key in ("channels", "chromaticity"):
                if getattr(self, key) is not None:
                    out[key] = getattr(self, key)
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
    masks = region_masks(scene, ids, keep)
    regions = {name: RegionComparison.of(reg, ref, test) for name, reg in masks.items()}
    colour = _colour_comparison(scene, masks, regions, ref, test)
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
    if colour is not None:
        out["colour"] = colour
    return out


# --------------------------------------------------------------------------- colour

#: How the white of CIELAB is chosen (:func:`lab_white`), as recorded in a comparison's ``colour.lab_white``.
LAB_WHITE = (
    "CIE D65 chromaticity (x, y) = (0.3127, 0.3290), the white of the sRGB display and of every RGB space here, "
    "scaled to the brightest mean Y of the reference's objects that are not lights (interior pixels)"
)


def lab_white(scene: Scene, masks: dict[str, Region], ref: RenderResult) -> dict[str, Any]:
    """The reference white of every L*a*b* and ΔE₀₀ of a comparison: the one place it is defined (:data:`LAB_WHITE`).

    Its chromaticity is D65's; its Y is the reference image's brightest object region that is not a light. A lamp
    is self-luminous and many times brighter than any surface (it would push every surface's L* down); the
    brightest surface plays the scene's white, so L* ≈ 100 there and ΔE₀₀ is measured at the scene's own
    brightness. It depends on the reference only, so every test compared with one reference gets the same white.
    ``{"xy", "Y", "XYZ", "from", "rule"}``; with no lit surface it falls back to the brightest region.
    """
    import colour

    lights = {obj.name for obj in scene.lights}
    means = {n: float(ref.luminance[r.mask].mean()) for n, r in masks.items() if r.kind == "object" and r.mask.any()}
    surfaces = {n: y for n, y in means.items() if n not in lights and y > 0}
    pool = surfaces or {n: y for n, y in means.items() if y > 0}
    if not pool:
        raise SceneError("compare", "the reference has no region brighter than 0: no white for L*a*b*")
    name = max(pool, key=pool.__getitem__)
    xy = np.asarray(colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"], dtype=np.float64)
    y = pool[name]
    return {
        "xy": [float(v) for v in xy],
        "Y": y,
        "XYZ": [float(v) * y for v in colour.xy_to_XYZ(xy)],
        "from": f"object '{name}' of the reference",
        "rule": LAB_WHITE,
    }


def _xyz_matrix(channels: tuple[str, ...]) -> np.ndarray | None:
    """(3, C) matrix from the C ``channels`` to X, Y, Z, or None where they give no XYZ (L, M, S; Y alone)."""
    from .colour import rgb_to_xyz

    for names, to_xyz in (("XYZ", None), ("RGB", rgb_to_xyz("linear-rec709"))):
        if all(c in channels for c in names):
            pick = np.zeros((3, len(channels)))
            for k, c in enumerate(names):
                pick[k, channels.index(c)] = 1.0
            return pick if to_xyz is None else to_xyz @ pick
    return None


def _channels_of(img: RenderResult) -> tuple[str, ...]:
    """The channels an image can be compared in: its own and Y (every image has Y)."""
    own = tuple(img.channels) if img.colour is not None else ()
    return own if "Y" in own else (*own, "Y")


def _channel_image(img: RenderResult, c: str) -> RenderResult:
    """One channel of ``img`` (mean, per-pixel SE, batches) as a result, to measure with :meth:`RenderResult.region`."""
    if c == "Y":
        return img
    k = img.channels.index(c)
    se = None if img.colour_stderr is None else img.colour_stderr[k]
    batches = None if img.colour_batches is None else img.colour_batches[:, k]
    return RenderResult(img.colour[k], stderr=se, batches=batches)


def _channel_record(mask: np.ndarray, ref: RenderResult, test: RenderResult) -> dict[str, float | None]:
    rm, rse, _ = ref.region(mask)
    tm, tse, _ = test.region(mask)
    return {
        "ref_mean": rm,
        "ref_se": rse,
        "test_mean": tm,
        "test_se": tse,
        "rel_diff_pct": 100.0 * (tm - rm) / rm if rm else None,
        "rel_diff_se_pct": 100.0 * math.hypot(rse, tse) / abs(rm) if rm else None,
        "z": zscore(tm, tse, rm, rse),
    }


def _region_xy(img: RenderResult, m: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
    """Mean XYZ (3,) of ``img`` over ``mask`` (``m``: its channels → XYZ) and its chromaticity ± SE from the
    batches (SE None without batches)."""
    xyz = m @ img.colour[:, mask].astype(np.float64).mean(axis=1)
    if img.colour_batches is not None and len(img.colour_batches) > 1:
        per = img.colour_batches[:, :, mask].astype(np.float64).mean(axis=2) @ m.T
        return xyz, chromaticity(per)
    return xyz, chromaticity(xyz[None])


def _chromaticity_record(
    mask: np.ndarray, ref: RenderResult, test: RenderResult, white: dict[str, Any], ms: tuple[np.ndarray, np.ndarray]
) -> dict[str, Any]:
    """Both images' (x, y) ± SE over ``mask``, Δ(x, y) ± SE and ΔE₀₀ against ``white``."""
    import colour

    (rx, rxy), (tx, txy) = _region_xy(ref, ms[0], mask), _region_xy(test, ms[1], mask)
    out: dict[str, Any] = {"ref": {k: list(v) for k, v in rxy.items()}, "test": {k: list(v) for k, v in txy.items()}}
    if None in (rxy["x"][0], txy["x"][0]):
        return {**out, "delta_xy": None, "delta_xy_se": None, "delta_e00": None}
    d = np.array([txy[k][0] - rxy[k][0] for k in "xy"])
    dist = float(math.hypot(*d))
    ses = [math.hypot(rxy[k][1], txy[k][1]) if rxy[k][1] is not None and txy[k][1] is not None else None for k in "xy"]
    ok = dist > 0 and None not in ses
    labs = [colour.XYZ_to_Lab(v / white["Y"], np.asarray(white["xy"])) for v in (rx, tx)]
    return {
        **out,
        "delta_xy": dist,
        "delta_xy_se": float(math.hypot(d[0] * ses[0], d[1] * ses[1]) / dist) if ok else None,
        "ref_lab": [float(v) for v in labs[0]],
        "test_lab": [float(v) for v in labs[1]],
        "delta_e00": float(colour.delta_E(labs[0], labs[1], method="CIE 2000")),
    }


def _colour_comparison(
    scene: Scene, masks: dict[str, Region], regions: dict[str, RegionComparison], ref: RenderResult, test: RenderResult
) -> dict[str, Any] | None:
    """The ``colour`` entry of :func:`compare` (None for two grey images); fills ``regions``' colour fields."""
    rc, tc = _channels_of(ref), _channels_of(test)
    if rc == ("Y",) and tc == ("Y",):
        return None
    out: dict[str, Any] = {"ref_channels": list(rc), "test_channels": list(tc)}
    if ("Y",) in (rc, tc):
        grey = "reference" if rc == ("Y",) else "test"
        return {**out, "compared": ["Y"], "chromaticity": False, "note": f"the {grey} is grey: compared in Y only"}
    common = [c for c in rc if c in tc]
    ms = (_xyz_matrix(ref.channels), _xyz_matrix(test.channels))
    white = lab_white(scene, masks, ref) if all(m is not None for m in ms) else None
    views = {c: (_channel_image(ref, c), _channel_image(test, c)) for c in common}
    for name, reg in masks.items():
        if not regions[name].pixels:
            continue
        chans = {c: _channel_record(reg.mask, *views[c]) for c in common}
        xy = None if white is None else _chromaticity_record(reg.mask, ref, test, white, ms)
        regions[name] = with_fields(regions[name], channels=chans, chromaticity=xy)
    out.update(compared=common, chromaticity=white is not None)
    if white is None:
        out["note"] = "no chromaticity: one image's channels give no XYZ (L, M, S)"
    else:
        out["lab_white"] = white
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
    """Lines of a short per-region table (the groups and the patches by default); a colour comparison with
    chromaticity adds the ΔE₀₀ and Δ(x, y) columns."""
    regs = result["regions"]
    if names is None:
        names = [n for n, r in regs.items() if r["kind"] == "group" or (r["role"] or "").endswith("patch")]
    colour = bool(result.get("colour", {}).get("chromaticity"))
    head = f"  {'region':<12} {'pixels':>7} {'reference':>20} {'test':>10} {'bias %':>14} {'z':>8}"
    lines = [head + (f" {'ΔE00':>7} {'Δ(x,y)':>8}" if colour else "")]
    for n in names:
        r = regs.get(n)
        if not r or not r["pixels"]:
            continue
        z = f"{r['z']:8.1f}" if r["z"] is not None else f"{'-':>8}"
        bias = f"{r['bias_pct']:+6.2f} ± {r['bias_se_pct']:.2f}" if r["bias_pct"] is not None else "-"
        line = (
            f"  {n:<12} {r['pixels']:>7} {r['ref_mean']:>11.5f} ± {r['ref_se']:.5f} "
            f"{r['test_mean']:>10.5f} {bias:>14} {z}"
        )
        lines.append(line + (_colour_columns(r.get("chromaticity")) if colour else ""))
    return lines


def _colour_columns(xy: dict[str, Any] | None) -> str:
    """The ΔE₀₀ and Δ(x, y) cells of one region's row."""
    e = None if xy is None else xy.get("delta_e00")
    d = None if xy is None else xy.get("delta_xy")
    return (f" {e:7.2f}" if e is not None else f" {'-':>7}") + (f" {d:8.4f}" if d is not None else f" {'-':>8}")
