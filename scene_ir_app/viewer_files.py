"""What ``view`` and ``site`` share: the scene, its bakes, the viewer's files and a ``--ref`` bundle (not a command)."""

from __future__ import annotations

import argparse
from typing import Any

from scene_ir.bundle import eye_prefix, prefix_of, read_bundle
from scene_ir.ir import EYES, Scene
from scene_ir.scenefile import load

from .cli_args import (
    default_cache_dir,
    resized,
)


def viewer_files(args: argparse.Namespace) -> tuple[Scene, Any, Any, dict[str, Any], dict[str, Any]]:
    """Scene, light bake, reflected-lighting bake (or None), the viewer's files and the bakes' timing."""
    from scene_ir_app import view

    scene = resized(load(args.scene), args)
    view.check_supported(scene)  # before baking and before reading a reference
    ref = reference_of(args.ref, scene) if args.ref else None
    b, alt, meta = view.bakes(scene, None if args.no_cache else (args.cache or default_cache_dir()))
    return scene, b, alt, view.site_files(scene, b, ref, alt), meta


def reference_of(prefix: str, scene: Scene) -> Any:
    """``--ref PREFIX``: the bundle PREFIX.exr, or for a stereo rig each eye's, PREFIX.left.exr and PREFIX.right.exr."""
    if scene.camera.stereo is None:
        return read_bundle(f"{prefix_of(prefix)}.exr")
    return {eye: read_bundle(f"{eye_prefix(prefix, eye)}.exr") for eye in EYES}
