"""The ``scene-ir`` command line.

Every failure caused by input (missing or broken files, invalid values,
unwritable outputs, bad options) prints one line ``error: <where>: <what>``
per problem on stderr (a scene file lists all its invalid values) and exits
with status 2, leaving no partial output. The CLI sits on
top of both ``scene_ir`` and ``exporters``; exporters are imported only by the
commands that need them. The commands live in ``cmd_*.py`` and
``import_cmd.py``; this module assembles the parser and sets the process up.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from scene_ir import __version__
from scene_ir.errors import SceneError
from scene_ir.scenefile import to_data

from . import (
    cmd_bench,
    cmd_boyaci2004,
    cmd_compare,
    cmd_comparison,
    cmd_doerschner2004,
    cmd_export,
    cmd_preview,
    cmd_render,
    cmd_schema,
    cmd_site,
    cmd_snyder2005,
    cmd_study,
    cmd_validate,
    cmd_view,
    import_cmd,
)
from .cli_args import EXIT_BAD_INPUT, EXIT_INTERNAL, Parser, nonneg_float, positive_int, say

__all__ = ["main", "build_parser", "to_data"]


def build_parser() -> Parser:
    """The parser of every subcommand, in the order ``--help`` lists them."""
    p = Parser(prog="scene-ir", description="Describe a stimulus scene once; render, preview and export it.")
    p.add_argument("--version", action="version", version=f"scene-ir {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for add in (
        cmd_snyder2005.add_snyder2005,
        cmd_doerschner2004.add_doerschner2004,
        cmd_boyaci2004.add_boyaci2004,
        cmd_validate.add_validate,
        cmd_schema.add_schema,
        cmd_render.add_render,
        cmd_bench.add_bench,
        cmd_export.add_export,
        cmd_preview.add_preview,
        cmd_view.add_view,
        cmd_site.add_site,
        cmd_compare.add_compare,
        cmd_comparison.add_comparison,
        cmd_study.add_study,
    ):
        add(sub)
    import_cmd.add_parser(sub, positive_int, nonneg_float)
    return p


def _process_setup() -> None:
    """Process-wide state, set once here and nowhere in the library: the library's loggers ("scene_ir",
    "exporters") print their messages as plain lines on stderr."""
    import logging

    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    for name in ("scene_ir", "exporters"):
        log = logging.getLogger(name)
        if not any(getattr(h, "_scene_ir_cli", False) for h in log.handlers):
            handler._scene_ir_cli = True  # type: ignore[attr-defined]
            log.addHandler(handler)
            log.setLevel(logging.INFO)
            log.propagate = False


def main(argv: Sequence[str] | None = None) -> int:
    _process_setup()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except SceneError as exc:
        for line in str(exc).split("\n"):  # one line per problem
            say(f"error: {line}")
        return EXIT_BAD_INPUT
    except OSError as exc:
        where = exc.filename or "output"
        say(f"error: {where}: {exc.strerror or exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        say("error: interrupted")
        return 130
    except Exception as exc:  # a bug, never bad input: still one line, and the traceback on request
        if os.environ.get("SCENE_IR_DEBUG"):
            raise
        first = (str(exc).splitlines() or [""])[0]
        say(
            f"error: internal error ({type(exc).__name__}: {first}); this is a bug in scene-ir, please report it "
            "with the input (SCENE_IR_DEBUG=1 shows the traceback)"
        )
        return EXIT_INTERNAL


def _console() -> NoReturn:
    sys.exit(main())


if __name__ == "__main__":
    _console()
