"""GPU against CPU for the reference renderer: the same script on any machine.

    python -m scene_ir_app.gpu_bench [-o out/gpu_bench.json] [--size 512] [--ladder 64,256,1024]

Renders the default room with every usable variant (``cuda_ad_mono`` when
Dr.Jit finds a CUDA device, ``llvm_ad_mono`` when libLLVM ≥ 16 is present) at
each rung of the ladder, 16 batches per rung, each variant in its own process
(Mitsuba holds one variant per process), and writes the time per sample, the
patch luminances ± SE and the machine (CPU, cores, GPU name from
``nvidia-smi`` when there is one). On a machine without a GPU it says so in
the output and still measures the CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["main", "machine"]


def machine() -> dict[str, Any]:
    """CPU, cores and (when nvidia-smi answers) the GPU's name and memory."""
    gpu = None
    if shutil.which("nvidia-smi"):
        r = subprocess.run(
            ["nvidia-smi", "--query-gpu=name,memory.total,driver_version", "--format=csv,noheader"],
            capture_output=True,
            text=True,
        )
        gpu = r.stdout.strip() or None
    cpu = platform.processor() or "unknown"
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "gpu": gpu, "python": platform.python_version()}


def _one_variant(variant: str, size: int, ladder: list[int]) -> dict[str, Any]:
    """Runs in a child process: the ladder with one variant."""
    import exporters.mitsuba as em
    from scene_ir import snyder2005

    em.choose_variant(variant, notice=lambda m: None)  # this child process's one variant
    scene = snyder2005(width=size, height=size)
    em.render_reference(scene, spp=16, batches=16, variant=variant, notice=lambda m: None)  # JIT, kernels cached
    rungs = []
    for spp in ladder:
        t0 = time.perf_counter()
        r = em.render_reference(scene, spp=spp, batches=16, variant=variant, notice=lambda m: None)
        wall = time.perf_counter() - t0
        rungs.append(
            {
                "spp": r.meta["spp"],
                "wall_s": wall,
                "render_s": r.meta["render_s"],
                "s_per_spp": r.meta["render_s"] / r.meta["spp"],
                "standard": r.regions["standard"].to_json(),
                "comparison": r.regions["comparison"].to_json(),
            }
        )
    return {"variant": variant, "size": size, "rungs": rungs}


def main(argv: list[str] | None = None) -> int:
    """Time every usable variant, each in a child process; write the JSON report atomically."""
    p = argparse.ArgumentParser(prog="python -m scene_ir_app.gpu_bench", description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", default="out/gpu_bench.json")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--ladder", default="64,256,1024")
    p.add_argument("--child", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    ladder = [int(x) for x in args.ladder.split(",")]
    if args.child:
        print(json.dumps(_one_variant(args.child, args.size, ladder)))
        return 0
    import exporters.mitsuba as em
    from scene_ir.errors import SceneError
    from scene_ir.outputs import atomic_write_text, check_writable

    out = Path(args.output)
    try:
        check_writable(out)  # before the renders
    except SceneError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    variants = (["cuda_ad_mono"] if em.cuda_usable() else []) + (["llvm_ad_mono"] if em.llvm_library() else [])
    variants = variants or ["scalar_rgb"]
    result: dict[str, Any] = {"machine": machine(), "cuda_usable": em.cuda_usable(), "results": []}
    if not result["cuda_usable"]:
        result["note"] = "no usable CUDA device on this machine: only CPU variants were measured"
        print(f"gpu_bench: {result['note']}", file=sys.stderr)
    for v in variants:
        cmd = [sys.executable, "-m", "scene_ir_app.gpu_bench", "--child", v, "--size", str(args.size)]
        r = subprocess.run(cmd + ["--ladder", args.ladder], capture_output=True, text=True)
        if r.returncode != 0:
            result["results"].append({"variant": v, "error": (r.stderr.strip().splitlines() or ["failed"])[-1]})
            continue
        res = json.loads(r.stdout.strip().splitlines()[-1])
        result["results"].append(res)
        for rung in res["rungs"]:
            print(
                f"{v}: {args.size}² {rung['spp']} spp in {rung['render_s']:.2f} s ({rung['s_per_spp'] * 1e3:.2f} ms/spp)"
            )
    atomic_write_text(out, json.dumps(result, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
