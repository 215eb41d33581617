"""``scene-ir schema``: the scene file's JSON schema."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scene_ir.outputs import atomic_outputs
from scene_ir.scenefile import json_schema


def cmd_schema(args: argparse.Namespace) -> int:
    text = json.dumps(json_schema(), indent=1) + "\n"
    if args.output:
        with atomic_outputs() as outs:
            outs.write(Path(args.output), lambda p: p.write_text(text, encoding="utf-8"))
    else:
        sys.stdout.write(text)
    return 0


def add_schema(sub) -> None:
    """The ``schema`` subcommand."""
    s = sub.add_parser("schema", help="print (or write) the JSON Schema of scene files")
    s.add_argument("-o", "--output")
    s.set_defaults(func=cmd_schema)
