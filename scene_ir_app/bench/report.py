"""The bench's results as files: ``bench.csv``, ``bench.json``, ``bench.md`` (tables) and ``bench.png``
(relative MSE against time, log-log, every tier), written together or not at all."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.outputs import atomic_outputs

__all__ = ["summary", "machine", "write", "markdown"]


def summary(rows: list[dict[str, Any]], ladder: list[int], setup_s: dict[str, float] | None = None) -> dict[str, Any]:
    """Per configuration: rel_mse × time (constant when unbiased: lower is better), slope, speed-up at equal error.

    ``setup_s``: configuration -> one-off time (s) before its first rung (a guided tier's training), added to
    its time to the published error."""
    setup_s = setup_s or {}
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["config"], []).append(r)
    out: dict[str, Any] = {}
    pub = by.get("published")
    target = None
    if pub:
        k = float(np.median([r["rel_mse"] * r["spp"] for r in pub if r["rel_mse"] > 0]))
        target = k / 4096.0  # rel_mse of the published 4096-spp render (variance-dominated, ∝ 1/spp)
    for name, rs in by.items():
        rs = [r for r in rs if r["rel_mse"] > 0]
        entry: dict[str, Any] = {}
        if len(rs) >= 2 and rs[0]["spp"] > 0:
            x = np.log([r["spp"] for r in rs])
            y = np.log([r["rel_mse"] for r in rs])
            entry["mse_slope"] = float(np.polyfit(x, y, 1)[0])
        if rs and rs[0]["spp"] > 0:
            t_per_spp = float(np.median([r["time_s"] / r["spp"] for r in rs]))
            entry["time_per_spp_s"] = t_per_spp
            if target is not None:
                # unbiased: rel_mse ≈ c/spp, so spp needed = c/target (measured c at the largest rung)
                last = rs[-1]
                floor = min(r["rel_mse"] for r in rs)
                if floor <= target or not any(r["biased"] for r in rs):
                    c = last["rel_mse"] * last["spp"]
                    entry["spp_to_published_4096_error"] = c / target
                    entry["time_to_published_4096_error_s"] = c / target * t_per_spp + setup_s.get(name, 0.0)
                    if name in setup_s:
                        entry["setup_s"] = setup_s[name]
                else:
                    entry["time_to_published_4096_error_s"] = None  # its bias floor lies above the target
        out[name] = entry
    if target is not None and "published" in out and out["published"].get("time_to_published_4096_error_s"):
        tp = out["published"]["time_to_published_4096_error_s"]
        for e in out.values():
            t = e.get("time_to_published_4096_error_s")
            e["speedup_vs_published"] = tp / t if t else None
        out["_target_rel_mse"] = target
    return out


def machine(threads: int) -> dict[str, Any]:
    """CPU model, cores, render threads, Python version and platform."""
    import platform

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "threads": threads,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def write(prefix: Path, result: dict[str, Any]) -> None:
    """``<prefix>.csv/.json/.md/.png``, all or none."""
    rows = result["rows"]
    fields = list(rows[0].keys()) if rows else []

    def write_csv(p: Path) -> None:
        with p.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(rows)

    with atomic_outputs() as outs:
        outs.write(Path(f"{prefix}.csv"), write_csv)
        outs.write(Path(f"{prefix}.json"), lambda p: p.write_text(json.dumps(result, indent=1) + "\n"))
        outs.write(Path(f"{prefix}.md"), lambda p: p.write_text(markdown(result)))
        outs.write(Path(f"{prefix}.png"), lambda p: _plot(p, result))


def markdown(result: dict[str, Any]) -> str:
    """The results as a markdown table."""
    m = result["machine"]
    s = result["summary"]
    lines = [
        f"# Speed against error: {result['scene']} at {result['width']}x{result['height']}",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores ({m['threads']} threads), Python {m['python']}.",
        f"Reference: the published configuration's content rendered with llvm_ad_rgb at {result['reference']['spp']} "
        f"spp in {result['reference']['time_s']:.0f} s; its own relative MSE "
        f"{result['reference']['rel_mse_of_reference']:.2e} is subtracted from every MSE.",
        f"Each rung: {result['batches']} independent batches. Error target: the published configuration at "
        f"4096 spp, relative MSE {s.get('_target_rel_mse', float('nan')):.2e}.",
        "",
        "| config | spp | time s | JIT s | peak MB | rel. MSE | std. patch bias % (± SE) | comp. patch bias % (± SE) "
        "| efficiency |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        sb = f"{r.get('standard_bias_pct', float('nan')):+.2f} ± {r.get('standard_se_pct', float('nan')):.2f}"
        cb = f"{r.get('comparison_bias_pct', float('nan')):+.2f} ± {r.get('comparison_se_pct', float('nan')):.2f}"
        lines.append(
            f"| {r['config']}{' (' + r['note'] + ')' if r.get('note') else ''} | {r['spp']} | {r['time_s']:.2f}"
            f"{' (process ' + format(r['process_s'], '.2f') + ')' if r.get('process_s') else ''} "
            f"| {r['jit_s']:.2f} | {r['peak_rss_mb']:.0f} "
            f"| {r['rel_mse']:.3e} | {sb} | {cb} | {r['efficiency']:.3g} |"
        )
    lines += [
        "",
        "| config | MSE slope vs spp | s per spp | time to the published 4096-spp error | speed-up |",
        "|---|---|---|---|---|",
    ]
    for name, e in s.items():
        if name.startswith("_"):
            continue
        t = e.get("time_to_published_4096_error_s")
        sp = e.get("speedup_vs_published")
        t_txt = f"{t:.1f} s" if t else "not reached (bias floor)"
        sp_txt = f"{sp:.1f}×" if sp else "-"
        slope = e.get("mse_slope", float("nan"))
        lines.append(f"| {name} | {slope:.2f} | {e.get('time_per_spp_s', float('nan')):.4f} | {t_txt} | {sp_txt} |")
    return "\n".join(lines) + "\n"


def _plot(path: Path, result: dict[str, Any]) -> None:
    """Relative MSE against time, log-log: every configuration, the published one and the default highlighted; a
    guided tier's time includes its guide's training (its ``setup_s``), drawn with triangles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6), dpi=100)
    by: dict[str, list[dict[str, Any]]] = {}
    for r in result["rows"]:
        by.setdefault(r["config"], []).append(r)
    for name, rs in by.items():
        setup = result["summary"].get(name, {}).get("setup_s") or result.get("configs", {}).get(name, {}).get("setup_s")
        t = [r["time_s"] + (setup or 0.0) for r in rs]
        e = [max(r["rel_mse"], 1e-12) for r in rs]
        if setup:
            biased = rs[0]["biased"]
            ax.plot(
                t,
                e,
                "^--" if biased else "^-",
                ms=7,
                lw=2,
                label=f"{name} (training included{', biased' if biased else ''})",
            )
        elif name == "published":
            ax.plot(t, e, "o-", color="k", lw=3, label=name + " (highlighted)", zorder=5)
        elif name == "llvm_mono_env0":
            ax.plot(t, e, "o-", color="#e07000", lw=3, label=name + " (the default)", zorder=4)
        elif name == "preview":
            ax.plot(t, e, "*", ms=14, color="#c03030", label=name)
        elif name == "viewer":
            ax.plot(t, e, "P", ms=12, color="#2060c0", label=name + " (one frame)")
        elif name == "denoised":
            ax.plot(t, e, "D-", ms=7, lw=2, color="#20a060", label=name + " (biased)")
        else:
            ax.plot(
                t,
                e,
                "o-" if not rs[0]["biased"] else "s--",
                lw=1.2,
                label=name + (" (biased)" if rs[0]["biased"] else ""),
            )
    tgt = result["summary"].get("_target_rel_mse")
    if tgt:
        ax.axhline(tgt, color="k", ls=":", lw=1, label="published @ 4096 spp")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("render time, s (JIT excluded; guided: training included)")
    ax.set_ylabel("relative MSE vs converged published image")
    ax.set_title(f"{result['scene']} {result['width']}x{result['height']}, {result['machine']['cores']} cores")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(str(path), format="png")
    plt.close(fig)
