"""``scene-ir export``: write a scene to Mitsuba XML, glTF, USD, or its light bake as glTF."""

from __future__ import annotations

import argparse
from pathlib import Path

from scene_ir.errors import SceneError
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.scenefile import dumps, load

from .cli_args import (
    default_cache_dir,
    print_approximations,
)


def cmd_export(args: argparse.Namespace) -> int:
    scene = load(args.scene)
    out = Path(args.output)
    check_writable(out)
    if out.suffix.lower() == ".json":
        with atomic_outputs() as outs:
            outs.write(out, lambda p: p.write_text(dumps(scene), encoding="utf-8"))
        approx: list[dict[str, str]] = []
    elif args.baked:
        if out.suffix.lower() not in (".glb", ".gltf"):
            raise SceneError(
                "--baked", f"the light bake is exported as .glb or .gltf (got {out.suffix or 'no extension'})"
            )
        from exporters.gltf import write_baked
        from scene_ir.bake import cached_bake

        approx = write_baked(scene, out, cached_bake(scene, default_cache_dir())[0])
    else:
        import exporters

        if out.suffix.lower() == ".xml" and args.variant != "auto":
            from exporters.mitsuba import choose_variant

            choose_variant(args.variant)
        approx = exporters.export(scene, out)
    print(f"wrote {out}")
    print_approximations(approx)
    return 0


def add_export(sub) -> None:
    """The ``export`` subcommand."""
    s = sub.add_parser(
        "export",
        help="write the scene in another format, chosen by the extension "
        "(.xml .glb .gltf .usda .usdc .usdz .json); prints the approximations made",
    )
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--variant", default="auto", help="Mitsuba variant used to write .xml")
    s.add_argument(
        "--baked",
        action="store_true",
        help="(.glb/.gltf) write the light bake instead: linear vertex radiance, unlit, for any glTF viewer",
    )
    s.set_defaults(func=cmd_export)
