"""``scene-ir view`` and ``site``: the three.js viewer, served or written as a static folder."""

from __future__ import annotations

import argparse
import time
from typing import Any

from scene_ir.bundle import bundle_paths, prefix_of, read_bundle, write_bundle
from scene_ir.errors import SceneError
from scene_ir.ir import Scene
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


def _viewer_files(args: argparse.Namespace) -> tuple[Scene, Any, dict[str, Any], dict[str, Any]]:
    """Scene, light bake, the viewer's files and the bake's timing, for ``view`` and ``site``."""
    scene = resized(load(args.scene), args)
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
        return _snapshot(args, scene, b, server, paths, meta)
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


def _snapshot(args: argparse.Namespace, scene: Scene, b: Any, server: Any, paths: dict, meta: dict) -> int:
    """Read the served page's frame back from headless Chromium and write it as a render bundle."""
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
        say(f"notice: page console {c['type']}: {c['text']}")
    print("wrote " + " ".join(str(p) for p in paths.values()))
    print("\n".join(region_table(result.regions, PATCH_ROLES)))
    print_approximations(result.approximations)
    return 0


def cmd_site(args: argparse.Namespace) -> int:
    from scene_ir_app import view

    scene, b, files, _ = _viewer_files(args)
    view.write_site(files, args.output)
    print(
        f"wrote {args.output} ({len(files)} files); serve it with any static web server, "
        f"e.g. python3 -m http.server -b 127.0.0.1 -d {args.output}"
    )
    print_approximations(view.approximations(scene, b))
    return 0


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
        "write it as a render bundle (PREFIX.exr, ...) and exit",
    )
    s.add_argument("--frames", type=positive_int, default=20, help="frames to time for --snapshot")
    s.set_defaults(func=cmd_view)


def add_site(sub) -> None:
    """The ``site`` subcommand."""
    s = sub.add_parser("site", help="write the browser viewer as a static folder")
    viewer_arguments(s)
    s.add_argument("-o", "--output", required=True, help="folder to write (index.html, scene.glb, three.js)")
    s.set_defaults(func=cmd_site)
