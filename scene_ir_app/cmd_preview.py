"""``scene-ir preview``: the fast rasterized preview (the ``preview`` tier)."""

from __future__ import annotations

import argparse

from exporters.preview import PreviewOptions
from scene_ir.bundle import bundle_paths, eye_prefix, write_bundle
from scene_ir.outputs import atomic_outputs
from scene_ir.scenefile import load
from scene_ir.stats import PATCH_ROLES
from scene_ir.views import eye_label, views

from .cli_args import default_cache_dir, positive_int, print_approximations, region_table, resized
from .eyes import eye_record
from .tiers import tier

__all__ = ["cmd_preview", "add_preview"]


def cmd_preview(args: argparse.Namespace) -> int:
    scene = resized(load(args.scene), args)
    plan = [(eye, s, bundle_paths(eye_prefix(args.output, eye), error_bars=False)) for eye, s in views(scene)]
    cache = None if args.no_cache else (args.cache or default_cache_dir())
    preview = tier("preview")
    done = [
        (eye, s, paths, preview.render(s, PreviewOptions(cache_dir=cache, channels=args.channels)))
        for eye, s, paths in plan
    ]
    with atomic_outputs() as outs:
        for eye, s, paths, result in done:
            write_bundle(paths, result, s, args.scene, extra=eye_record(scene, eye), outs=outs)
    for eye, s, paths, result in done:
        m = result.meta
        how = "not cached" if m["bake_cache"] is None else f"cache {m['bake_cache']}"
        print(
            f"previewed {s.name}{eye_label(eye)} with pyrender ({m['opengl_platform']}): {m['width']}x{m['height']} "
            f"in {m['wall_s']:.2f} s (bake {m['bake_s']:.2f} s, {how}; {m['draw_calls']} draw {m['draw_s']:.2f} s; "
            f"shading {m['shade_s']:.2f} s)"
        )
        print("wrote " + " ".join(str(p) for p in paths.values()))
        print("\n".join(region_table(result.regions, PATCH_ROLES)))
    print_approximations(done[0][3].approximations)
    return 0


def add_preview(sub) -> None:
    """The ``preview`` subcommand."""
    s = sub.add_parser("preview", help="rasterize a fast preview with pyrender (headless EGL)")
    s.add_argument("scene")
    s.add_argument(
        "-o",
        "--output",
        required=True,
        help="output prefix: writes PREFIX.exr/.png/.ids.png/.json (a stereo pair: PREFIX.left.* and PREFIX.right.*)",
    )
    s.add_argument("--width", type=positive_int)
    s.add_argument("--height", type=positive_int)
    s.add_argument(
        "--cache", help="folder of light bakes by scene content (default $SCENE_IR_CACHE or ~/.cache/scene-ir)"
    )
    s.add_argument("--no-cache", action="store_true", help="bake every time, keep nothing")
    s.add_argument(
        "--channels",
        choices=("Y", "XYZ", "RGB", "LMS"),
        help="channels to draw: Y (luminance), XYZ (CIE 1931), RGB (linear Rec. 709), LMS (Stockman & Sharpe "
        "cones; spectral or grey scenes only); default Y for a grey scene, XYZ for a colour one",
    )
    s.set_defaults(func=cmd_preview)
