"""Analytic ray casting of the IR: camera rays and object-id maps.

Pure numpy, float64, renderer-neutral. The id map is the ground truth of
which object each pixel centre sees; renderers' own id buffers are checked
against it, and per-region statistics use it. The ray–shape geometry itself
belongs to the shapes (:mod:`scene_ir.surfaces`); this module loops over a
scene's objects and keeps the nearest hit.
"""

from __future__ import annotations

import numpy as np

from .ir import Camera, Scene, not_supported
from .tol import tol

__all__ = [
    "camera_rays",
    "project",
    "id_map",
    "cell_map",
    "intersect",
    "intersect_bundle",
    "clip_range",
    "has_surface",
    "occluded",
]


def has_surface(obj: object) -> bool:
    """True for objects a ray can hit (shapes and sphere lights); False for point and directional lights.

    Every IR object says so itself (``has_surface``); each object with a surface has its own ray geometry
    (``intersect``, ``intersect_bundle``, ``hit_distance``, ``normal_at``, ``corners``; :mod:`scene_ir.surfaces`).

    Raises
    ------
    SceneError
        For anything that is not an IR object.
    """
    flag = getattr(type(obj), "has_surface", None)
    if not isinstance(flag, bool):
        raise not_supported(obj)
    return flag


def camera_rays(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Rays through the pixel centres.

    Returns ``(origin, directions)``: origin (3,), directions (H, W, 3) unit
    vectors. Row 0 is the top of the image, column 0 the left; the field of
    view spans pixel edges (Mitsuba's and OpenGL's convention), and the window
    is shifted by ``camera.shift_x`` of its width (an off-axis eye).
    """
    right, up, fwd = camera.basis()
    w, h = camera.width, camera.height
    tx = np.tan(np.radians(camera.fov_x_deg) / 2)
    ty = np.tan(np.radians(camera.fov_y_deg) / 2)
    x = (2 * (np.arange(w) + 0.5) / w - 1 + 2 * camera.shift_x) * tx
    y = (1 - 2 * (np.arange(h) + 0.5) / h) * ty
    d = fwd[None, None, :] + x[None, :, None] * right[None, None, :] + y[:, None, None] * up[None, None, :]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return np.asarray(camera.origin, dtype=np.float64), d


def project(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Continuous pixel coordinates (x right, y down; pixel centres at +0.5) of world ``points`` (N, 3)."""
    right, up, fwd = camera.basis()
    p = np.asarray(points, dtype=np.float64) - np.asarray(camera.origin)
    z = p @ fwd
    tx = np.tan(np.radians(camera.fov_x_deg) / 2)
    ty = np.tan(np.radians(camera.fov_y_deg) / 2)
    xn = (p @ right) / (z * tx) - 2 * camera.shift_x
    yn = (p @ up) / (z * ty)
    return np.stack([(xn + 1) / 2 * camera.width, (1 - yn) / 2 * camera.height], axis=-1)


def intersect(scene: Scene, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First hit along rays: ``origins`` (..., 3) or (3,), unit ``dirs`` (..., 3).

    Returns ``(ids, t)``: ids with 0 = nothing and k = ``scene.objects[k - 1]``,
    and the hit distance (inf where nothing is hit). Back faces count.
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(dirs, dtype=np.float64)
    best = np.full(d.shape[:-1], np.inf)
    ids = np.zeros(d.shape[:-1], dtype=np.int32)
    for k, obj in enumerate(scene.objects, start=1):
        if not has_surface(obj):
            continue  # point and directional lights: nothing to hit
        t = obj.intersect(o, d)
        closer = t < best
        best = np.where(closer, t, best)
        ids[closer] = k
    return ids, best


def occluded(scene: Scene, origins: np.ndarray, dirs: np.ndarray, max_t: np.ndarray | float) -> np.ndarray:
    """Shadow rays: True where something lies along each ray closer than ``max_t``.

    Parameters
    ----------
    scene
        The scene; every object with a surface can block (sphere lights too, as in Mitsuba).
    origins
        (N, 3) or (3,) ray origins (scene units), already offset off the surface they leave.
    dirs
        (N, 3) unit directions.
    max_t
        (N,) or scalar distance to the light (scene units); ``inf`` for a directional light.

    Returns
    -------
    numpy.ndarray
        (N,) bool.
    """
    ids, t = intersect(scene, origins, dirs)
    return (ids > 0) & (t < max_t)


def intersect_bundle(scene: Scene, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First hit of K rays from each of P origins: ``origins`` (P, 3), unit ``dirs`` (P, K, 3).

    The same answer as :func:`intersect` on the repeated origins (up to rounding), about twice as
    fast: every per-origin term is computed once per origin instead of once
    per ray. Returns ``(ids, t)`` of shape (P, K).
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(dirs, dtype=np.float64)
    best = np.full(d.shape[:2], np.inf)
    ids = np.zeros(d.shape[:2], dtype=np.int32)
    for k, obj in enumerate(scene.objects, start=1):
        if not has_surface(obj):
            continue  # point and directional lights: nothing to hit
        t = obj.intersect_bundle(o, d)
        closer = t < best
        best[closer] = t[closer]
        ids[closer] = k
    return ids, best


def id_map(scene: Scene, camera: Camera | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which object each pixel centre sees first.

    Returns ``(ids, depth)``: ids (H, W) int32 with 0 = nothing and
    ``k`` = ``scene.objects[k - 1]``; depth (H, W) float64 distance along the
    ray (inf where nothing is hit). Back faces count as hits: a one-sided
    wall seen from behind still blocks the view.
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, best = intersect(scene, o, d)
    return ids, best


def cell_map(scene: Scene, camera: Camera | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which object and which check cell each pixel centre sees.

    Returns ``(ids, cells)``: ``ids`` as :func:`id_map`; ``cells`` (H, W)
    int64 the cell index ``row · cols + col`` of the rectangle's check grid
    (row 0 at the −v edge, column 0 at the −u edge; 0 for a uniform
    rectangle), −1 where the pixel sees another shape (no check grid) or nothing
    (each shape's ``check_cells``).
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, t = intersect(scene, o, d)
    cells = np.full(ids.shape, -1, dtype=np.int64)
    for k in np.unique(ids[ids > 0]):
        obj = scene.objects[k - 1]
        m = ids == k
        cell = obj.check_cells(o + t[m][:, None] * d[m])
        if cell is not None:
            cells[m] = cell
    return ids, cells


def clip_range(scene: Scene, camera: Camera | None = None) -> tuple[float, float]:
    """(near, far) clip distances for a rasterizer that keep the whole scene and its depth precision.

    ``far`` is 1.01 × the largest distance from the camera to any object's
    bounding box (objects with a surface: point and directional lights are not drawn); ``near`` is 0.5 × the smallest distance from the camera to
    the nearest visible surface (from the analytic id map at 64×64), bounded
    below by far · ``tol.near_min_fraction``.
    """
    cam = camera or scene.camera
    o = np.asarray(cam.origin, dtype=np.float64)
    drawn = [ob for ob in scene.objects if has_surface(ob)]
    pts = np.concatenate([ob.corners for ob in drawn]) if drawn else o[None] + 1.0
    far = float(np.linalg.norm(pts - o, axis=1).max()) * 1.01
    small = cam.model_copy(update={"width": 64, "height": max(1, round(64 * cam.height / cam.width))})
    _, depth = id_map(scene, small)
    finite = depth[np.isfinite(depth)]
    near = 0.5 * float(finite.min()) if finite.size else far * 1e-3
    return max(near, far * tol.near_min_fraction), max(far, near * 2)
