"""``scene-ir render``: the path-traced reference (the ``reference`` tier, or ``denoised`` with --denoise)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from exporters.mitsuba.options import ReferenceOptions
from scene_ir.bundle import bundle_paths, eye_prefix, response_files, response_paths, write_bundle
from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.outputs import atomic_outputs
from scene_ir.result import RenderResult
from scene_ir.scenefile import load
from scene_ir.stats import PATCH_ROLES
from scene_ir.views import eye_label, views

from .cli_args import apply_overrides, nonneg_int, number, positive_int, region_table, say
from .eyes import eye_record
from .tiers import tier

__all__ = ["cmd_render", "add_render"]


def cmd_render(args: argparse.Namespace) -> int:
    scene = apply_overrides(load(args.scene), args)
    if args.denoise and (args.target_se is not None or args.rfilter != "gaussian"):
        raise SceneError("--denoise", "renders a fixed --spp with its own (box) filter: drop --target-se/--rfilter")
    if args.comparison_response and args.denoise:
        raise SceneError("--comparison-response", "is unbiased, with error bars: drop --denoise")
    if args.comparison_response and args.guided:
        raise SceneError("--comparison-response", "renders with its own path tracer: drop --guided")
    # One view for a single camera (OUT.*), one per eye for a stereo pair (OUT.left.*, OUT.right.*).
    plan = [(eye, s, eye_prefix(args.output, eye)) for eye, s in views(scene)]
    paths = {eye: bundle_paths(prefix, error_bars=not args.denoise) for eye, _, prefix in plan}
    if args.comparison_response:
        from scene_ir.response import comparison_patch

        for _, s, prefix in plan:
            comparison_patch(s)  # one-line error now, before a long render
            response_paths(prefix)
    from exporters.mitsuba import choose_variant
    from exporters.mitsuba.channels import channel_plan

    quiet = (lambda m: None) if args.quiet else None
    # The one place the variant is chosen for this process (the library renders in whatever it is given),
    # of the kind the scene and its channels need (mono for grey, rgb, spectral).
    need = channel_plan(scene, "auto", args.channels).kind
    variant = choose_variant(args.variant, notice=quiet or say, kind=need)
    done = [(eye, s, *_render_view(s, prefix, args, variant, quiet)) for eye, s, prefix in plan]
    with atomic_outputs() as outs:  # both eyes' bundles appear together or not at all
        for eye, s, result, extra in done:
            write_bundle(
                paths[eye],
                result,
                s,
                args.scene,
                extra={**extra[0], **eye_record(scene, eye)},
                extra_files=extra[1],
                outs=outs,
            )
    for eye, s, result, extra in done:
        _print_render(s, eye, result, [*paths[eye].values(), *extra[1]])
    return 0


def _render_view(
    scene: Scene, prefix: Path, args: argparse.Namespace, variant: str, quiet: Any
) -> tuple[RenderResult, tuple[dict, dict]]:
    """Render one view (a single camera or one eye) as ``args`` say; (result, (sidecar keys, extra files))."""
    from exporters.mitsuba.options import GUIDE_ALPHA, GUIDED_INTEGRATOR, MAX_SPP, MitsubaOptions, TargetSE

    options = MitsubaOptions(variant=variant, threads=args.threads, rfilter=args.rfilter, channels=args.channels)
    if args.guided:
        options = options.overridden(integrator=GUIDED_INTEGRATOR, integrator_props=(("alpha", GUIDE_ALPHA),))
    target = None
    if args.target_se is not None:
        target = TargetSE(args.target_se, max_spp=args.max_spp or MAX_SPP, max_time_s=args.max_time)
    request = ReferenceOptions(
        batches=args.batches,
        mitsuba=options,
        target=target,
        comparison_response=args.comparison_response,
        progress=sys.stderr.isatty() and not args.quiet and not args.comparison_response,
        notice=quiet,
    )
    result = tier("denoised" if args.denoise else "reference").render(scene, request)
    return result, (({}, {}) if result.response is None else response_files(prefix, result.response))


def _print_render(scene: Scene, eye: str | None, result: RenderResult, written: list[Path]) -> None:
    """The summary of one view's render: settings, files, the patches' table."""
    m = result.meta
    print(
        f"rendered {scene.name}{eye_label(eye)} with mitsuba {m['variant']}: {m['width']}x{m['height']}, "
        f"{m['spp']} spp in {m['batches']} batches, {m['wall_s']:.1f} s"
        + (f" (denoised with OIDN in {m['denoise_s']:.2f} s: biased, no standard errors)" if m.get("denoised") else "")
    )
    if m.get("guide"):
        g = m["guide"]
        print(
            f"guided: guide trained in {g['train_s']:.1f} s on its own seeds ({g['passes']} passes of {g['paths']} "
            f"paths, {g['nz']}x{g['nphi']} bins per cell), alpha {m['integrator_props']['alpha']:g}"
        )
    print("wrote " + " ".join(str(p) for p in written))
    print("\n".join(region_table(result.regions, PATCH_ROLES)))
    if m.get("denoised"):
        print("the undenoised render's patches (unbiased, with standard errors; the sidecar's raw_regions):")
        print("\n".join(region_table(result.meta.raw_regions, PATCH_ROLES)))
    if m.get("target_se") is not None:
        print(f"target relative SE {m['target_se']:g} reached: {m['achieved_patch_rel_se']:.4g} after {m['spp']} spp")


def add_render(sub) -> None:
    """The ``render`` subcommand."""
    s = sub.add_parser("render", help="path-trace the reference with Mitsuba 3")
    s.add_argument("scene")
    s.add_argument(
        "-o",
        "--output",
        required=True,
        help="output prefix: writes PREFIX.exr/.png/.ids.png/.json (a stereo pair: PREFIX.left.* and PREFIX.right.*)",
    )
    s.add_argument("--spp", type=positive_int, help="samples per pixel (default: the scene's hint)")
    s.add_argument("--seed", type=nonneg_int, help="base seed (default: the scene's hint)")
    s.add_argument("--width", type=positive_int)
    s.add_argument("--height", type=positive_int)
    s.add_argument(
        "--variant",
        default="auto",
        help="auto (the kind the scene needs: llvm_ad_mono for grey, llvm_ad_rgb for RGB, llvm_ad_spectral for "
        "spectra; cuda_ad_* with a GPU; scalar_* without libLLVM >= 16), or a name such as llvm_ad_rgb",
    )
    s.add_argument(
        "--channels",
        choices=("Y", "XYZ", "LMS", "RGB"),
        help="channels to render: Y (luminance), XYZ (CIE 1931), LMS (Stockman & Sharpe cones), RGB (linear "
        "Rec. 709); default Y for a grey scene, XYZ for a colour one (the sidecar's regions carry each channel)",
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
        "no .se.exr. The image is for looking at: its patch values can be off by about 0.5%% at 64 spp (docs/bench). "
        "Report numbers from the sidecar's raw_regions: the undenoised render's region means with standard errors",
    )
    s.add_argument("--max-time", type=number, help="bound for --target-se, seconds")
    s.add_argument(
        "--guided",
        action="store_true",
        help="unbiased guided path tracing: train a directional guide on seeds of its own (4 passes, up to 2^20 "
        "paths each), then sample diffuse bounces from it with probability 0.7; the sidecar's 'guide' records it. "
        "Same image in expectation; see docs/bench/guided.md for when it is faster",
    )
    s.add_argument(
        "--comparison-response",
        action="store_true",
        help="also write PREFIX.response.exr/.response.batches.exr: the light split by reflections off the "
        "comparison patch, for `scene-ir comparison PREFIX --albedo A` (our Python/Dr.Jit path tracer)",
    )
    s.set_defaults(func=cmd_render)
