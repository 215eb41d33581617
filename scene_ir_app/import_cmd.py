"""``scene-ir import``: a glTF or USD file that another tool wrote → a scene file, with the import report.

It prints one line per source node or prim (what it became, or why it was refused), then the
approximations, and writes the same report as JSON beside the scene (``<scene>.import.json``). Any
refusal is one ``error:`` line with exit status 2, and nothing is written.
"""

from __future__ import annotations

import argparse
import json
import math
from fractions import Fraction
from pathlib import Path

from scene_ir.errors import SceneError
from scene_ir.ir import ROLES, Camera
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.scenefile import dumps, load

__all__ = ["add_parser", "cmd_import", "options_of"]


def _vec3(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        v = tuple(float(p) for p in parts)
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (got {text!r})")
    return v  # type: ignore[return-value]


def _scale(text: str) -> float:
    try:
        k = float(Fraction(text))
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"expected a number or a fraction like 1/683 (got {text!r})") from None
    if not k > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 (got {text!r})")
    return k


def _role(text: str) -> tuple[str, str]:
    name, _, role = text.partition("=")
    if not name or role not in ROLES:
        raise argparse.ArgumentTypeError(f"expected NAME=ROLE with ROLE one of {', '.join(ROLES)} (got {text!r})")
    return name, role


def add_parser(sub, positive_int, nonneg_float) -> None:
    """The ``import`` subcommand and its options."""
    s = sub.add_parser("import", help="read a glTF or USD file another tool wrote into a scene file (with a report)")
    s.add_argument("input", help=".glb .gltf .usda .usdc .usdz")
    s.add_argument("-o", "--output", required=True, help="scene file to write (.json); the report goes beside it")
    s.add_argument("--environment", type=nonneg_float, metavar="L", help="uniform environment radiance (glTF has none)")
    s.add_argument("--camera-from", metavar="SCENE", help="take the camera from this scene file")
    s.add_argument("--look-from", type=_vec3, metavar="X,Y,Z", help="camera position (with --look-at and --fov)")
    s.add_argument("--look-at", type=_vec3, metavar="X,Y,Z")
    s.add_argument("--up", type=_vec3, default=(0.0, 1.0, 0.0), metavar="X,Y,Z")
    s.add_argument("--fov", type=nonneg_float, metavar="DEG", help="horizontal field of view, degrees")
    s.add_argument("--width", type=positive_int, help="image width, pixels")
    s.add_argument("--height", type=positive_int, help="image height, pixels")
    s.add_argument("--strict", action="store_true", help="refuse any approximation")
    s.add_argument(
        "--approximate",
        action="store_true",
        help="map metals and intermediate roughness to the nearest scene-ir material (recorded)",
    )
    s.add_argument(
        "--role",
        type=_role,
        action="append",
        default=[],
        metavar="NAME=ROLE",
        help="give an object a role (wall, standard_patch, comparison_patch, sphere, light); repeatable",
    )
    s.add_argument(
        "--light-scale",
        type=_scale,
        default=1.0,
        metavar="K",
        help="multiply every light of the file by K (e.g. 1/683: Blender's glTF candela to watts/sr)",
    )
    s.add_argument("--report", metavar="PATH", help="where to write the JSON report (default <output>.import.json)")
    s.set_defaults(func=cmd_import)


def _camera(args: argparse.Namespace) -> Camera | None:
    look = (args.look_from, args.look_at, args.fov)
    if args.camera_from and any(x is not None for x in look):
        raise SceneError("--camera-from", "give either --camera-from or --look-from/--look-at/--fov, not both")
    if args.camera_from:
        cam = load(args.camera_from).camera
        size = {k: v for k, v in (("width", args.width), ("height", args.height)) if v}
        return cam.model_copy(update=size) if size else cam
    if all(x is None for x in look):
        return None
    if any(x is None for x in look):
        raise SceneError("--look-from", "give --look-from, --look-at and --fov together")
    return Camera(
        origin=args.look_from,
        target=args.look_at,
        up=args.up,
        fov_deg=args.fov,
        fov_axis="x",
        width=args.width or 512,
        height=args.height or args.width or 512,
    )


def options_of(args: argparse.Namespace):
    """The :class:`scene_ir.recognize.ImportOptions` the command line asks for."""
    from scene_ir.recognize import ImportOptions

    if args.strict and args.approximate:
        raise SceneError("--strict", "--strict refuses approximations and --approximate makes them: give one")
    return ImportOptions(
        environment=args.environment,
        camera=_camera(args),
        width=args.width,
        height=args.height,
        strict=args.strict,
        approximate=args.approximate,
        roles=tuple(args.role),
        light_scale=args.light_scale,
    )


def cmd_import(args: argparse.Namespace) -> int:
    import exporters

    out = Path(args.output)
    report_path = Path(args.report) if args.report else out.with_name(out.stem + ".import.json")
    check_writable(out)
    check_writable(report_path)
    scene, report = exporters.import_scene(args.input, options_of(args), report=True)
    with atomic_outputs() as outs:
        outs.write(out, lambda p: p.write_text(dumps(scene), encoding="utf-8"))
        data = json.dumps(report.to_json(), indent=1) + "\n"
        outs.write(report_path, lambda p: p.write_text(data, encoding="utf-8"))
    for line in report.text_lines():
        print(line)
    print(
        f"wrote {out}: scene '{scene.name}', {len(scene.shapes)} shapes, {len(scene.lights)} lights "
        f"(from {args.input}); report {report_path}"
    )
    return 0
