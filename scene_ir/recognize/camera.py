"""The IR camera from a file's perspective camera (or the command line), with its image size and target."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import snapped as _v
from ..ir import Camera, Scene, StereoRig
from .report import ImportReport
from .source import ImportOptions, SourceCamera, SourceScene

__all__ = ["camera_of", "NO_CAMERA"]

#: The refusal for a file without a camera: it names the options that supply one.
NO_CAMERA = (
    "the file has no camera: give one with --camera-from scene.json, or --look-from X,Y,Z --look-at X,Y,Z --fov DEG"
)

#: Image width (pixels) when neither the file nor the command line gives one.
DEFAULT_WIDTH = 512


def _size(cam: SourceCamera, opts: ImportOptions, meta: dict, rep: ImportReport) -> tuple[int, int]:
    width = opts.width or int(meta.get("width", 0)) or None
    height = opts.height or int(meta.get("height", 0)) or None
    aspect = cam.aspect
    if aspect is None and cam.xfov_deg and cam.yfov_deg:
        aspect = math.tan(math.radians(cam.xfov_deg) / 2) / math.tan(math.radians(cam.yfov_deg) / 2)
    if width is None and height is None:
        width = DEFAULT_WIDTH
        rep.add("image size", f"the file gives none: {DEFAULT_WIDTH} pixels wide (give --width/--height)", "info")
    if height is None:
        height = max(1, round(width / (aspect or 1.0)))
    if width is None:
        width = max(1, round(height * (aspect or 1.0)))
    return width, height


def _target_distance(origin: np.ndarray, fwd: np.ndarray, objects: list, meta: dict) -> float:
    """The camera's target distance: the file's (scene-ir extras), else the first surface along the view axis."""
    if "target_distance" in meta:
        return float(meta["target_distance"])
    if not objects:
        return 1.0
    from ..raycast import intersect

    probe = Camera(
        origin=_v(origin),
        target=_v(origin + fwd),
        up=(0.0, 1.0, 0.0) if abs(fwd[1]) < 0.9 else (1.0, 0.0, 0.0),
        fov_deg=45.0,
        width=1,
        height=1,
    )
    scene = Scene(
        shapes=tuple(o for o in objects if hasattr(o, "material")),  # shapes carry a material, lights do not
        lights=tuple(o for o in objects if o.has_surface and not hasattr(o, "material")),
        camera=probe,
    )
    _, t = intersect(scene, origin, fwd[None, :])
    return float(t[0]) if np.isfinite(t[0]) else 1.0


def _clip_note(src: SourceCamera, cam: Camera, objects: list, rep: ImportReport) -> None:
    """Record when the file's clipping range hides part of what the camera sees (the IR renders without clipping)."""
    if (src.near is None and src.far is None) or not objects:
        return
    from ..raycast import camera_rays, intersect

    f = 64 / max(cam.width, cam.height)
    small = cam.model_copy(update={"width": max(1, round(cam.width * f)), "height": max(1, round(cam.height * f))})
    scene = Scene(
        shapes=tuple(o for o in objects if hasattr(o, "material")),  # shapes carry a material, lights do not
        lights=tuple(o for o in objects if o.has_surface and not hasattr(o, "material")),
        camera=small,
    )
    o, d = camera_rays(small)
    _, t = intersect(scene, o, d)
    z = (t * (d @ cam.basis()[2]))[np.isfinite(t)]
    if z.size == 0:
        return
    near, far = src.near or 0.0, src.far or math.inf
    if z.min() < near or z.max() > far:
        rep.approx(
            src.label,
            f"its clipping range [{near:g}, {far:g}] would cut what it sees at depths "
            f"{z.min():.4g}…{z.max():.4g}; the IR renders without clipping",
        )


def _without_eyes(usable: list[SourceCamera], meta: dict, rep: ImportReport) -> list[SourceCamera]:
    """The cameras other than a stereo pair's eye cameras; the eyes are reported (the rig comes from ``meta``)."""
    eyes = [c for c in usable if c.eye is not None]
    rest = [c for c in usable if c.eye is None]
    if not eyes or not rest or not meta.get("stereo"):
        return usable
    for c in eyes:
        rep.add(
            c.label, f"the {c.eye} eye of the stereo pair: rebuilt from the rig in the file's scene-ir record", "info"
        )
    return rest


def camera_of(src: SourceScene, opts: ImportOptions, objects: list, rep: ImportReport) -> Camera | None:
    """The IR camera; refusals (no camera, an off-axis or orthographic one) go to the report."""
    if opts.camera is not None:
        rep.add("camera", "from the command line", "info")
        return opts.camera
    for c in src.cameras:
        if c.refusal:
            rep.refuse(c.label, c.refusal)
    usable = [c for c in src.cameras if not c.refusal]
    if not usable:
        if not any(c.refusal for c in src.cameras):
            rep.refuse("camera", NO_CAMERA)
        return None
    meta = src.meta.get("camera", {})
    usable = _without_eyes(usable, meta, rep)
    for extra in usable[1:]:
        rep.add(extra.label, f"ignored: the IR has one camera ({usable[0].label} is used)", "ignored")
    cam = usable[0]
    m = np.asarray(cam.matrix, dtype=np.float64)
    origin, fwd = m[:3, 3], -m[:3, 2] / np.linalg.norm(m[:3, 2])
    up = meta.get("up") or _v(m[:3, 1] / np.linalg.norm(m[:3, 1]))
    width, height = _size(cam, opts, meta, rep)
    axis = meta.get("fov_axis") or ("x" if cam.xfov_deg else "y")
    fov = cam.xfov_deg if axis == "x" and cam.xfov_deg else cam.yfov_deg
    if axis == "x" and not cam.xfov_deg:
        fov = math.degrees(2 * math.atan(math.tan(math.radians(cam.yfov_deg) / 2) * width / height))
    elif axis == "y" and not cam.yfov_deg:
        fov = math.degrees(2 * math.atan(math.tan(math.radians(cam.xfov_deg) / 2) * height / width))
    dist = _target_distance(origin, fwd, objects, meta)
    out = Camera(
        origin=_v(origin),
        target=_v(origin + dist * fwd),
        up=tuple(up),
        fov_deg=fov,
        fov_axis=axis,
        width=width,
        height=height,
        # the file's own window shift where the format has one (USD), else scene-ir's record (glTF)
        shift_x=float(meta.get("shift_x", 0.0)) if cam.shift_x is None else cam.shift_x,
        stereo=StereoRig(**meta["stereo"]) if meta.get("stereo") else None,
    )
    if cam.xfov_deg and cam.yfov_deg and abs(out.fov_y_deg - cam.yfov_deg) > 1e-3 * cam.yfov_deg and not opts.height:
        rep.approx(
            cam.label,
            f"vertical field of view {cam.yfov_deg:.6g}° of the file becomes {out.fov_y_deg:.6g}° "
            f"at {width}x{height} pixels (square pixels)",
        )
    _clip_note(cam, out, objects, rep)
    rep.add(cam.label, f"camera (fov {out.fov_x_deg:.6g}° x {out.fov_y_deg:.6g}°, {width}x{height} pixels)")
    return out
