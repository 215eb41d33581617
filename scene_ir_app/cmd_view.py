"""``scene-ir view``: serve the three.js viewer, or read its frame back (``--snapshot``)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from scene_ir.bundle import bundle_paths, eye_prefix, write_bundle
from scene_ir.ir import EYES, Scene
from scene_ir.scenefile import load
from scene_ir.stats import PATCH_ROLES

from .cli_args import (
    default_cache_dir,
    nonneg_int,
    positive_int,
    print_approximations,
    region_table,
    resized,
    say,
    viewer_arguments,
)
from .tiers import ViewerOptions, tier
from .viewer_files import reference_of, viewer_files


def cmd_view(args: argparse.Namespace) -> int:
    from scene_ir_app import view

    if args.snapshot:
        return _snapshot(args)
    scene, b, alt, files, meta = viewer_files(args)
    server = view.serve(files, args.port)
    url = view.url_of(server)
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
    say("viewer stopped")
    return 0


def _snapshot(args: argparse.Namespace) -> int:
    """``view --snapshot``: the ``viewer`` tier's frames, written as render bundles.

    A single camera gives one bundle at PREFIX; a stereo rig one per eye (PREFIX.left.*, PREFIX.right.*),
    written in one all-or-nothing step.
    """
    first = bundle_paths(args.snapshot, error_bars=False)
    scene = resized(load(args.scene), args)
    stereo = scene.camera.stereo is not None
    paths = {eye: bundle_paths(eye_prefix(args.snapshot, eye), error_bars=False) for eye in EYES} if stereo else None
    options = ViewerOptions(
        frames=args.frames,
        cache_dir=None if args.no_cache else (args.cache or default_cache_dir()),
        reference=reference_of(args.ref, scene) if args.ref else None,
        port=args.port,
        channels=args.channels,
    )
    results = tier("viewer").render_views(scene, options)
    _write_bundles(paths or {None: first}, results, scene, args.scene)
    _print_snapshot(scene, results, paths or {None: first})
    return 0


def _print_snapshot(scene: Scene, results: dict, paths: dict) -> None:
    """The summary of a snapshot: the page's timings, console messages, files and the patches' tables."""
    m = next(iter(results.values())).meta
    mode = "" if scene.camera.stereo is None else f" in {m['frames_timed_mode']} mode"
    print(
        f"viewed {scene.name} in three.js r{m['three_revision']} (headless Chromium): {m['width']}x{m['height']}, "
        f"{m['frame_ms_median']:.1f} ms per frame at rest{mode} (median of {m['frames_timed']}; first "
        f"{m['first_frame_ms']:.0f} ms; {m['frame_ms_moving_median']:.1f} ms while the camera moves), "
        f"page ready in {m['load_ms']:.0f} ms, read back in {m['read_back']}"
    )
    for c in m["console"]:
        say(f"notice: page console {c['type']}: {c['text']}")
    print("wrote " + " ".join(str(p) for ps in paths.values() for p in ps.values()))
    for eye, result in results.items():
        if eye is not None:
            print(f"{eye} eye:")
        print("\n".join(region_table(result.regions, PATCH_ROLES)))
    print_approximations(next(iter(results.values())).approximations)


def _write_bundles(paths: dict, results: dict, scene: Scene, scene_file: str) -> None:
    """Write every view's bundle in one all-or-nothing step: the first through ``write_bundle``, the others
    as its extra files (a failure leaves none of them)."""
    from scene_ir.bundle import sidecar
    from scene_ir.images import write_exr, write_ids_png, write_png

    if any(r.colour is not None for r in results.values()):  # colour channels: every eye through write_bundle
        from scene_ir.outputs import atomic_outputs

        with atomic_outputs() as outs:
            for key, r in results.items():
                write_bundle(paths[key], r, scene, scene_file, outs=outs)
        return
    (first, *others) = results
    extra: dict = {}
    for key in others:
        ps, r = paths[key], results[key]
        text = json.dumps(sidecar(r, scene, ps, scene_file), indent=1) + "\n"
        extra[ps["exr"]] = lambda p, r=r: write_exr(p, r.luminance)
        extra[ps["png"]] = lambda p, r=r: write_png(p, r.luminance)
        extra[ps["ids"]] = lambda p, r=r: write_ids_png(p, r.ids)
        extra[ps["json"]] = lambda p, t=text: p.write_text(t, encoding="utf-8")
    write_bundle(paths[first], results[first], scene, scene_file, extra_files=extra or None)


def add_view(sub) -> None:
    """The ``view`` subcommand."""
    s = sub.add_parser("view", help="explore the scene in a web browser (three.js, served on 127.0.0.1)")
    viewer_arguments(s)
    s.add_argument("--port", type=nonneg_int, default=0, help="port on 127.0.0.1 (default 0: a free one)")
    s.add_argument("--no-browser", action="store_true", help="only print the URL")
    s.add_argument(
        "--snapshot",
        metavar="PREFIX",
        help="read the frame at the scene's camera back from headless Chromium, "
        "write it as a render bundle (PREFIX.exr, ...; for a stereo rig PREFIX.left.* and PREFIX.right.*) and exit",
    )
    s.add_argument("--frames", type=positive_int, default=20, help="frames to time for --snapshot")
    s.add_argument(
        "--channels",
        choices=("Y", "XYZ", "RGB", "LMS"),
        help="channels --snapshot writes: Y (luminance), XYZ (CIE 1931) or RGB (linear Rec. 709); default Y for a "
        "grey scene, XYZ for a colour one (the page draws linear Rec. 709 R, G, B: LMS is refused in one line)",
    )
    s.set_defaults(func=cmd_view)
