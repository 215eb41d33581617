"""Looking the bake up: per-vertex values interpolated at surface points, and the bake as an image.

:func:`radiance_image` looks the bake up at the pixels a camera sees, so that
the bake can be checked against a path tracer without any rasterizer.
"""

from __future__ import annotations

import math

import numpy as np

from ..ir import Camera, Rectangle, Scene, Sphere, SphereLight, not_supported
from ..raycast import camera_rays, intersect
from .faces import Bake, BakedFace

__all__ = ["interpolate", "lookup", "radiance_image"]


def _rect_lookup(f: BakedFace, values: np.ndarray, st: np.ndarray, k: int) -> np.ndarray:
    """Bilinear interpolation of per-vertex ``values`` inside the sub-quad that holds each local (s, t)."""
    rows, cols = f.obj.material.grid.shape
    fs, ft = (st[:, 0] + 1) / 2 * cols, (st[:, 1] + 1) / 2 * rows
    j, i = np.clip(np.floor(fs), 0, cols - 1).astype(int), np.clip(np.floor(ft), 0, rows - 1).astype(int)
    xs, ys = (fs - j) * k, (ft - i) * k
    x0, y0 = np.clip(np.floor(xs), 0, k - 1).astype(int), np.clip(np.floor(ys), 0, k - 1).astype(int)
    fx, fy = np.clip(xs - x0, 0, 1), np.clip(ys - y0, 0, 1)
    v00 = (i * cols + j) * (k + 1) ** 2 + y0 * (k + 1) + x0
    return (
        values[v00] * (1 - fx) * (1 - fy)
        + values[v00 + 1] * fx * (1 - fy)
        + values[v00 + k + 1] * (1 - fx) * fy
        + values[v00 + k + 2] * fx * fy
    )


def _sphere_lookup(f: BakedFace, values: np.ndarray, dirs: np.ndarray, segments: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation over the UV sphere's (latitude, longitude) vertex grid at unit directions."""
    n_lon, n_lat = segments
    th = np.arccos(np.clip(dirs[:, 1], -1, 1)) / math.pi * n_lat
    ph = np.mod(np.arctan2(-dirs[:, 2], dirs[:, 0]), 2 * math.pi) / (2 * math.pi) * n_lon
    i0, j0 = np.clip(np.floor(th), 0, n_lat - 1).astype(int), np.clip(np.floor(ph), 0, n_lon - 1).astype(int)
    fi, fj = th - i0, ph - j0
    w = n_lon + 1
    v = values
    return (
        v[i0 * w + j0] * (1 - fi) * (1 - fj)
        + v[i0 * w + j0 + 1] * (1 - fi) * fj
        + v[(i0 + 1) * w + j0] * fi * (1 - fj)
        + v[(i0 + 1) * w + j0 + 1] * fi * fj
    )


def lookup(
    b: Bake, scene: Scene, ids: np.ndarray, points: np.ndarray, dirs: np.ndarray, what: str = "radiance"
) -> np.ndarray:
    """Per-vertex quantity ``what`` (a :class:`BakedFace` attribute) at surface ``points`` hit along ``dirs``.

    ``ids`` are the hit objects (0: nothing, value 0). Rectangles seen along
    ``dirs`` from their front use the front face, otherwise the back face.
    """
    out = np.zeros(len(ids))
    for k in np.unique(ids[ids > 0]):
        m = ids == k
        obj = scene.objects[k - 1]
        faces = b.faces_of(int(k))
        vals = [interpolate(b, f, getattr(f, what), points[m]) for f in faces]
        if isinstance(obj, Rectangle):
            vals[0] = np.where(dirs[m] @ obj.frame.normal < 0, vals[0], vals[1])
        out[m] = vals[0]
    return out


def interpolate(b: Bake, face: BakedFace, values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per-vertex ``values`` of one face interpolated at surface ``points`` on it (N, 3)."""
    obj = face.obj
    if isinstance(obj, Rectangle):
        st = np.stack(obj.local(points), axis=-1)
        return _rect_lookup(face, values, st, b.settings.subdiv)
    if not isinstance(obj, (Sphere, SphereLight)):
        raise not_supported(obj)
    return _sphere_lookup(face, values, obj.normal_at(points), b.settings.sphere_segments)


def radiance_image(b: Bake, scene: Scene, camera: Camera | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(luminance (H, W), ids (H, W)): the bake's outgoing radiance at each pixel centre's first hit.

    Plastic coats contribute nothing here (their reflection depends on the view).
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, t = intersect(scene, o, d)
    flat_d = d.reshape(-1, 3)
    pts = o + np.where(np.isfinite(t), t, 0.0).reshape(-1, 1) * flat_d
    lum = lookup(b, scene, ids.reshape(-1), pts, flat_d)
    return lum.reshape(ids.shape), ids
