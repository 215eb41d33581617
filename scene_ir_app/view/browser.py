"""The viewer in headless Chromium (driven by playwright-core): its frames read back in float, and the snapshot's
render result and sidecar."""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass, field
from http.server import ThreadingHTTPServer
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.bake.channels import CHANNEL_SETS
from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.records import JsonRecord
from scene_ir.result import RenderResult
from scene_ir.stats import channel_region_stats

from .common import NODE_TOOLS
from .record import approximations
from .server import url_of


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
    ``right`` for a stereo rig; a colour page's are (H, W, 3) linear Rec. 709 R, G, B, named in ``channels``),
    ``luminance`` (the mono frame, for a single camera), ``anaglyph`` (stereo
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
        shape = (h, w) if "channels" not in shot else (h, w, len(shot["channels"]))
        rep["views"] = {k: _floats(v, shape) for k, v in shot["views"].items()}
        if "channels" in shot:
            rep["channels"] = tuple(shot["channels"])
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
    channels: str | None = None,
) -> RenderResult:
    """One view of the snapshot as a :class:`RenderResult` (ids from the IR's ray caster at the same camera).

    ``eye``: None for a single camera, ``'left'`` or ``'right'`` for one eye of a stereo rig (its ids and
    regions are that eye's). ``meta``: the caller's fields for the sidecar (:attr:`SnapshotMeta.extra`).
    ``channels``: ``Y``, ``XYZ`` or ``RGB`` (:func:`snapshot_channels`; None: ``Y`` grey, ``XYZ`` colour).
    """
    from scene_ir.raycast import id_map
    from scene_ir.stats import legend, region_stats
    from scene_ir.views import eye_scene

    chans = snapshot_channels(scene, channels)
    seen = scene if eye is None else eye_scene(scene, eye)
    frame = rep["views"]["mono" if eye is None else eye]
    ids, _ = id_map(seen)
    info = SnapshotMeta.of(seen, rep, meta if eye is None else {"eye": eye, **meta})
    approx = approximations(scene, bake, reflected_bake, chans)
    if frame.ndim == 2 and chans == "Y":  # a grey page in Y: the result it always was
        return RenderResult(frame, ids, region_stats(seen, ids, frame), legend(seen), info, approximations=approx)
    lum, colour = _frame_channels(frame, chans)
    names = CHANNEL_SETS[chans]
    if colour is None:
        return RenderResult(lum, ids, region_stats(seen, ids, lum), legend(seen), info, approximations=approx)
    regions = channel_region_stats(seen, ids, colour[None], names, luminance=None if "Y" in names else lum[None])
    return RenderResult(lum, ids, regions, legend(seen), info, approximations=approx, channels=names, colour=colour)


def snapshot_channels(scene: Scene, channels: str | None) -> str:
    """The channel set a snapshot writes: ``channels``, or ``Y`` for a grey scene and ``XYZ`` for a colour one.

    Raises
    ------
    SceneError
        In one line for LMS: the page draws linear Rec. 709 R, G, B, and cone responses need spectra.
    """
    from scene_ir.bake.channels import output_channels

    if channels == "LMS":
        raise SceneError("--channels", "the viewer cannot give LMS: it draws linear Rec. 709 R, G, B (use XYZ or RGB)")
    return output_channels(scene, channels, "the viewer")


def _frame_channels(frame: np.ndarray, chans: str) -> tuple[np.ndarray, np.ndarray | None]:
    """(luminance (H, W), colour (C, H, W) or None) float32 of a page frame: (H, W) grey or (H, W, 3) RGB."""
    from scene_ir.bake import MONO, BakeChannels

    shape = frame.shape[:2]
    if frame.ndim == 2:  # a grey page: Y times the equal-energy white (exact)
        return MONO.image(frame.reshape(-1), chans, shape)
    return BakeChannels("rgb", 3).image(frame.reshape(-1, 3), chans, shape)
