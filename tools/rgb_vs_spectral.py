"""RGB against spectral rendering of the coloured room (Ruppertsberg & Bloj 2006, measured): ΔE₀₀ per region.

    python tools/rgb_vs_spectral.py OUT.json [--size 128] [--spp 64] [--batches 16] [--depth -1] [--kelvin 3000|E]

Renders :func:`scene_ir.colour_room.coloured_room` in its two forms (``spectral``: measured ColorChecker spectra and
blackbody lamps, llvm_ad_spectral; ``rgb``: the RGB an RGB renderer is given, llvm_ad_rgb), both in XYZ, and
compares them per region with :func:`scene_ir.compare.compare` (the spectral render is the reference). Prints a
Markdown table (region, Y of each ± SE, ΔY %, z, Δ(x, y), ΔE₀₀) and writes the comparison's numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import time

import exporters.mitsuba as em
from scene_ir.colour_room import coloured_room
from scene_ir.compare import compare


def table(cmp: dict) -> str:
    """The Markdown table of a comparison: Y of each render ± SE, ΔY % ± SE, z, (x, y) of each, Δ(x, y), ΔE₀₀."""
    rows = [
        "| region | Y spectral | Y rgb | ΔY % | z | (x, y) spectral | (x, y) rgb | Δ(x, y) | ΔE₀₀ |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in cmp["regions"].items():
        y = (r.get("channels") or {}).get("Y")
        ch = r.get("chromaticity")
        if not y or y.get("ref_mean") is None or not ch:
            continue
        xy = [f"({ch[k]['x'][0]:.4f}, {ch[k]['y'][0]:.4f})" for k in ("ref", "test")]
        rows.append(
            f"| {name} | {y['ref_mean']:.5g} ± {y['ref_se']:.2g} | {y['test_mean']:.5g} ± {y['test_se']:.2g} | "
            f"{y['rel_diff_pct']:+.2f} ± {y['rel_diff_se_pct']:.2f} | {y['z']:+.1f} | {xy[0]} | {xy[1]} | "
            f"{ch['delta_xy']:.4f} | {ch['delta_e00']:.2f} |"
        )
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--spp", type=int, default=64, help="samples per pixel per batch")
    ap.add_argument("--batches", type=int, default=16)
    ap.add_argument("--depth", type=int, default=-1, help="max path depth (-1 unlimited, 2 direct light only)")
    ap.add_argument("--kelvin", default="3000", help="lamp colour temperature (K), or E for the equal-energy white")
    a = ap.parse_args()
    kelvin = None if a.kelvin == "E" else float(a.kelvin)
    results, times = {}, {}
    for form in ("spectral", "rgb"):
        scene = coloured_room(form, lamp_kelvin=kelvin, width=a.size, height=a.size, max_depth=a.depth)
        t0 = time.perf_counter()
        opts = em.MitsubaOptions(channels="XYZ")
        results[form] = em.render_reference(scene, spp=a.spp * a.batches, batches=a.batches, options=opts)
        times[form] = time.perf_counter() - t0
    scene = coloured_room("spectral", lamp_kelvin=kelvin, width=a.size, height=a.size, max_depth=a.depth)
    cmp = compare(scene, results["spectral"], results["rgb"])
    print(table(cmp))
    meta = {k: vars(a)[k] for k in ("size", "spp", "batches", "depth", "kelvin")}
    with open(a.out, "w") as f:
        json.dump({"settings": meta, "seconds": times, "comparison": cmp}, f, indent=1, default=str)


if __name__ == "__main__":
    main()
