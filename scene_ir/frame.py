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
from collections.abc import Callable, Sequence

import numpy as np

from .ir import DirectionalLight, PointLight, Rectangle, Scene, Sphere, SphereLight, Vec3, not_supported, replace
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

    def pt(p: Sequence[float]) -> Vec3:
        return tuple(float(x) for x in (np.asarray(p, dtype=np.float64) - off) * scale)  # type: ignore[return-value]

    def vec(p):
        return tuple(float(x) * scale for x in p)

    shapes = []
    for o in scene.shapes:
        if isinstance(o, Rectangle):
            shapes.append(replace(o, center=pt(o.center), u=vec(o.u), v=vec(o.v)))
        elif isinstance(o, Sphere):
            shapes.append(replace(o, center=pt(o.center), radius=o.radius * scale))
        else:
            raise not_supported(o)
    lights = [_moved_light(lt, pt, scale) for lt in scene.lights]
    cam = scene.camera
    rig = cam.stereo  # a rig's lengths scale with the scene; shift_x is a fraction of the image and stays
    if rig is not None:
        rig = replace(rig, interocular=rig.interocular * scale, screen_distance=rig.screen_distance * scale)
    cam = replace(cam, origin=pt(cam.origin), target=pt(cam.target), stereo=rig)
    alt = scene.reflected_lighting
    if alt is not None:
        alt = replace(alt, lights=tuple(_moved_light(lt, pt, scale) for lt in alt.lights))
    return replace(scene, shapes=tuple(shapes), lights=tuple(lights), camera=cam, reflected_lighting=alt)


def _moved_light(
    lt: SphereLight | PointLight | DirectionalLight, pt: Callable[[Sequence[float]], Vec3], scale: float
) -> SphereLight | PointLight | DirectionalLight:
    """One light under p -> (p − offset)·scale: sphere centre and radius, point position and intensity·scale²."""
    if isinstance(lt, SphereLight):
        return replace(lt, center=pt(lt.center), radius=lt.radius * scale)
    if isinstance(lt, PointLight):
        return replace(lt, position=pt(lt.position), intensity=lt.intensity * scale * scale)
    if isinstance(lt, DirectionalLight):
        return lt  # direction and irradiance do not depend on position or scale
    raise not_supported(lt)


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
    """Smallest distance between two parallel, overlapping rectangles' planes (and their names), or None.

    Coplanar pairs (distance 0) are not gaps and are skipped.
    """
    rects = [o for o in scene.shapes if isinstance(o, Rectangle)]
    best: tuple[float, str, str] | None = None
    for i, a in enumerate(rects):
        na, ca = a.frame.normal, a.frame.center
        ra = math.hypot(math.sqrt(sum(x * x for x in a.u)), math.sqrt(sum(x * x for x in a.v)))
        for b in rects[i + 1 :]:
            nb, cb = b.frame.normal, b.frame.center
            if abs(float(na @ nb)) < 1 - tol.parallel:
                continue
            d = cb - ca
            gap = abs(float(d @ na))
            if gap == 0.0:
                continue
            rb = math.hypot(math.sqrt(sum(x * x for x in b.u)), math.sqrt(sum(x * x for x in b.v)))
            if np.linalg.norm(d - (d @ na) * na) > ra + rb:
                continue  # side by side, not facing each other
            if best is None or gap < best[0]:
                best = (gap, a.name, b.name)
    return best
