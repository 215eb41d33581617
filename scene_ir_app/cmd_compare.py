"""``scene-ir compare``: two renders of one scene compared per region."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from scene_ir.bundle import prefix_of, read_bundle
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.scenefile import load, scene_hash
from scene_ir.views import eye_label

from .cli_args import nonneg_int, say
from .eyes import EYE_CHOICES, compare_view

__all__ = ["cmd_compare", "add_compare"]


def cmd_compare(args: argparse.Namespace) -> int:
    pair = load(args.scene)
    prefix = prefix_of(args.output)
    jpath, ppath = Path(f"{prefix}.json"), Path(f"{prefix}.png")
    for p in (jpath, ppath):
        check_writable(p)
    from scene_ir.compare import cell_table, compare, region_table
    from scene_ir_app.compare_plot import plot_comparison

    ref, test = read_bundle(args.reference), read_bundle(args.test)
    # A stereo pair is compared per eye: the eye the sidecars (or --eye) name, with that eye's id maps.
    eye, scene = compare_view(pair, {str(args.reference): ref.meta, str(args.test): test.meta}, args.eye)
    result = compare(scene, ref, test, margin=args.margin)
    result["scene_file"] = str(args.scene)
    result["scene_content_sha256"] = scene_hash(scene, content_only=True)
    if eye is not None:
        result["eye"] = eye
    for img, key in ((ref, "ref"), (test, "test")):
        if img.meta and img.meta.get("scene_content_sha256") not in (None, result["scene_content_sha256"]):
            say(f"notice: {img.name} was rendered from another scene (sha256 differs)")
            result[key]["scene_mismatch"] = True
    with atomic_outputs() as outs:
        outs.write(jpath, lambda p: p.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8"))
        outs.write(ppath, lambda p: plot_comparison(p, ref.luminance, test.luminance, result, "reference", "test"))
    im = result["image_interior"]
    print(
        f"compared {args.test} against {args.reference}{eye_label(eye)}: relMSE {im['rel_mse']:.3e}, "
        f"mean |rel err| {im['mare']:.2%}, within 2%: {im['within_2pct']:.0%}, within 5%: {im['within_5pct']:.0%}"
    )
    colour = result.get("colour")
    if colour is not None:
        print(
            f"  channels compared: {', '.join(colour['compared'])}"
            + (f" ({colour['note']})" if "note" in colour else "")
        )
        if "lab_white" in colour:
            w = colour["lab_white"]
            print(f"  ΔE00 against the white: D65 at Y {w['Y']:.5g} ({w['from']})")
    print("\n".join(region_table(result) + cell_table(result)))
    print(f"wrote {jpath} {ppath}")
    return 0


def add_compare(sub) -> None:
    """The ``compare`` subcommand."""
    s = sub.add_parser("compare", help="compare two luminance EXRs of one scene, per region")
    s.add_argument("reference", help="reference EXR (its .batches.exr/.se.exr/.json beside it are used)")
    s.add_argument("test", help="test EXR (preview, another render, a viewer's output)")
    s.add_argument("--scene", required=True, help="the scene file both images show")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.json and PREFIX.png")
    s.add_argument("--margin", type=nonneg_int, default=2, help="pixels dropped at region edges (default 2)")
    s.add_argument(
        "--eye",
        choices=EYE_CHOICES,
        help="stereo pair: the eye both images show (default: the one their sidecars name)",
    )
    s.set_defaults(func=cmd_compare)
