"""The comparison picture: reference | test | signed relative error, and a per-region bias chart."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.images import srgb_encode


def plot_comparison(
    path: Path | str,
    ref: np.ndarray,
    test: np.ndarray,
    result: dict[str, Any],
    ref_label: str = "reference",
    test_label: str = "test",
    limit_pct: float = 20.0,
) -> None:
    """Write the comparison figure (PNG) to ``path``.

    The error map is (test − ref) / ref in percent, clipped at ±``limit_pct``;
    the bar chart shows each region's bias with a ±2 SE bar.
    """
    from matplotlib.figure import Figure  # a figure of its own: no pyplot state, no backend switch

    fig = Figure(figsize=(13, 8.5), dpi=100)
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 0.8])
    for k, (img, title) in enumerate(((ref, ref_label), (test, test_label))):
        ax = fig.add_subplot(gs[0, k])
        ax.imshow(srgb_encode(img), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        ax.set_title(f"{title}  (sRGB display of linear luminance)", fontsize=9)
        ax.axis("off")
    ax = fig.add_subplot(gs[0, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(ref > 0, (test - ref) / ref * 100.0, np.nan)
    im = ax.imshow(rel, cmap="RdBu_r", vmin=-limit_pct, vmax=limit_pct, interpolation="nearest")
    ax.set_title(f"signed relative error (test − ref)/ref, %  (clipped at ±{limit_pct:g}%)", fontsize=9)
    ax.axis("off")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="%")

    ax = fig.add_subplot(gs[1, :])
    regs = [(n, r) for n, r in result["regions"].items() if r["pixels"] and r.get("bias_pct") is not None]
    names = [n for n, _ in regs]
    bias = np.array([r["bias_pct"] for _, r in regs])
    err = np.array([2 * (r["bias_se_pct"] or 0.0) for _, r in regs])
    colours = [
        "#444444" if r["kind"] == "group" else ("#c03030" if abs(b) > 5 else "#3070c0")
        for (_, r), b in zip(regs, bias, strict=True)
    ]
    x = np.arange(len(names))
    ax.bar(x, bias, yerr=err, color=colours, capsize=2)
    ax.axhline(0, color="k", lw=0.8)
    for lim in (-5, 5):
        ax.axhline(lim, color="#c03030", lw=0.6, ls=":")
    for lim in (-2, 2):
        ax.axhline(lim, color="#888888", lw=0.6, ls=":")
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("bias of test vs reference, % (bars: ±2 SE)")
    img = result["image_interior"]
    ax.set_title(
        f"per-region bias (interior pixels, margin {result['margin_px']} px) — "
        f"image: relMSE {img['rel_mse']:.2e}, within 2%: {img['within_2pct']:.0%}, "
        f"within 5%: {img['within_5pct']:.0%}; dark grey = groups",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(str(path), format="png")
