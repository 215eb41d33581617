"""``scene-ir snyder2005``: build the Snyder et al. (2005) room as a scene file."""

from __future__ import annotations

import argparse

from .cli_args import (
    nonneg_int,
    number,
    positive_int,
    rig_text,
    write_scene,
)


def cmd_snyder2005(args: argparse.Namespace) -> int:
    from scene_ir.snyder2005 import snyder2005

    scene = snyder2005(
        standard_depth=args.standard_depth,
        spheres=not args.no_spheres,
        seed=args.seed,
        width=args.width,
        height=args.height,
        spp=args.spp,
        conflict=args.conflict,
        conflict_ambient=args.conflict_ambient,
        interocular=args.interocular,
        screen_distance=args.screen_distance,
    )
    out = write_scene(args.output, scene)
    alt = scene.reflected_lighting
    print(
        f"wrote {out}: {len(scene.shapes)} shapes, {len(scene.lights)} lights, "
        f"{scene.camera.width}x{scene.camera.height}, {scene.render.spp} spp"
        + rig_text(scene)
        + ("" if alt is None else f"; {alt.label}: {len(alt.objects)} spheres reflect {len(alt.lights)} other lamps")
    )
    return 0


def add_snyder2005(sub) -> None:
    """The ``snyder2005`` subcommand."""
    s = sub.add_parser("snyder2005", help="write the Snyder et al. (2005) room as a scene file")
    s.add_argument("-o", "--output", required=True, help="scene file to write (.json)")
    s.add_argument("--standard-depth", type=number, default=-8.5, help="z of the standard patch (-10 < z < 0)")
    s.add_argument("--no-spheres", action="store_true", help="leave out the mirror-like spheres")
    s.add_argument(
        "--conflict",
        action="store_true",
        help="Experiment 3: the spheres reflect the room lit with its illumination profile reversed in depth (the "
        "lamps mirrored about the partition plane into the front room); the walls keep their own light",
    )
    s.add_argument(
        "--conflict-ambient",
        type=number,
        help="ambient radiance the spheres reflect with --conflict (default: the room's)",
    )
    s.add_argument("--seed", type=nonneg_int, default=19, help="random seed of the room's draws (default 19)")
    s.add_argument("--width", type=positive_int, default=512)
    s.add_argument("--height", type=positive_int, default=512)
    s.add_argument("--spp", type=positive_int, default=4096, help="samples per pixel stored as the render hint")
    s.add_argument(
        "--interocular",
        type=number,
        help="stereo pair: distance between the eyes, scene units (with --screen-distance)",
    )
    s.add_argument(
        "--screen-distance",
        type=number,
        help="stereo pair: distance from the eyes to the zero-disparity plane, scene units (with --interocular)",
    )
    s.set_defaults(func=cmd_snyder2005)
