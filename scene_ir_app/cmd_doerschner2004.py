"""``scene-ir doerschner2004``: a grey test patch beside an orange cube (Doerschner, Boyaci & Maloney 2004)."""

from __future__ import annotations

import argparse

from .cli_args import number, positive_int, rig_text, write_scene

__all__ = ["cmd_doerschner2004", "add_doerschner2004"]


def cmd_doerschner2004(args: argparse.Namespace) -> int:
    from scene_ir.doerschner2004 import doerschner2004

    scene = doerschner2004(
        orientation=args.orientation,
        cube_colour=args.cube_colour,
        width=args.width,
        height=args.height,
        spp=args.spp,
        interocular=args.interocular,
        screen_distance=args.screen_distance,
    )
    out = write_scene(args.output, scene)
    print(
        f"wrote {out}: {len(scene.shapes)} shapes, {len(scene.lights)} light, {scene.colour_model}, "
        f"test patch at {args.orientation:g} deg beside a {args.cube_colour!r} cube, "
        f"{scene.camera.width}x{scene.camera.height}, {scene.render.spp} spp" + rig_text(scene)
    )
    return 0


def add_doerschner2004(sub) -> None:
    """The ``doerschner2004`` subcommand."""
    s = sub.add_parser(
        "doerschner2004",
        help="write the Doerschner, Boyaci & Maloney (2004) scene: a grey test patch beside an orange cube",
    )
    s.add_argument("-o", "--output", required=True, help="scene file to write (.json)")
    s.add_argument(
        "--orientation",
        type=number,
        default=0.0,
        help="the test patch's turn about the vertical, degrees in (-90, 90); positive turns it towards the cube",
    )
    s.add_argument(
        "--cube-colour",
        default="orange",
        help="the cube's ColorChecker patch (colour-science's 'BabelColor Average'; default 'orange', "
        "e.g. 'neutral 6.5 (.44 D)' for a neutral control)",
    )
    s.add_argument("--width", type=positive_int, default=512)
    s.add_argument("--height", type=positive_int, default=512)
    s.add_argument("--spp", type=positive_int, default=1024, help="samples per pixel stored as the render hint")
    s.add_argument("--interocular", type=number, help="stereo pair: distance between the eyes (with --screen-distance)")
    s.add_argument(
        "--screen-distance",
        type=number,
        help="stereo pair: distance from the eyes to the zero-disparity plane, scene units (3.5: the patch)",
    )
    s.set_defaults(func=cmd_doerschner2004)
