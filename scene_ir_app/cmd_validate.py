"""``scene-ir validate``: check a scene file (every problem, one line each)."""

from __future__ import annotations

import argparse

from scene_ir.scenefile import load, scene_hash


def cmd_validate(args: argparse.Namespace) -> int:
    scene = load(args.scene)
    print(
        f"ok: {args.scene}: scene '{scene.name}', {len(scene.shapes)} shapes, {len(scene.lights)} lights, "
        f"camera {scene.camera.width}x{scene.camera.height}, sha256 {scene_hash(scene)[:12]}"
    )
    return 0


def add_validate(sub) -> None:
    """The ``validate`` subcommand."""
    s = sub.add_parser("validate", help="check a scene file")
    s.add_argument("scene")
    s.set_defaults(func=cmd_validate)
