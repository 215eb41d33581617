"""Looking the bake up: per-vertex values interpolated at surface points, and the bake as an image.

:func:`radiance_image` looks the bake up at the pixels a camera sees, so that
the bake can be checked against a path tracer without any rasterizer.
"""

from __future__ import annotations

import numpy as np

from ..ir import Camera, Scene
from ..raycast import camera_rays, intersect
from .faces import Bake, BakedFace
from .shapes import shape_bake

__all__ = ["interpolate", "lookup", "radiance_image"]


def lookup(
    b: Bake, scene: Scene, ids: np.ndarray, points: np.ndarray, dirs: np.ndarray, what: str = "radiance"
) -> np.ndarray:
    """Per-vertex quantity ``what`` (a :class:`BakedFace` attribute) at surface ``points`` hit along ``dirs``.

    ``ids`` are the hit objects (0: nothing, value 0). Planar shapes (rectangles, disks) seen along
    ``dirs`` from their front use the front face, otherwise the back face. Returns (N,), or (N, C) for a
    colour bake.
    """
    out = np.zeros(b.channels.shape(len(ids)))
    for k in np.unique(ids[ids > 0]):
        m = ids == k
        obj = scene.objects[k - 1]
        faces = b.faces_of(int(k))
        vals = [interpolate(b, f, getattr(f, what), points[m]) for f in faces]
        front = shape_bake(obj).front(obj, dirs[m])
        out[m] = vals[0] if front is None else np.where(b.channels.col(front), vals[0], vals[1])
    return out


def interpolate(b: Bake, face: BakedFace, values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per-vertex ``values`` of one face ((V,) or (V, C): each channel alike) interpolated at surface ``points``
    on it (N, 3) → (N,) or (N, C)."""
    strategy = shape_bake(face.obj)
    if values.ndim == 1:
        return strategy.interpolate(face, values, points, b.settings)
    cols = [strategy.interpolate(face, values[:, c], points, b.settings) for c in range(values.shape[1])]
    return np.stack(cols, axis=-1)


def radiance_image(b: Bake, scene: Scene, camera: Camera | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(radiance (H, W), ids (H, W)): the bake's outgoing radiance at each pixel centre's first hit.

    Plastic coats contribute nothing here (their reflection depends on the view). A colour bake gives
    (H, W, C) in its channels (:mod:`.channels`).
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, t = intersect(scene, o, d)
    flat_d = d.reshape(-1, 3)
    pts = o + np.where(np.isfinite(t), t, 0.0).reshape(-1, 1) * flat_d
    lum = lookup(b, scene, ids.reshape(-1), pts, flat_d)
    return lum.reshape(ids.shape + lum.shape[1:]), ids
