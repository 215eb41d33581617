"""``scene-ir study``: every condition of one or more designs rendered with Dask, resumably."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from scene_ir.outputs import check_writable

from .cli_args import default_cache_dir, nonneg_int, say

__all__ = ["cmd_study", "add_study"]


def cmd_study(args: argparse.Namespace) -> int:
    from scene_ir.display import load_display
    from scene_ir_app.study import load_design, print_progress, quiet_third_party_loggers, run_studies, study_folders

    quiet_third_party_loggers()  # process state, set by the application (Dask's loggers would chatter)

    designs = [load_design(p) for p in args.design]
    folders = study_folders(designs)
    display = load_display(args.display) if args.display else None
    out = Path(args.output)
    if args.dry_run:
        return _dry_run(designs)
    for f in folders:
        check_writable(out / f / "manifest.json")
    t0 = time.perf_counter()
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=None, unit="condition", desc=", ".join(d.name for d in designs), file=sys.stderr)

    def progress(row: dict[str, Any], done: int, total: int) -> None:
        if bar is None:
            print_progress(row, done, total)
        else:
            bar.total = total
            bar.update(1)

    try:
        results = run_studies(
            designs,
            out,
            scheduler=args.scheduler,
            retries=args.retries,
            force=args.force,
            cache=default_cache_dir(),
            display=display,
            progress=progress,
        )
    finally:
        if bar is not None:
            bar.close()
    return _report(designs, results, out, time.perf_counter() - t0)


def _report(designs: list, results: list, out: Path, wall_s: float) -> int:
    """Print what every study did and wrote; 1 (and one error line) when a condition failed, else 0."""
    failed = []
    for design, result in zip(designs, results, strict=True):
        counts = {s: sum(r["status"] == s for r in result.rows) for s in ("done", "skipped", "failed")}
        where = out / result.folder
        print(
            f"study {design.name}: {len(result.rows)} conditions on {result.scheduler} "
            f"({counts['done']} rendered, {counts['skipped']} already done, {counts['failed']} failed)"
        )
        print(
            f"wrote {where / 'manifest.csv'} {where / 'manifest.json'} {where / 'summary.csv'} {where / 'summary.png'}"
        )
        failed += result.failed
    if len(designs) > 1:
        print(f"wrote {out / 'summary.csv'} {out / 'summary.png'} (the studies side by side)")
    print(f"{len(designs)} {'study' if len(designs) == 1 else 'studies'} in {wall_s:.1f} s")
    if failed:
        names = ", ".join(f"{r['id']} ({r['error']})" for r in failed)
        total = sum(len(r.rows) for r in results)
        say(f"error: study: {len(failed)} of {total} conditions failed: {names}")
        return 1
    return 0


def _dry_run(designs: list) -> int:
    """``study --dry-run``: list every condition with its estimated time and disk; write nothing."""
    from scene_ir_app.study_plan import plan, plan_lines

    t0 = time.perf_counter()
    estimates = plan(designs)  # no bake cache either: nothing is written outside a temporary folder
    print("\n".join(plan_lines(estimates, time.perf_counter() - t0)))
    return 0


def add_study(sub) -> None:
    """The ``study`` subcommand."""
    s = sub.add_parser("study", help="render every condition of a design (TOML) with Dask, resumably")
    s.add_argument(
        "design",
        nargs="+",
        help="design file(s) (.toml): [study] [factors] [fixed] [outputs]; several run together, each in "
        "OUTPUT/<its name>/, with OUTPUT/summary.png putting them side by side",
    )
    s.add_argument("-o", "--output", required=True, help="study folder (manifest, summary, conditions/<id>/)")
    s.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--resume", action="store_true", help="skip finished conditions (also the default)")
    s.add_argument("--force", action="store_true", help="render every condition again")
    s.add_argument("--retries", type=nonneg_int, default=2, help="retries of a failing condition (default 2)")
    s.add_argument(
        "--display",
        help="display file (.json): peak white, black, bit depth, gamma or LUT; or a colour display's primaries",
    )
    s.add_argument(
        "--dry-run",
        action="store_true",
        help="list the conditions with the time and disk each will take, from a small calibration render of each; "
        "write nothing",
    )
    s.set_defaults(func=cmd_study)
