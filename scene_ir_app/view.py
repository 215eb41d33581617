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
  scene's camera back in float, with the page's console messages and frame times.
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
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import Scene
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


def _three_dir() -> Path:
    d = NODE_TOOLS / "node_modules" / "three"
    if not (d / "build" / "three.module.js").is_file():
        raise SceneError("viewer", f"three.js is not installed in {d.parent} (run tools/setup.sh, or npm ci there)")
    return d


def site_files(scene: Scene, bake: Any, reference: RenderResult | None = None) -> dict[str, bytes | Path]:
    """Every file of the viewer for ``scene`` and its light ``bake``: URL path (no leading '/') -> content.

    ``reference``, when given, must have the scene camera's size; its luminance and standard error
    travel as raw little-endian float32 (row 0 at the top) for the page's read-out and flip.
    """
    from exporters.gltf import encode_glb, to_gltf_baked

    cam = scene.camera
    doc, binary = to_gltf_baked(scene, bake)
    config: dict[str, Any] = {
        "glb": "scene.glb",
        "width": cam.width,
        "height": cam.height,
        "camera_target": list(cam.target),
        "cube_size": CUBE_SIZE,
        "bounces": BOUNCES,
        "environment": scene.environment.radiance if scene.environment is not None else 0.0,
        "reference": None,
    }
    files: dict[str, bytes | Path] = {
        "index.html": HERE / "index.html",
        "viewer.js": HERE / "viewer.js",
        "scene.glb": encode_glb(doc, binary),
    }
    if reference is not None:
        if reference.luminance.shape != (cam.height, cam.width):
            h, w = reference.luminance.shape
            raise SceneError(
                "--ref",
                f"{reference.name} is {w}x{h} but the viewer draws {cam.width}x{cam.height} (use --width/--height)",
            )
        se = reference.stderr if reference.stderr is not None else np.zeros_like(reference.luminance)
        files["ref.f32"] = np.ascontiguousarray(reference.luminance, dtype="<f4").tobytes()
        files["ref_se.f32"] = np.ascontiguousarray(se, dtype="<f4").tobytes()
        config["reference"] = {"luminance": "ref.f32", "stderr": "ref_se.f32", "name": reference.name}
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

    Keys: ``luminance`` (H, W) float32, ``frame_ms`` (per-frame times), ``console`` (every console
    message and page error as {type, text}), ``info`` (three.js revision, float target, load time),
    ``error`` (the page's own error message, or None).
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
        raw = base64.b64decode(shot["luminance_base64"])
        rep["luminance"] = np.frombuffer(raw, dtype="<f4").reshape(shot["height"], shot["width"]).copy()
        rep["float"] = shot["float"]
    return rep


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


def approximations(scene: Scene, bake: Any) -> list[Approximation]:
    """What the viewer shows differently from the path-traced reference: the bake's record, plus the page's."""
    from exporters.gltf import baked_approximations

    out = [a for a in baked_approximations(scene, bake) if a.key != "plastic-coat"]  # the page shows the coat
    out += [
        Approximation(
            "plastic-coat",
            "plastic spheres (viewer)",
            f"Fresnel mirror reflection (the IR's relative index) of cube maps ({CUBE_SIZE}² per "
            f"face) rendered from each sphere's centre over the baked room, {BOUNCES} bounces between spheres; "
            "the reflected ray starts on the true sphere and is corrected for parallax with the cube map's "
            "distances; base under the coat from the bake",
            "a few % per sphere where the reflected scene lies close to the sphere (docs/viewer.md)",
        ),
        Approximation(
            "pixels",
            "pixels",
            "one sample at each pixel centre, no reconstruction filter (the reference uses Mitsuba's Gaussian)",
            "edge pixels differ; region interiors do not",
        ),
    ]
    return out + _punctual_approximations(scene, bake)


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


def snapshot_result(scene: Scene, bake: Any, rep: dict[str, Any], meta: dict[str, Any]) -> RenderResult:
    """The snapshot as a :class:`RenderResult` (ids from the IR's ray caster at the same camera).

    ``meta``: the caller's fields for the sidecar (:attr:`SnapshotMeta.extra`).
    """
    from scene_ir.raycast import id_map
    from scene_ir.stats import legend, region_stats

    lum = rep["luminance"]
    ids, _ = id_map(scene)
    return RenderResult(
        lum,
        ids,
        region_stats(scene, ids, lum),
        legend(scene),
        SnapshotMeta.of(scene, rep, meta),
        approximations=approximations(scene, bake),
    )
