"""What the ``scene-ir`` commands share: the one-line-error parser, argument types, output helpers."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from scene_ir.errors import SceneError
from scene_ir.ir import Scene, replace

__all__ = [
    "EXIT_BAD_INPUT",
    "Parser",
    "apply_overrides",
    "default_cache_dir",
    "nonneg_float",
    "nonneg_int",
    "number",
    "positive_int",
    "print_approximations",
    "region_table",
    "resized",
    "say",
    "viewer_arguments",
]

EXIT_BAD_INPUT = 2
#: Exit status of an internal error (sysexits' EX_SOFTWARE): a bug in scene-ir, never bad input.
EXIT_INTERNAL = 70


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        raise SceneError(self.prog, message)


def _int_at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number (got {text!r})") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum} (got {n})")
        return n

    return parse


positive_int = _int_at_least(1)
nonneg_int = _int_at_least(0)


def number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number (got {text!r})") from None


def nonneg_float(text: str) -> float:
    x = number(text)
    if not (x >= 0.0 and x < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0 (got {text!r})")
    return x


def say(msg: str) -> None:
    print(msg, file=sys.stderr)


def resized(scene: Scene, args: argparse.Namespace) -> Scene:
    if not (args.width or args.height):
        return scene
    cam = scene.camera
    return replace(scene, camera=replace(cam, width=args.width or cam.width, height=args.height or cam.height))


def apply_overrides(scene: Scene, args: argparse.Namespace) -> Scene:
    scene = resized(scene, args)
    hints = scene.render
    if args.spp or args.seed is not None:
        hints = replace(hints, spp=args.spp or hints.spp, seed=hints.seed if args.seed is None else args.seed)
    return replace(scene, render=hints)


def region_table(regions: dict[str, dict[str, Any]], roles: Sequence[str]) -> list[str]:
    lines = []
    for name, r in regions.items():
        if r["role"] in roles and r["kind"] == "object":
            if r["mean"] is None:
                lines.append(f"  {name:<12} ({r['role']}): not visible")
                continue
            se = f" ± {r['se']:.5f}" if r["se"] is not None else ""
            lines.append(f"  {name:<12} ({r['role']}): L = {r['mean']:.5f}{se}{_xy(r)}  ({r['pixels']} px)")
    return lines


def _xy(region: Any) -> str:
    """``, (x, y) = (0.4321, 0.3987)`` for a region with a chromaticity (a colour render), else nothing."""
    xy = region.get("chromaticity") if hasattr(region, "get") else None
    if not xy or xy["x"][0] is None:
        return ""
    return f", (x, y) = ({xy['x'][0]:.4f}, {xy['y'][0]:.4f})"


def default_cache_dir() -> Path:
    """Where light bakes are kept by content hash: $SCENE_IR_CACHE, else ~/.cache/scene-ir."""
    env = os.environ.get("SCENE_IR_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "scene-ir"


def print_approximations(approx: list[dict[str, str]]) -> None:
    if approx:
        print("approximations:")
        for a in approx:
            print(f"  - {a['item']}: {a['approximation']} ({a['error']})")


def viewer_arguments(s: argparse.ArgumentParser) -> None:
    s.add_argument("scene")
    s.add_argument("--ref", metavar="PREFIX", help="reference render for the read-out and the flip (same size)")
    s.add_argument("--width", type=positive_int)
    s.add_argument("--height", type=positive_int)
    s.add_argument("--cache", help="folder of light bakes (default $SCENE_IR_CACHE or ~/.cache/scene-ir)")
    s.add_argument("--no-cache", action="store_true", help="bake every time, keep nothing")


def write_scene(path: str | Path, scene: Any) -> Path:
    """Write a builder's scene file atomically (all or nothing); returns its path."""
    from scene_ir.outputs import atomic_outputs
    from scene_ir.scenefile import dumps

    out = Path(path)
    with atomic_outputs() as outs:
        outs.write(out, lambda p: p.write_text(dumps(scene), encoding="utf-8"))
    return out


def rig_text(scene: Any) -> str:
    """``''``, or ``', stereo pair: interocular E, screen distance Z'`` for a scene with a stereo rig."""
    rig = scene.camera.stereo
    return (
        ""
        if rig is None
        else f", stereo pair: interocular {rig.interocular:g}, screen distance {rig.screen_distance:g}"
    )
