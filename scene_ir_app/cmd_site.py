"""``scene-ir site``: write the three.js viewer as a static folder."""

from __future__ import annotations

import argparse

from .cli_args import (
    print_approximations,
    viewer_arguments,
)
from .viewer_files import viewer_files


def cmd_site(args: argparse.Namespace) -> int:
    from scene_ir_app import view

    scene, b, alt, files, _ = viewer_files(args)
    view.write_site(files, args.output)
    print(
        f"wrote {args.output} ({len(files)} files); serve it with any static web server, "
        f"e.g. python3 -m http.server -b 127.0.0.1 -d {args.output}"
    )
    print_approximations(view.approximations(scene, b, alt))
    return 0


def add_site(sub) -> None:
    """The ``site`` subcommand."""
    s = sub.add_parser("site", help="write the browser viewer as a static folder")
    viewer_arguments(s)
    s.add_argument("-o", "--output", required=True, help="folder to write (index.html, scene.glb, three.js)")
    s.set_defaults(func=cmd_site)
