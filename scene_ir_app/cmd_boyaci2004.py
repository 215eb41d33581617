"""``scene-ir boyaci2004``: a test patch under a yellowish punctate and a bluish diffuse source, in stereo
(Boyaci, Doerschner & Maloney 2004)."""

from __future__ import annotations

import argparse

from .cli_args import number, positive_int, rig_text, write_scene

__all__ = ["cmd_boyaci2004", "add_boyaci2004"]


def cmd_boyaci2004(args: argparse.Namespace) -> int:
    from scene_ir.boyaci2004 import INTEROCULAR, SCREEN_DISTANCE, boyaci2004

    if args.mono:
        rig = {"interocular": None, "screen_distance": None}
    else:
        rig = {
            "interocular": INTEROCULAR if args.interocular is None else args.interocular,
            "screen_distance": SCREEN_DISTANCE if args.screen_distance is None else args.screen_distance,
        }
    scene = boyaci2004(orientation=args.orientation, width=args.width, height=args.height, spp=args.spp, **rig)
    out = write_scene(args.output, scene)
    print(
        f"wrote {out}: {len(scene.shapes)} shapes, {len(scene.lights)} light and a diffuse sky, "
        f"{scene.colour_model}, test patch at {args.orientation:g} deg, "
        f"{scene.camera.width}x{scene.camera.height}, {scene.render.spp} spp" + (rig_text(scene) or ", one camera")
    )
    return 0


def add_boyaci2004(sub) -> None:
    """The ``boyaci2004`` subcommand."""
    s = sub.add_parser(
        "boyaci2004",
        help="write the Boyaci, Doerschner & Maloney (2004) scene: a test patch under a yellowish punctate and a "
        "bluish diffuse source, in stereo",
    )
    s.add_argument("-o", "--output", required=True, help="scene file to write (.json)")
    s.add_argument(
        "--orientation",
        type=number,
        default=0.0,
        help="the test patch's turn about the vertical, degrees in (-90, 90) (the study: -60 to 60); positive "
        "turns it towards the punctate source",
    )
    s.add_argument("--width", type=positive_int, default=512)
    s.add_argument("--height", type=positive_int, default=512)
    s.add_argument("--spp", type=positive_int, default=1024, help="samples per pixel stored as the render hint")
    s.add_argument("--interocular", type=number, help="distance between the eyes, scene units (default 0.065)")
    s.add_argument(
        "--screen-distance",
        type=number,
        help="distance from the eyes to the zero-disparity plane, scene units (default 3: the patch)",
    )
    s.add_argument("--mono", action="store_true", help="one camera instead of the stereo pair")
    s.set_defaults(func=cmd_boyaci2004)
