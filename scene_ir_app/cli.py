"""The ``scene-ir`` command line.

Every failure caused by input (missing or broken files, invalid values,
unwritable outputs, bad options) prints one line ``error: <where>: <what>``
on stderr and exits with status 2, leaving no partial output. The CLI sits on
top of both ``scene_ir`` and ``exporters``; exporters are imported only by the
commands that need them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from scene_ir import __version__
from scene_ir.bundle import bundle_paths, prefix_of, read_bundle, write_bundle
from scene_ir.errors import SceneError
from scene_ir.ir import Scene, replace
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.scenefile import dumps, json_schema, load, scene_hash, to_data
from scene_ir.stats import PATCH_ROLES

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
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


_positive_int = _int_at_least(1)
_nonneg_int = _int_at_least(0)


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number (got {text!r})") from None


def _nonneg_float(text: str) -> float:
    x = _float(text)
    if not (x >= 0.0 and x < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0 (got {text!r})")
    return x


def _say(msg: str) -> None:
    print(msg, file=sys.stderr)


# --------------------------------------------------------------------------- commands


def cmd_snyder2005(args: argparse.Namespace) -> int:
    from scene_ir.snyder2005 import snyder2005

    scene = snyder2005(
        standard_depth=args.standard_depth,
        spheres=not args.no_spheres,
        seed=args.seed,
        width=args.width,
        height=args.height,
        spp=args.spp,
    )
    out = Path(args.output)
    with atomic_outputs() as outs:
        outs.write(out, lambda p: p.write_text(dumps(scene), encoding="utf-8"))
    print(
        f"wrote {out}: {len(scene.shapes)} shapes, {len(scene.lights)} lights, "
        f"{scene.camera.width}x{scene.camera.height}, {scene.render.spp} spp"
    )
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    scene = load(args.scene)
    print(
        f"ok: {args.scene}: scene '{scene.name}', {len(scene.shapes)} shapes, {len(scene.lights)} lights, "
        f"camera {scene.camera.width}x{scene.camera.height}, sha256 {scene_hash(scene)[:12]}"
    )
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    text = json.dumps(json_schema(), indent=1) + "\n"
    if args.output:
        with atomic_outputs() as outs:
            outs.write(Path(args.output), lambda p: p.write_text(text, encoding="utf-8"))
    else:
        sys.stdout.write(text)
    return 0


def _resized(scene: Scene, args: argparse.Namespace) -> Scene:
    if not (args.width or args.height):
        return scene
    cam = scene.camera
    return replace(scene, camera=replace(cam, width=args.width or cam.width, height=args.height or cam.height))


def _apply_overrides(scene: Scene, args: argparse.Namespace) -> Scene:
    scene = _resized(scene, args)
    hints = scene.render
    if args.spp or args.seed is not None:
        hints = replace(hints, spp=args.spp or hints.spp, seed=hints.seed if args.seed is None else args.seed)
    return replace(scene, render=hints)


def _region_table(regions: dict[str, dict[str, Any]], roles: Sequence[str]) -> list[str]:
    lines = []
    for name, r in regions.items():
        if r["role"] in roles and r["kind"] == "object":
            if r["mean"] is None:
                lines.append(f"  {name:<12} ({r['role']}): not visible")
                continue
            se = f" ± {r['se']:.5f}" if r["se"] is not None else ""
            lines.append(f"  {name:<12} ({r['role']}): L = {r['mean']:.5f}{se}  ({r['pixels']} px)")
    return lines


def cmd_render(args: argparse.Namespace) -> int:
    scene = _apply_overrides(load(args.scene), args)
    if args.denoise and (args.target_se is not None or args.rfilter != "gaussian"):
        raise SceneError("--denoise", "renders a fixed --spp with its own (box) filter: drop --target-se/--rfilter")
    paths = bundle_paths(args.output, error_bars=not args.denoise)
    from exporters.mitsuba import render_denoised, render_reference

    progress = sys.stderr.isatty() and not args.quiet
    options = dict(
        batches=args.batches,
        variant=args.variant,
        threads=args.threads,
        progress=progress,
        notice=None if not args.quiet else (lambda m: None),
    )
    if args.denoise:
        result = render_denoised(scene, **options)
    else:
        result = render_reference(
            scene,
            rfilter=args.rfilter,
            target_se=args.target_se,
            max_spp=args.max_spp,
            max_time_s=args.max_time,
            **options,
        )
    write_bundle(paths, result, scene, args.scene)
    m = result.meta
    print(
        f"rendered {scene.name} with mitsuba {m['variant']}: {m['width']}x{m['height']}, {m['spp']} spp "
        f"in {m['batches']} batches, {m['wall_s']:.1f} s"
        + (f" (denoised with OIDN in {m['denoise_s']:.2f} s: biased, no standard errors)" if m.get("denoised") else "")
    )
    print("wrote " + " ".join(str(p) for p in paths.values()))
    print("\n".join(_region_table(result.regions, PATCH_ROLES)))
    if m.get("target_se") is not None:
        print(f"target relative SE {m['target_se']:g} reached: {m['achieved_patch_rel_se']:.4g} after {m['spp']} spp")
    return 0


def cmd_preview(args: argparse.Namespace) -> int:
    scene = _resized(load(args.scene), args)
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
    print("\n".join(_region_table(result.regions, PATCH_ROLES)))
    _print_approximations(result.approximations)
    return 0


def _viewer_files(args: argparse.Namespace) -> tuple[Scene, Any, dict[str, Any], dict[str, Any]]:
    """Scene, light bake, the viewer's files and the bake's timing, for ``view`` and ``site``."""
    scene = _resized(load(args.scene), args)
    ref = read_bundle(f"{prefix_of(args.ref)}.exr") if args.ref else None
    from scene_ir.bake import bake, cached_bake
    from scene_ir_app import view

    t0 = time.perf_counter()
    if args.no_cache:
        b, hit = bake(scene), None
    else:
        b, hit = cached_bake(scene, args.cache or default_cache_dir())
    meta = {"bake_cache": None if hit is None else ("hit" if hit else "miss"), "bake_s": time.perf_counter() - t0}
    return scene, b, view.site_files(scene, b, ref), meta


def cmd_view(args: argparse.Namespace) -> int:
    from scene_ir_app import view

    paths = bundle_paths(args.snapshot, error_bars=False) if args.snapshot else None
    scene, b, files, meta = _viewer_files(args)
    server = view.serve(files, args.port)
    url = view.url_of(server)
    if paths is not None:
        return _snapshot(args, scene, b, server, url, paths, meta)
    print(url, flush=True)
    if not args.no_browser:
        import webbrowser

        webbrowser.open(url)
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    _say("viewer stopped")
    return 0


def _snapshot(args, scene, b, server, url, paths, meta) -> int:
    from scene_ir_app import view

    rep = view.snapshot_served(server, frames=args.frames)
    if rep["error"]:
        raise SceneError("viewer", rep["error"])
    result = view.snapshot_result(scene, b, rep, meta)
    write_bundle(paths, result, scene, args.scene)
    m = result.meta
    print(
        f"viewed {scene.name} in three.js r{m['three_revision']} (headless Chromium): {m['width']}x{m['height']}, "
        f"{m['frame_ms_median']:.1f} ms per frame at rest (median of {m['frames_timed']}; first "
        f"{m['first_frame_ms']:.0f} ms; {m['frame_ms_moving_median']:.1f} ms while the camera moves), "
        f"page ready in {m['load_ms']:.0f} ms, read back in {m['read_back']}"
    )
    for c in m["console"]:
        _say(f"notice: page console {c['type']}: {c['text']}")
    print("wrote " + " ".join(str(p) for p in paths.values()))
    print("\n".join(_region_table(result.regions, PATCH_ROLES)))
    _print_approximations(result.approximations)
    return 0


def cmd_site(args: argparse.Namespace) -> int:
    from scene_ir_app import view

    scene, b, files, _ = _viewer_files(args)
    view.write_site(files, args.output)
    print(
        f"wrote {args.output} ({len(files)} files); serve it with any static web server, "
        f"e.g. python3 -m http.server -b 127.0.0.1 -d {args.output}"
    )
    _print_approximations(view.approximations(scene, b))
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
            _say(f"notice: {img.name} was rendered from another scene (sha256 differs)")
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


def cmd_bench(args: argparse.Namespace) -> int:
    from scene_ir.snyder2005 import snyder2005

    size = args.size or (64 if args.quick else 256)
    if args.scene:
        scene = load(args.scene)
        cam = scene.camera
        scene = replace(scene, camera=replace(cam, width=size, height=max(1, round(size * cam.height / cam.width))))
    else:
        scene = snyder2005(width=size, height=size)
    ladder = None
    if args.ladder:
        try:
            ladder = [int(x) for x in args.ladder.split(",")]
        except ValueError:
            raise SceneError("--ladder", f"expected comma-separated whole numbers (got {args.ladder!r})") from None
        if not ladder or min(ladder) < 4:
            raise SceneError("--ladder", "every rung needs at least 4 spp (4 batches)")
    prefix = prefix_of(args.output)
    for ext in (".csv", ".json", ".png", ".md"):
        check_writable(Path(f"{prefix}{ext}"))
    from scene_ir_app.bench import CONFIGS, run_bench

    configs = None
    if args.configs:
        by_name = {c.name: c for c in CONFIGS}
        names = [n.strip() for n in args.configs.split(",") if n.strip()]
        unknown = [n for n in names if n not in by_name]
        if unknown or not names:
            raise SceneError(
                "--configs",
                f"unknown configuration {unknown[0] if unknown else '(none)'!r}; choose from {', '.join(by_name)}",
            )
        configs = [by_name[n] for n in names]
    t0 = time.perf_counter()
    res = run_bench(
        scene,
        prefix,
        quick=args.quick,
        ref_spp=args.ref_spp,
        ladder=ladder,
        configs=configs,
        progress=lambda m: _say(f"bench: {m} ({time.perf_counter() - t0:.0f} s)"),
    )
    from scene_ir_app.bench import markdown

    print(markdown(res).split("\n\n", 3)[-1])
    print(f"wrote {prefix}.csv {prefix}.json {prefix}.png {prefix}.md in {time.perf_counter() - t0:.0f} s")
    return 0


def default_cache_dir() -> Path:
    """Where light bakes are kept by content hash: $SCENE_IR_CACHE, else ~/.cache/scene-ir."""
    import os

    env = os.environ.get("SCENE_IR_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "scene-ir"


def cmd_study(args: argparse.Namespace) -> int:
    from scene_ir.display import load_display
    from scene_ir_app.study import load_design, print_progress, run_study

    design = load_design(args.design)
    display = load_display(args.display) if args.display else None
    out = Path(args.output)
    check_writable(out / "manifest.json")
    t0 = time.perf_counter()
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=None, unit="condition", desc=design.name, file=sys.stderr)

    def progress(row: dict[str, Any], done: int, total: int) -> None:
        if bar is None:
            print_progress(row, done, total)
        else:
            bar.total = total
            bar.update(1)

    try:
        result = run_study(
            design,
            out,
            scheduler=args.scheduler,
            retries=args.retries,
            force=args.force,
            cache=default_cache_dir(),
            display=display,
            progress=progress,
        )
    finally:
        if bar is not None:
            bar.close()
    counts = {s: sum(r["status"] == s for r in result.rows) for s in ("done", "skipped", "failed")}
    print(
        f"study {design.name}: {len(result.rows)} conditions on {result.scheduler} in {time.perf_counter() - t0:.1f} s "
        f"({counts['done']} rendered, {counts['skipped']} already done, {counts['failed']} failed)"
    )
    print(f"wrote {out / 'manifest.csv'} {out / 'manifest.json'} {out / 'summary.csv'} {out / 'summary.png'}")
    if result.failed:
        names = ", ".join(f"{r['id']} ({r['error']})" for r in result.failed)
        _say(f"error: study: {len(result.failed)} of {len(result.rows)} conditions failed: {names}")
        return 1
    return 0


def _print_approximations(approx: list[dict[str, str]]) -> None:
    if approx:
        print("approximations:")
        for a in approx:
            print(f"  - {a['item']}: {a['approximation']} ({a['error']})")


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
    _print_approximations(approx)
    return 0


# --------------------------------------------------------------------------- parser


def _viewer_arguments(s: argparse.ArgumentParser) -> None:
    s.add_argument("scene")
    s.add_argument("--ref", metavar="PREFIX", help="reference render for the read-out and the flip (same size)")
    s.add_argument("--width", type=_positive_int)
    s.add_argument("--height", type=_positive_int)
    s.add_argument("--cache", help="folder of light bakes (default $SCENE_IR_CACHE or ~/.cache/scene-ir)")
    s.add_argument("--no-cache", action="store_true", help="bake every time, keep nothing")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="scene-ir", description="Describe a stimulus scene once; render, preview and export it.")
    p.add_argument("--version", action="version", version=f"scene-ir {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("snyder2005", help="write the Snyder et al. (2005) room as a scene file")
    s.add_argument("-o", "--output", required=True, help="scene file to write (.json)")
    s.add_argument("--standard-depth", type=_float, default=-8.5, help="z of the standard patch (-10 < z < 0)")
    s.add_argument("--no-spheres", action="store_true", help="leave out the mirror-like spheres")
    s.add_argument("--seed", type=_nonneg_int, default=19, help="random seed of the room's draws (default 19)")
    s.add_argument("--width", type=_positive_int, default=512)
    s.add_argument("--height", type=_positive_int, default=512)
    s.add_argument("--spp", type=_positive_int, default=4096, help="samples per pixel stored as the render hint")
    s.set_defaults(func=cmd_snyder2005)

    s = sub.add_parser("validate", help="check a scene file")
    s.add_argument("scene")
    s.set_defaults(func=cmd_validate)

    s = sub.add_parser("schema", help="print (or write) the JSON Schema of scene files")
    s.add_argument("-o", "--output")
    s.set_defaults(func=cmd_schema)

    s = sub.add_parser("render", help="path-trace the reference with Mitsuba 3")
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.png/.ids.png/.json")
    s.add_argument("--spp", type=_positive_int, help="samples per pixel (default: the scene's hint)")
    s.add_argument("--seed", type=_nonneg_int, help="base seed (default: the scene's hint)")
    s.add_argument("--width", type=_positive_int)
    s.add_argument("--height", type=_positive_int)
    s.add_argument(
        "--variant",
        default="auto",
        help="auto (llvm_ad_mono, or scalar_rgb without libLLVM >= 16), scalar_rgb, llvm_ad_rgb, ...",
    )
    s.add_argument("--batches", type=_positive_int, default=16, help="independent batches for error bars (default 16)")
    s.add_argument("--threads", type=_positive_int, help="render threads (default: all cores)")
    s.add_argument("--rfilter", choices=("gaussian", "box"), default="gaussian", help="film reconstruction filter")
    s.add_argument("--quiet", action="store_true", help="no progress bar or notices")
    s.add_argument(
        "--target-se",
        type=_float,
        help="render batches of spp/batches samples until every patch "
        "region's relative standard error is at or below this (e.g. 0.002)",
    )
    s.add_argument("--max-spp", type=_positive_int, help="bound for --target-se (default 2^20)")
    s.add_argument(
        "--denoise",
        action="store_true",
        help="biased, fast: box-filtered render denoised with Intel Open Image Denoise (albedo + normal guides); "
        "no .se.exr",
    )
    s.add_argument("--max-time", type=_float, help="bound for --target-se, seconds")
    s.set_defaults(func=cmd_render)

    s = sub.add_parser("bench", help="speed against error: Mitsuba configurations and the preview")
    s.add_argument("--scene", help="scene file (default: the Snyder 2005 room)")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.csv/.json/.png/.md")
    s.add_argument("--quick", action="store_true", help="64x64, ladder 16/64/256, reference 4096 spp")
    s.add_argument("--size", type=_positive_int, help="image width = height (default 256; 64 with --quick)")
    s.add_argument("--ref-spp", type=_positive_int, help="spp of the cached converged reference")
    s.add_argument("--ladder", help="comma-separated spp ladder, e.g. 16,64,256,1024")
    s.add_argument("--configs", help="comma-separated configuration names (default: all; see docs/bench)")
    s.set_defaults(func=cmd_bench)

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

    s = sub.add_parser("preview", help="rasterize a fast preview with pyrender (headless EGL)")
    s.add_argument("scene")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.png/.ids.png/.json")
    s.add_argument("--width", type=_positive_int)
    s.add_argument("--height", type=_positive_int)
    s.add_argument(
        "--cache", help="folder of light bakes by scene content (default $SCENE_IR_CACHE or ~/.cache/scene-ir)"
    )
    s.add_argument("--no-cache", action="store_true", help="bake every time, keep nothing")
    s.set_defaults(func=cmd_preview)

    s = sub.add_parser("view", help="explore the scene in a web browser (three.js, served on 127.0.0.1)")
    _viewer_arguments(s)
    s.add_argument("--port", type=_nonneg_int, default=0, help="port on 127.0.0.1 (default 0: a free one)")
    s.add_argument("--no-browser", action="store_true", help="only print the URL")
    s.add_argument(
        "--snapshot",
        metavar="PREFIX",
        help="read the frame at the scene's camera back from headless Chromium, "
        "write it as a render bundle (PREFIX.exr, ...) and exit",
    )
    s.add_argument("--frames", type=_positive_int, default=20, help="frames to time for --snapshot")
    s.set_defaults(func=cmd_view)

    s = sub.add_parser("site", help="write the browser viewer as a static folder")
    _viewer_arguments(s)
    s.add_argument("-o", "--output", required=True, help="folder to write (index.html, scene.glb, three.js)")
    s.set_defaults(func=cmd_site)

    s = sub.add_parser("compare", help="compare two luminance EXRs of one scene, per region")
    s.add_argument("reference", help="reference EXR (its .batches.exr/.se.exr/.json beside it are used)")
    s.add_argument("test", help="test EXR (preview, another render, a viewer's output)")
    s.add_argument("--scene", required=True, help="the scene file both images show")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.json and PREFIX.png")
    s.add_argument("--margin", type=_nonneg_int, default=2, help="pixels dropped at region edges (default 2)")
    s.set_defaults(func=cmd_compare)

    s = sub.add_parser("study", help="render every condition of a design (TOML) with Dask, resumably")
    s.add_argument("design", help="design file (.toml): [study] [factors] [fixed] [outputs]")
    s.add_argument("-o", "--output", required=True, help="study folder (manifest, summary, conditions/<id>/)")
    s.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--resume", action="store_true", help="skip finished conditions (also the default)")
    s.add_argument("--force", action="store_true", help="render every condition again")
    s.add_argument("--retries", type=_nonneg_int, default=2, help="retries of a failing condition (default 2)")
    s.add_argument("--display", help="display file (.json): peak white, black, bit depth, gamma or LUT")
    s.set_defaults(func=cmd_study)

    from scene_ir_app.import_cmd import add_parser as add_import

    add_import(sub, _positive_int, _nonneg_float)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except SceneError as exc:
        _say(f"error: {exc}")
        return EXIT_BAD_INPUT
    except OSError as exc:
        where = exc.filename or "output"
        _say(f"error: {where}: {exc.strerror or exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _say("error: interrupted")
        return 130


def _console() -> NoReturn:
    sys.exit(main())


if __name__ == "__main__":
    _console()


__all__ = ["main", "build_parser", "to_data"]
