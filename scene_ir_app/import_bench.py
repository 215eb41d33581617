"""Time ``scene-ir import`` on files: ``python -m scene_ir_app.import_bench FILE [FILE ...] [--repeat N]``.

For every file it prints the median in-process import time (reading, recognition and validation, the
imports of the libraries already paid) and the wall time of one whole ``scene-ir import`` command in a
fresh process (Python start and library imports included). Extra arguments after ``--`` go to the import
(e.g. ``-- --environment 0.05``). It writes nothing but a scratch scene file in a temporary folder.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _in_process(path: Path, extra: list[str], repeat: int) -> list[float]:
    import exporters
    from scene_ir_app.cli import build_parser
    from scene_ir_app.import_cmd import options_of

    args = build_parser().parse_args(["import", str(path), "-o", "x.json", *extra])
    options = options_of(args)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        exporters.import_scene(path, options, report=True)
        times.append(time.perf_counter() - t0)
    return times


def _command(path: Path, extra: list[str]) -> float:
    with tempfile.TemporaryDirectory() as td:
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "scene_ir_app.cli", "import", str(path), "-o", str(Path(td) / "s.json"), *extra],
            capture_output=True,
            text=True,
        )
        dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"error: {path}: {r.stderr.strip()}")
    return dt


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(prog="python -m scene_ir_app.import_bench", description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", type=Path)
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args(argv)
    print("file | in-process median (s) | min (s) | whole command (s)")
    for f in a.files:
        t = _in_process(f, extra, a.repeat)
        print(f"{f} | {statistics.median(t):.3f} | {min(t):.3f} | {_command(f, extra):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
