"""``scene-ir render``, ``preview`` and ``compare``: the reference, the preview and their comparison."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scene_ir.bundle import bundle_paths, prefix_of, read_bundle, write_bundle
from scene_ir.errors import SceneError
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.scenefile import load, scene_hash
from scene_ir.stats import PATCH_ROLES

from .cli_args import (
    apply_overrides,
    default_cache_dir,
    nonneg_int,
    number,
    positive_int,
    print_approximations,
    region_table,
    resized,
    say,
)
from .cmd_comparison import response_files, response_paths


def cmd_render(args: argparse.Namespace) -> int:
    scene = apply_overrides(load(args.scene), args)
    if args.denoise and (args.target_se is not None or args.rfilter != "gaussian"):
        raise SceneError("--denoise", "renders a fixed --spp with its own (box) filter: drop --target-se/--rfilter")
    if args.comparison_response and args.denoise:
        raise SceneError("--comparison-response", "is unbiased, with error bars: drop --denoise")
    paths = bundle_paths(args.output, error_bars=not args.denoise)
    if args.comparison_response:
        from scene_ir.response import comparison_patch

        comparison_patch(scene)  # one-line error now, before a long render
        response_paths(args.output)
    from exporters.mitsuba import MAX_SPP, MitsubaOptions, TargetSE, choose_variant, render_denoised, render_reference

    quiet = (lambda m: None) if args.quiet else None
    # The one place the variant is chosen for this process (the library renders in whatever it is given).
    variant = choose_variant(args.variant, notice=quiet or say)
    options = MitsubaOptions(variant=variant, threads=args.threads, rfilter=args.rfilter)
    progress = sys.stderr.isatty() and not args.quiet
    extra: tuple[dict, dict] = ({}, {})
    target = None
    if args.target_se is not None:
        target = TargetSE(args.target_se, max_spp=args.max_spp or MAX_SPP, max_time_s=args.max_time)
    if args.comparison_response:
        from exporters.mitsuba.response import render_response

        result, response = render_response(scene, batches=args.batches, options=options, target=target, notice=quiet)
        extra = response_files(args.output, response)
    elif args.denoise:
        result = render_denoised(scene, batches=args.batches, options=options, progress=progress, notice=quiet)
    else:
        result = render_reference(
            scene, batches=args.batches, options=options, target=target, progress=progress, notice=quiet
        )
    write_bundle(paths, result, scene, args.scene, extra=extra[0], extra_files=extra[1])
    m = result.meta
    print(
        f"rendered {scene.name} with mitsuba {m['variant']}: {m['width']}x{m['height']}, {m['spp']} spp "
        f"in {m['batches']} batches, {m['wall_s']:.1f} s"
        + (f" (denoised with OIDN in {m['denoise_s']:.2f} s: biased, no standard errors)" if m.get("denoised") else "")
    )
    print("wrote " + " ".join(str(p) for p in [*paths.values(), *extra[1]]))
    print("\n".join(region_table(result.regions, PATCH_ROLES)))
    if m.get("target_se") is not None:
        print(f"target relative SE {m['target_se']:g} reached: {m['achieved_patch_rel_se']:.4g} after {m['spp']} spp")
    return 0


def cmd_preview(args: argparse.Namespace) -> int:
    scene = resized(load(args.scene), args)
    paths = bundle_paths(args.output, error_bars=False)
    from exporters.preview import render_preview

    cache = None if args.no_cache else (args.cache or default_cache_dir())
    result = render_preview(scene, notice=None, cache_dir=cache)
    write_bundle(paths, result, scene, args.scene)
    m = result.meta
    how = "not cached" if m["bake_cache"] is None else f"cache {m['bake_cache']}"
    print(
        f"previewed {scene.name} with pyrender ({m['opengl_platform']}): {m['width']}x{m['height']} in "
        f"{m['wall_s']:.2f} s (bake {m['bake_s']:.2f} s, {how}; {m['draw_calls']} draw {m['draw_s']:.2f} s; "
        f"shading {m['shade_s']:.2f} s)"
    )
    print("wrote " + " ".join(str(p) for p in paths.values()))
    print("\n".join(region_table(result.regions, PATCH_ROLES)))
    print_approximations(result.approximations)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    scene = load(args.scene)
    prefix = prefix_of(args.output)
    jpath, ppath = Path(f"{prefix}.json"), Path(f"{prefix}.png")
    for p in (jpath, ppath):
        check_writable(p)
    from scene_ir.compare import cell_table, compare, region_table
    from scene_ir_app.compare_plot import plot_comparison

    ref, test = read_bundle(args.reference), read_bundle(args.test)
    result = compare(scene, ref, test, margin=args.margin)
    result["scene_file"] = str(args.scene)
    result["scene_content_sha256"] = scene_hash(scene, content_only=True)
    for img, key in ((ref, "ref"), (test, "test")):
        if img.meta and img.meta.get("scene_content_sha256") not in (None, result["scene_content_sha256"]):
            say(f"notice: {img.name} was rendered from another scene (sha256 differs)")
            result[key]["scene_mismatch"] = True
    with atomic_outputs() as outs:
        outs.write(jpath, lambda p: p.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8"))
        outs.write(ppath, lambda p: plot_comparison(p, ref.luminance, test.luminance, result, "reference", "test"))
    im = result["image_interior"]
    print(
        f"compared {args.test} against {args.reference}: relMSE {im['rel_mse']:.3e}, "
        f"mean |rel err| {im['mare']:.2%}, within 2%: {im['within_2pct']:.0%}, within 5%: {im['within_5pct']:.0%}"
    )
    print("\n".join(region_table(result) + cell_table(result)))
    print(f"wrote {jpath} {ppath}")
    return 0


def add_render(sub) -> None:
    """The ``render`` subcommand."""
    s = sub.add_parser("render", help="path-trace the reference with Mitsuba 3")
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.png/.ids.png/.json")
    s.add_argument("--spp", type=positive_int, help="samples per pixel (default: the scene's hint)")
    s.add_argument("--seed", type=nonneg_int, help="base seed (default: the scene's hint)")
    s.add_argument("--width", type=positive_int)
    s.add_argument("--height", type=positive_int)
    s.add_argument(
        "--variant",
        default="auto",
        help="auto (llvm_ad_mono, or scalar_rgb without libLLVM >= 16), scalar_rgb, llvm_ad_rgb, ...",
    )
    s.add_argument("--batches", type=positive_int, default=16, help="independent batches for error bars (default 16)")
    s.add_argument("--threads", type=positive_int, help="render threads (default: all cores)")
    s.add_argument("--rfilter", choices=("gaussian", "box"), default="gaussian", help="film reconstruction filter")
    s.add_argument("--quiet", action="store_true", help="no progress bar or notices")
    s.add_argument(
        "--target-se",
        type=number,
        help="render batches of spp/batches samples until every patch "
        "region's relative standard error is at or below this (e.g. 0.002)",
    )
    s.add_argument("--max-spp", type=positive_int, help="bound for --target-se (default 2^20)")
    s.add_argument(
        "--denoise",
        action="store_true",
        help="biased, fast: box-filtered render denoised with Intel Open Image Denoise (albedo + normal guides); "
        "no .se.exr",
    )
    s.add_argument("--max-time", type=number, help="bound for --target-se, seconds")
    s.add_argument(
        "--comparison-response",
        action="store_true",
        help="also write PREFIX.response.exr/.response.batches.exr: the light split by reflections off the "
        "comparison patch, for `scene-ir comparison PREFIX --albedo A` (our Python/Dr.Jit path tracer)",
    )
    s.set_defaults(func=cmd_render)


def add_preview(sub) -> None:
    """The ``preview`` subcommand."""
    s = sub.add_parser("preview", help="rasterize a fast preview with pyrender (headless EGL)")
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.png/.ids.png/.json")
    s.add_argument("--width", type=positive_int)
    s.add_argument("--height", type=positive_int)
    s.add_argument(
        "--cache", help="folder of light bakes by scene content (default $SCENE_IR_CACHE or ~/.cache/scene-ir)"
    )
    s.add_argument("--no-cache", action="store_true", help="bake every time, keep nothing")
    s.set_defaults(func=cmd_preview)


def add_compare(sub) -> None:
    """The ``compare`` subcommand."""
    s = sub.add_parser("compare", help="compare two luminance EXRs of one scene, per region")
    s.add_argument("reference", help="reference EXR (its .batches.exr/.se.exr/.json beside it are used)")
    s.add_argument("test", help="test EXR (preview, another render, a viewer's output)")
    s.add_argument("--scene", required=True, help="the scene file both images show")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.json and PREFIX.png")
    s.add_argument("--margin", type=nonneg_int, default=2, help="pixels dropped at region edges (default 2)")
    s.set_defaults(func=cmd_compare)
