"""The three.js viewer: its files, a loopback-only server, a static site, and a float snapshot.

The viewer is one static page (``scene_ir_app/viewer/``) that loads the
scene's light bake as a glTF (:func:`exporters.gltf.to_gltf_baked`) and draws
it with three.js, which is served from the project's own npm install
(``tools/node/node_modules/three``, pinned in ``tools/node/package-lock.json``).

* :func:`site_files` is the pure step: scene (+ reference) -> {URL path: bytes or file}.
* :func:`write_site` writes them as a folder that any static web server can serve.
* :func:`serve` serves exactly those paths on 127.0.0.1; every other request is a 404
  that reads nothing from disk (no path is ever mapped onto the file system).
* :func:`snapshot` drives headless Chromium (``playwright-core``) to read the frame at the
  scene's camera back in float (each eye's, for a stereo rig), with the page's console messages and
  frame times.

A scene with ``reflected_lighting`` gets a second baked room, the bake of
:func:`scene_ir.views.reflected_scene` (:func:`bakes`): the named objects are drawn from it, and their
cube maps are rendered over it alone. A camera with a stereo rig gets each eye's off-axis view and the
page's stereo modes (:data:`MODES`).
"""

from __future__ import annotations

import base64
import errno
import json
import os
import shutil
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import EYES, Scene, replace
from scene_ir.records import Approximation, JsonRecord
from scene_ir.result import RenderResult

__all__ = [
    "NODE_TOOLS",
    "THREE_FILES",
    "site_files",
    "write_site",
    "serve",
    "snapshot",
    "snapshot_served",
    "chromium_path",
    "approximations",
    "snapshot_result",
    "SnapshotMeta",
    "MODES",
    "bakes",
    "main_room",
    "view_names",
]

HERE = Path(__file__).parent / "viewer"
#: The project's pinned Node tools (three, playwright-core, gltf-validator); override with SCENE_IR_NODE_TOOLS.
NODE_TOOLS = Path(os.environ.get("SCENE_IR_NODE_TOOLS", Path(__file__).resolve().parents[1] / "tools" / "node"))
#: The parts of the three package the page imports (GLTFLoader pulls in the two utils).
THREE_FILES = (
    "LICENSE",
    "build/three.module.js",
    "build/three.core.js",
    "examples/jsm/loaders/GLTFLoader.js",
    "examples/jsm/controls/OrbitControls.js",
    "examples/jsm/utils/BufferGeometryUtils.js",
    "examples/jsm/utils/SkeletonUtils.js",
)
CUBE_SIZE = 256  # texels per cube-map face for the sphere reflections
BOUNCES = 2  # mirror bounces between spheres, as the preview traces them
TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".json": "application/json",
    ".glb": "model/gltf-binary",
    ".f32": "application/octet-stream",
}
SITE_MARK = "viewer.json"
#: The page's display modes for a camera with a stereo rig (a single camera has only "mono"): the rig's
#: midpoint camera, one eye, both eyes side by side (parallel: left image on the left; cross-eyed: right
#: image on the left) and a red-cyan anaglyph (red = left eye's linear luminance, green = blue = right's).
MODES = ("mono", "left", "right", "side-by-side", "cross-eyed", "anaglyph")
STEREO_DEFAULT_MODE = "side-by-side"


def _three_dir() -> Path:
    d = NODE_TOOLS / "node_modules" / "three"
    if not (d / "build" / "three.module.js").is_file():
        raise SceneError("viewer", f"three.js is not installed in {d.parent} (run tools/setup.sh, or npm ci there)")
    return d


def main_room(scene: Scene) -> Scene:
    """The scene whose bake the viewer draws everywhere except on ``reflected_lighting``'s objects.

    That is ``scene`` without its reflected lighting: a light path enters the reflected scene only where the
    eye's first surface is one of the objects, so every other surface's light is the ordinary bake's (and a
    conflict scene shares its bake, and its cache entry, with the veridical one).
    """
    return scene if scene.reflected_lighting is None else replace(scene, reflected_lighting=None)


def bakes(scene: Scene, cache_dir: str | Path | None) -> tuple[Any, Any | None, dict[str, Any]]:
    """The viewer's light bakes: ``(main, reflected or None, meta)``, from ``cache_dir`` (None: no cache).

    ``main`` bakes :func:`main_room`; ``reflected`` bakes :func:`scene_ir.views.reflected_scene` when the
    scene has reflected lighting. ``meta``: ``bake_cache`` (hit / miss / None) and ``bake_s`` (seconds), plus
    ``reflected_bake_cache`` and ``reflected_bake_s`` for the second bake.
    """
    from scene_ir.views import reflected_scene

    def one(s: Scene) -> tuple[Any, str | None, float]:
        from scene_ir.bake import bake, cached_bake

        t0 = time.perf_counter()
        if cache_dir is None:
            return bake(s), None, time.perf_counter() - t0
        b, hit = cached_bake(s, cache_dir)
        return b, "hit" if hit else "miss", time.perf_counter() - t0

    main, hit, secs = one(main_room(scene))
    meta: dict[str, Any] = {"bake_cache": hit, "bake_s": secs}
    if scene.reflected_lighting is None:
        return main, None, meta
    alt, hit, secs = one(reflected_scene(scene))
    meta.update(reflected_bake_cache=hit, reflected_bake_s=secs)
    return main, alt, meta


def view_names(scene: Scene) -> tuple[str, ...]:
    """The frames a snapshot reads back: ``("mono",)`` for a single camera, ``EYES`` for a stereo rig."""
    return EYES if scene.camera.stereo is not None else ("mono",)


def _views_config(scene: Scene) -> dict[str, dict[str, float]]:
    """Per view (mono, and each eye of a rig): offset along the camera's right axis (scene units), window
    shift (fraction of the width) and clip planes, so that the page's eye cameras are the IR's exactly."""
    from scene_ir.raycast import clip_range

    cam = scene.camera
    right, _, _ = cam.basis()
    cams = [("mono", cam)] + ([(e, cam.eye(e)) for e in EYES] if cam.stereo is not None else [])
    out = {}
    for name, c in cams:
        near, far = clip_range(scene, c)
        offset = float(np.dot(np.subtract(c.origin, cam.origin), right))
        out[name] = {"offset": offset, "shift_x": c.shift_x, "near": near, "far": far}
    return out


def _references(scene: Scene, reference: RenderResult | dict[str, RenderResult] | None) -> dict[str, RenderResult]:
    """``reference`` as view name -> result (mono, or both eyes of a rig), each checked for the camera's size."""
    if reference is None:
        return {}
    names = view_names(scene)
    refs = reference if isinstance(reference, dict) else {"mono": reference}
    if sorted(refs) != sorted(names):
        raise SceneError("--ref", f"the viewer needs the reference of {' and '.join(names)} (got {', '.join(refs)})")
    cam = scene.camera
    for r in refs.values():
        if r.luminance.shape != (cam.height, cam.width):
            h, w = r.luminance.shape
            raise SceneError(
                "--ref", f"{r.name} is {w}x{h} but the viewer draws {cam.width}x{cam.height} (use --width/--height)"
            )
    return refs


def _lamps(lights: Any) -> list[dict[str, Any]]:
    """The sphere lights the page's mirror spheres trace exactly: centre, radius (scene units), radiance."""
    from scene_ir.ir import SphereLight

    return [
        {"center": list(lt.center), "radius": lt.radius, "radiance": lt.radiance}
        for lt in lights
        if isinstance(lt, SphereLight)
    ]


def site_files(
    scene: Scene,
    bake: Any,
    reference: RenderResult | dict[str, RenderResult] | None = None,
    reflected_bake: Any | None = None,
) -> dict[str, bytes | Path]:
    """Every file of the viewer for ``scene`` and its light ``bake``: URL path (no leading '/') -> content.

    ``reference``, when given, must have the scene camera's size (for a stereo rig: a dict with each eye's);
    its luminance and standard error travel as raw little-endian float32 (row 0 at the top) for the page's
    read-out and flip. ``reflected_bake`` (the bake of :func:`scene_ir.views.reflected_scene`, see
    :func:`bakes`) is required when the scene has reflected lighting; it becomes ``reflected.glb``.
    """
    from exporters.gltf import encode_glb, to_gltf_baked
    from scene_ir.views import reflected_scene

    alt = scene.reflected_lighting
    if alt is not None and reflected_bake is None:
        raise ValueError(f"{scene.label} has reflected lighting: site_files needs its reflected_bake")
    cam = scene.camera
    doc, binary = to_gltf_baked(main_room(scene), bake)
    stereo = cam.stereo is not None
    config: dict[str, Any] = {
        "glb": "scene.glb",
        "width": cam.width,
        "height": cam.height,
        "camera_target": list(cam.target),
        "cube_size": CUBE_SIZE,
        "bounces": BOUNCES,
        "environment": scene.environment.radiance if scene.environment is not None else 0.0,
        "views": _views_config(scene),
        "snapshot_views": list(view_names(scene)),
        "modes": list(MODES) if stereo else ["mono"],
        "default_mode": STEREO_DEFAULT_MODE if stereo else "mono",
        "lamps": _lamps(scene.lights),
        "reflected": None,
        "approximations": [a.to_json() for a in approximations(scene, bake, reflected_bake)],
        "reference": None,
    }
    files: dict[str, bytes | Path] = {
        "index.html": HERE / "index.html",
        "viewer.js": HERE / "viewer.js",
        "scene.glb": encode_glb(doc, binary),
    }
    if alt is not None:
        files["reflected.glb"] = encode_glb(*to_gltf_baked(reflected_scene(scene), reflected_bake))
        config["reflected"] = {
            "glb": "reflected.glb",
            "name": alt.name,
            "objects": list(alt.objects),
            "lamps": _lamps(alt.lights),
        }
    refs = _references(scene, reference)
    if refs:
        config["reference"] = {"name": ", ".join(r.name for r in refs.values()), "views": {}}
    for name, r in refs.items():
        tag = "" if name == "mono" else f".{name}"
        se = r.stderr if r.stderr is not None else np.zeros_like(r.luminance)
        files[f"ref{tag}.f32"] = np.ascontiguousarray(r.luminance, dtype="<f4").tobytes()
        files[f"ref_se{tag}.f32"] = np.ascontiguousarray(se, dtype="<f4").tobytes()
        config["reference"]["views"][name] = {"luminance": f"ref{tag}.f32", "stderr": f"ref_se{tag}.f32"}
    files[SITE_MARK] = json.dumps(config, indent=1).encode()
    three = _three_dir()
    for rel in THREE_FILES:
        files[f"three/{rel}"] = three / rel
    return files


def _content(value: bytes | Path) -> bytes:
    return value if isinstance(value, bytes) else value.read_bytes()


def write_site(files: dict[str, bytes | Path], folder: str | Path) -> None:
    """Write the viewer as a static folder, all or nothing (a previous site there is replaced)."""
    folder = Path(folder)
    if folder.exists() and not (folder / SITE_MARK).is_file():
        if not folder.is_dir() or any(folder.iterdir()):
            raise SceneError(str(folder), "exists and is not a scene-ir viewer site (choose a new or empty folder)")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for rel, value in files.items():
            p = tmp / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(_content(value))
        if folder.exists():
            old = folder.with_name(f".{folder.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            folder.rename(old)
            tmp.rename(folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _handler(files: dict[str, bytes | Path]) -> type[BaseHTTPRequestHandler]:
    """A request handler that knows only ``files``: any other path, however spelled, is a 404."""
    table = {"/" + k: v for k, v in files.items()}
    table["/"] = files["index.html"]

    class Handler(BaseHTTPRequestHandler):
        server_version = "scene-ir-viewer"

        def _send(self, body: bool) -> None:
            path = urlsplit(self.path).path  # deliberately not unquoted: '%2e%2e' is just an unknown name
            value = table.get(path)
            if value is None:
                self.send_error(404, "not a file of this viewer")
                return
            data = _content(value)
            name = "index.html" if path == "/" else path
            self.send_response(200)
            self.send_header("Content-Type", TYPES.get(Path(name).suffix, "application/octet-stream"))
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if body:
                self.wfile.write(data)

        def do_GET(self) -> None:  # noqa: N802 (http.server's naming)
            self._send(True)

        def do_HEAD(self) -> None:  # noqa: N802
            self._send(False)

        def log_message(self, format: str, *args: Any) -> None:  # quiet: the URL line is the output
            pass

    return Handler


def serve(files: dict[str, bytes | Path], port: int = 0) -> ThreadingHTTPServer:
    """A server for ``files`` bound to 127.0.0.1:``port`` (0: a free port); call ``serve_forever``."""
    try:
        server = ThreadingHTTPServer(("127.0.0.1", port), _handler(files))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise SceneError("--port", f"port {port} on 127.0.0.1 is already in use") from None
        raise SceneError("--port", f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    server.daemon_threads = True
    return server


def url_of(server: ThreadingHTTPServer) -> str:
    return f"http://127.0.0.1:{server.server_address[1]}/"


def chromium_path() -> str | None:
    """The Chromium to drive: $SCENE_IR_CHROMIUM, else Debian's /usr/bin/chromium, else one on PATH."""
    env = os.environ.get("SCENE_IR_CHROMIUM")
    if env:
        return env
    for name in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if name and Path(name).is_file():
            return name
    return None


def snapshot(url: str, frames: int = 20, timeout_s: float = 120.0, extra_args: list[str] | None = None) -> dict:
    """Load the viewer at ``url`` in headless Chromium; returns the page's snapshot and report.

    Keys: ``views`` (view name -> (H, W) float32 luminance at the scene's camera: ``mono``, or ``left`` and
    ``right`` for a stereo rig), ``luminance`` (the mono frame, for a single camera), ``anaglyph`` (stereo
    only: (H, W, 3) float32, the anaglyph composite in linear RGB), ``frame_ms`` (per-frame times in the
    page's display mode), ``console`` (every console message and page error as {type, text}), ``info``
    (three.js revision, float target, load time, display mode), ``error`` (the page's own error message, or
    None).
    """
    browser = chromium_path()
    if browser is None:
        raise SceneError("viewer", "no Chromium found (apt-get install chromium, or set SCENE_IR_CHROMIUM)")
    script = NODE_TOOLS / "snapshot.mjs"
    if not (NODE_TOOLS / "node_modules" / "playwright-core").is_dir():
        raise SceneError("viewer", f"playwright-core is not installed in {NODE_TOOLS} (run tools/setup.sh)")
    with tempfile.TemporaryDirectory(prefix="scene-ir-snap-") as tmp:
        out = Path(tmp) / "snapshot.json"
        cmd = ["node", str(script), url, str(out), browser, str(frames), json.dumps(extra_args or [])]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise SceneError("viewer", f"the browser did not finish within {timeout_s:.0f} s") from None
        if proc.returncode != 0 or not out.is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
            raise SceneError("viewer", f"headless Chromium failed: {tail[0]}")
        rep = json.loads(out.read_text())
    shot = rep.pop("snapshot", None)
    if shot:
        h, w = shot["height"], shot["width"]
        rep["views"] = {k: _floats(v, (h, w)) for k, v in shot["views"].items()}
        if "mono" in rep["views"]:
            rep["luminance"] = rep["views"]["mono"]
        if shot.get("anaglyph_base64"):
            rep["anaglyph"] = _floats(shot["anaglyph_base64"], (h, w, 3))
        rep["float"] = shot["float"]
    return rep


def _floats(b64: str, shape: tuple[int, ...]) -> np.ndarray:
    """Little-endian float32 pixels (row 0 at the top) from the page's base64 text."""
    return np.frombuffer(base64.b64decode(b64), dtype="<f4").reshape(shape).copy()


def snapshot_served(server: ThreadingHTTPServer, **options: Any) -> dict:
    """:func:`snapshot` of what ``server`` (from :func:`serve`) serves, on a daemon thread; then stop it."""
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        return snapshot(url_of(server), **options)
    finally:
        server.shutdown()
        server.server_close()


def serve_in_thread(files: dict[str, bytes | Path], port: int = 0) -> tuple[ThreadingHTTPServer, threading.Thread]:
    """Start :func:`serve` on a daemon thread (for snapshots and tests); stop with ``server.shutdown()``."""
    server = serve(files, port)
    t = threading.Thread(target=server.serve_forever, daemon=True)
    t.start()
    return server, t


def approximations(scene: Scene, bake: Any, reflected_bake: Any | None = None) -> list[Approximation]:
    """What the viewer shows differently from the path-traced reference: the bake's record, plus the page's."""
    from exporters.gltf import baked_approximations

    room = main_room(scene)
    out = [a for a in baked_approximations(room, bake) if a.key != "plastic-coat"]  # the page shows the coat
    out += [
        Approximation(
            "plastic-coat",
            "plastic spheres (viewer)",
            f"Fresnel mirror reflection (the IR's relative index) of cube maps ({CUBE_SIZE}² per "
            f"face) rendered from each sphere's centre over the baked room, {BOUNCES} bounces between spheres; "
            "the reflected ray starts on the true sphere and is corrected for parallax with the cube map's "
            "distances; the room's sphere lights are left out of the cube maps and traced exactly (ray-sphere); "
            "base under the coat from the bake",
            "a few % per sphere where the reflected scene lies close to the sphere (docs/viewer.md)",
        ),
        Approximation(
            "pixels",
            "pixels",
            "one sample at each pixel centre, no reconstruction filter (the reference uses Mitsuba's Gaussian)",
            "edge pixels differ; region interiors do not",
        ),
    ]
    return out + _reflected_approximations(scene) + _stereo_approximations(scene) + _punctual_approximations(room, bake)


def _reflected_approximations(scene: Scene) -> list[Approximation]:
    """How the viewer draws ``reflected_lighting`` (none when the scene has none)."""
    alt = scene.reflected_lighting
    if alt is None:
        return []
    lights = ", ".join(lt.name for lt in alt.lights) or "no lights"
    env = "no environment" if alt.environment is None else f"environment {alt.environment.radiance:g}"
    return [
        Approximation(
            "reflected-lighting",
            f"{alt.label} on {', '.join(alt.objects)} (viewer)",
            "a second light bake, of the reflected scene (the same shapes lit by "
            f"{lights}; {env}), shipped as reflected.glb: those objects are drawn from it (a plastic's base "
            "under the coat too), and their cube maps are rendered over that room alone (three.js layers), "
            "where its own lamps are visible emitters; every other surface, and every other cube map, draws "
            "the scene's own bake",
            "the same as the bake's and the coat's entries above, in the reflected room; a pixel is "
            "assigned to one room by its first surface, exactly as the IR defines it",
        )
    ]


def _stereo_approximations(scene: Scene) -> list[Approximation]:
    """How the viewer shows a stereo rig (none for a single camera)."""
    if scene.camera.stereo is None:
        return []
    return [
        Approximation(
            "stereo-display",
            "stereo pair (viewer)",
            "each eye is its own off-axis camera (window shifted by its shift_x, as the IR's ray caster); "
            "side-by-side puts the left image on the left (parallel fusion; cross-eyed mode swaps them); "
            "the anaglyph is red = left eye's linear luminance, green = blue = right eye's, then sRGB-encoded "
            "for the canvas like every mode (no tone map)",
            "none in the float frames (the snapshot reads each eye's); what an anaglyph shows each eye "
            "depends on the glasses' filters and the display",
        )
    ]


def _punctual_approximations(scene: Scene, bake: Any) -> list[Approximation]:
    """The record entry for point and directional lights (none when the scene has neither)."""
    from scene_ir.ir import DirectionalLight, PointLight

    if not any(isinstance(lt, (PointLight, DirectionalLight)) for lt in scene.lights):
        return []
    k = bake.settings.subdiv
    return [
        Approximation(
            "punctual-lights",
            "point and directional lights (viewer)",
            "their direct light is the bake's: I·cosθ/d² or E·cosθ exact at each vertex with one "
            f"shadow ray there, interpolated linearly over {k}×{k} sub-quads per check; the lights themselves are "
            "invisible (no surface), also in the sphere reflections",
            "hard shadow edges blurred over one sub-quad; I·cosθ/d² is not linear, so the interpolation "
            "errs most on walls close to a point light",
        )
    ]


@dataclass(frozen=True)
class SnapshotMeta(JsonRecord):
    """A viewer snapshot's page, browser and frame timings: the sidecar's ``renderer`` … ``network_notes``.

    Attributes
    ----------
    three_revision, browser, read_back
        three.js revision, the Chromium used, and how the frame was read back (float target).
    width, height
        Image size, pixels.
    cube_size, bounces, sphere_rays_per_pixel_at_rest
        The page's sphere-reflection settings.
    load_ms, first_frame_ms, frame_ms_median, frame_ms_min, frames_timed, frame_ms_moving_median
        Page load and frame times (ms); frame 0 (which compiles the shaders) is left out of the statistics.
    console, network_notes
        Every console message and page error ({type, text}), and notes on refused requests.
    extra
        The caller's fields (the bake's cache state and time), written last.
    """

    three_revision: str | None
    browser: str | None
    read_back: str | None
    width: int
    height: int
    cube_size: int | None
    bounces: int | None
    load_ms: float | None
    first_frame_ms: float | None
    frame_ms_median: float | None
    frame_ms_min: float | None
    frames_timed: int
    frame_ms_moving_median: float | None
    sphere_rays_per_pixel_at_rest: int
    console: list[dict[str, Any]]
    network_notes: list[Any] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    renderer: str = "three.js (scene-ir viewer, headless Chromium)"

    @classmethod
    def of(cls, scene: Scene, rep: dict[str, Any], extra: dict[str, Any]) -> SnapshotMeta:
        """From :func:`snapshot`'s report of ``scene``'s page, with the caller's ``extra`` fields."""
        ft = np.asarray(rep["frame_ms"][1:] or rep["frame_ms"], dtype=float)  # frame 0 compiles the shaders
        moving = rep.get("moving_frame_ms")
        info = rep.get("info") or {}
        return cls(
            three_revision=info.get("three"),
            browser=chromium_path(),
            read_back=rep.get("float"),
            width=scene.camera.width,
            height=scene.camera.height,
            cube_size=info.get("cube_size"),
            bounces=info.get("bounces"),
            load_ms=info.get("load_ms"),
            first_frame_ms=rep["frame_ms"][0] if rep["frame_ms"] else None,
            frame_ms_median=float(np.median(ft)) if len(ft) else None,
            frame_ms_min=float(ft.min()) if len(ft) else None,
            frames_timed=len(ft),
            frame_ms_moving_median=float(np.median(moving[1:] or moving)) if moving else None,
            sphere_rays_per_pixel_at_rest=(info.get("still_sub") or 1) ** 2,
            console=rep["console"],
            network_notes=rep.get("network_notes", []),
            extra=dict(extra),
        )

    def to_json(self) -> dict[str, Any]:
        """The sidecar's fields, in the sidecar's order (``extra`` last: a key it repeats keeps its place)."""
        return {
            "renderer": self.renderer,
            "three_revision": self.three_revision,
            "browser": self.browser,
            "read_back": self.read_back,
            "width": self.width,
            "height": self.height,
            "cube_size": self.cube_size,
            "bounces": self.bounces,
            "load_ms": self.load_ms,
            "first_frame_ms": self.first_frame_ms,
            "frame_ms_median": self.frame_ms_median,
            "frame_ms_min": self.frame_ms_min,
            "frames_timed": self.frames_timed,
            "frame_ms_moving_median": self.frame_ms_moving_median,
            "sphere_rays_per_pixel_at_rest": self.sphere_rays_per_pixel_at_rest,
            "console": self.console,
            "network_notes": self.network_notes,
            **self.extra,
        }


def snapshot_result(
    scene: Scene,
    bake: Any,
    rep: dict[str, Any],
    meta: dict[str, Any],
    eye: str | None = None,
    reflected_bake: Any | None = None,
) -> RenderResult:
    """One view of the snapshot as a :class:`RenderResult` (ids from the IR's ray caster at the same camera).

    ``eye``: None for a single camera, ``'left'`` or ``'right'`` for one eye of a stereo rig (its ids and
    regions are that eye's). ``meta``: the caller's fields for the sidecar (:attr:`SnapshotMeta.extra`).
    """
    from scene_ir.raycast import id_map
    from scene_ir.stats import legend, region_stats
    from scene_ir.views import eye_scene

    seen = scene if eye is None else eye_scene(scene, eye)
    lum = rep["views"]["mono" if eye is None else eye]
    ids, _ = id_map(seen)
    return RenderResult(
        lum,
        ids,
        region_stats(seen, ids, lum),
        legend(seen),
        SnapshotMeta.of(seen, rep, meta if eye is None else {"eye": eye, **meta}),
        approximations=approximations(scene, bake, reflected_bake),
    )
