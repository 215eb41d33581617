"""``scene-ir bench``: speed against error, every tier side by side."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from scene_ir.bundle import prefix_of
from scene_ir.errors import SceneError
from scene_ir.ir import replace
from scene_ir.outputs import check_writable
from scene_ir.scenefile import load

from .cli_args import positive_int, say


def cmd_bench(args: argparse.Namespace) -> int:
    from scene_ir.snyder2005 import snyder2005

    size = args.size or (64 if args.quick else 256)
    if args.scene:
        scene = load(args.scene)
        cam = scene.camera
        scene = replace(scene, camera=replace(cam, width=size, height=max(1, round(size * cam.height / cam.width))))
    else:
        scene = snyder2005(width=size, height=size)
    ladder = None
    if args.ladder:
        try:
            ladder = [int(x) for x in args.ladder.split(",")]
        except ValueError:
            raise SceneError("--ladder", f"expected comma-separated whole numbers (got {args.ladder!r})") from None
        if not ladder or min(ladder) < 4:
            raise SceneError("--ladder", "every rung needs at least 4 spp (4 batches)")
    prefix = prefix_of(args.output)
    for ext in (".csv", ".json", ".png", ".md"):
        check_writable(Path(f"{prefix}{ext}"))
    from scene_ir_app.bench import CONFIGS, run_bench

    configs = None
    if args.configs:
        by_name = {c.name: c for c in CONFIGS}
        names = [n.strip() for n in args.configs.split(",") if n.strip()]
        unknown = [n for n in names if n not in by_name]
        if unknown or not names:
            raise SceneError(
                "--configs",
                f"unknown configuration {unknown[0] if unknown else '(none)'!r}; choose from {', '.join(by_name)}",
            )
        configs = [by_name[n] for n in names]
    t0 = time.perf_counter()
    res = run_bench(
        scene,
        prefix,
        quick=args.quick,
        ref_spp=args.ref_spp,
        ladder=ladder,
        configs=configs,
        progress=lambda m: say(f"bench: {m} ({time.perf_counter() - t0:.0f} s)"),
    )
    from scene_ir_app.bench import markdown

    print(markdown(res).split("\n\n", 3)[-1])
    print(f"wrote {prefix}.csv {prefix}.json {prefix}.png {prefix}.md in {time.perf_counter() - t0:.0f} s")
    return 0


def add_bench(sub) -> None:
    """The ``bench`` subcommand."""
    s = sub.add_parser("bench", help="speed against error: Mitsuba configurations and the preview")
    s.add_argument("--scene", help="scene file (default: the Snyder 2005 room)")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.csv/.json/.png/.md")
    s.add_argument("--quick", action="store_true", help="64x64, ladder 16/64/256, reference 4096 spp")
    s.add_argument("--size", type=positive_int, help="image width = height (default 256; 64 with --quick)")
    s.add_argument("--ref-spp", type=positive_int, help="spp of the cached converged reference")
    s.add_argument("--ladder", help="comma-separated spp ladder, e.g. 16,64,256,1024")
    s.add_argument("--configs", help="comma-separated configuration names (default: all; see docs/bench)")
    s.set_defaults(func=cmd_bench)
