"""Moving and scaling a whole scene, and the frame renderers should see it in.

A pinhole image is unchanged when the whole scene, camera included, is moved
or uniformly scaled with radiances kept: radiance does not depend on
distance. A point light's intensity is scaled by s² with the scene (its
irradiance I·cosθ/d² is then unchanged); a directional light's irradiance
and direction are kept. Renderers that work in float32 and offset secondary rays by an
amount that grows with coordinate magnitude (Mitsuba 3.9.1:
(1 + max|p|)·8.94e-5) lose small gaps when a scene sits far from the origin
or is very small. :func:`render_frame` picks a translation and scale that put
such a scene back into a well-conditioned range; exporters apply it and
record it, so the user sees what was done.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .ir import Scene, replace
from .irbase import moved_point, not_supported
from .raycast import has_surface
from .tol import tol

__all__ = ["transform", "extent", "render_frame", "smallest_gap", "SAFE_MAX_COORD", "SAFE_EXTENT"]

#: Coordinates up to this magnitude (scene units) are left alone.
SAFE_MAX_COORD = 100.0
#: Scene extents (bounding-box diagonal, camera included) in this range are left alone.
SAFE_EXTENT = (1.0, 1000.0)
#: Extent a re-framed scene is scaled to.
TARGET_EXTENT = 20.0


def _points(scene: Scene) -> np.ndarray:
    """Camera origin and the bounding-box corners of every surface, (K, 3).

    Point and directional lights have no surface and are left out: the frame
    is about where rays start (a far point light must not shrink the room).
    """
    pts = [np.asarray(scene.camera.origin, dtype=np.float64)[None]]
    pts += [o.corners for o in scene.objects if has_surface(o)]  # has_surface refuses unknown types
    if scene.reflected_lighting is not None:  # the reflected scene's lamps are surfaces too
        pts += [lt.corners for lt in scene.reflected_lighting.lights if has_surface(lt)]
    return np.concatenate(pts)


def extent(scene: Scene) -> tuple[np.ndarray, float, float]:
    """(bounding-box centre, diagonal, largest |coordinate|) of the surfaces and the camera origin.

    Point and directional lights do not count (they have no surface).
    """
    p = _points(scene)
    lo, hi = p.min(axis=0), p.max(axis=0)
    return (lo + hi) / 2, float(np.linalg.norm(hi - lo)), float(np.abs(p).max())


def transform(scene: Scene, offset: tuple[float, float, float], scale: float) -> Scene:
    """The scene with every point p mapped to (p − offset)·scale and every length ×scale.

    Radiances, reflectances, directions (``up``, a directional light's
    ``direction``), directional irradiance, the field of view and the camera's ``shift_x`` are kept
    (a stereo rig's interocular and screen distance are lengths: ×scale);
    point-light intensities are multiplied by scale², so a pinhole render of
    the result is the same image.
    """
    off = np.asarray(offset, dtype=np.float64)
    shapes = tuple(_moved(o, off, scale) for o in scene.shapes)
    lights = tuple(_moved(lt, off, scale) for lt in scene.lights)
    cam = scene.camera
    rig = cam.stereo  # a rig's lengths scale with the scene; shift_x is a fraction of the image and stays
    if rig is not None:
        rig = replace(rig, interocular=rig.interocular * scale, screen_distance=rig.screen_distance * scale)
    cam = replace(
        cam, origin=moved_point(cam.origin, off, scale), target=moved_point(cam.target, off, scale), stereo=rig
    )
    alt = scene.reflected_lighting
    if alt is not None:
        alt = replace(alt, lights=tuple(_moved(lt, off, scale) for lt in alt.lights))
    return replace(scene, shapes=shapes, lights=lights, camera=cam, reflected_lighting=alt)


def _moved(obj: Any, offset: np.ndarray, scale: float) -> Any:
    """One shape or light under p -> (p − offset)·scale: its own ``moved`` (refused when it has none)."""
    move = getattr(obj, "moved", None)
    if move is None:
        raise not_supported(obj, "re-framing")
    return move(offset, scale)


def render_frame(scene: Scene) -> tuple[tuple[float, float, float], float] | None:
    """(offset, scale) that re-frame a badly conditioned scene, or None when it is fine as it is.

    A scene is re-framed when a coordinate exceeds ``SAFE_MAX_COORD`` or its
    extent lies outside ``SAFE_EXTENT``; it is then centred on its bounding
    box and scaled to an extent of ``TARGET_EXTENT`` (a power of two, so the
    scaling itself is exact in binary floating point).
    """
    centre, diag, biggest = extent(scene)
    if biggest <= SAFE_MAX_COORD and SAFE_EXTENT[0] <= diag <= SAFE_EXTENT[1]:
        return None
    scale = 2.0 ** round(math.log2(TARGET_EXTENT / diag)) if diag > 0 else 1.0
    return (float(centre[0]), float(centre[1]), float(centre[2])), scale


def smallest_gap(scene: Scene) -> tuple[float, str, str] | None:
    """Smallest distance between two parallel, overlapping planar shapes' planes (and their names), or None.

    Coplanar pairs (distance 0) are not gaps and are skipped.
    """
    planes = [(o.name, pl) for o in scene.shapes if (pl := o.plane()) is not None]
    best: tuple[float, str, str] | None = None
    for i, (na_, (ca, na, ra)) in enumerate(planes):
        for nb_, (cb, nb, rb) in planes[i + 1 :]:
            if abs(float(na @ nb)) < 1 - tol.parallel:
                continue
            d = cb - ca
            gap = abs(float(d @ na))
            if gap == 0.0:
                continue
            if np.linalg.norm(d - (d @ na) * na) > ra + rb:
                continue  # side by side, not facing each other
            if best is None or gap < best[0]:
                best = (gap, na_, nb_)
    return best
