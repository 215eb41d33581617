"""Analytic ray casting of the IR: camera rays and object-id maps.

Pure numpy, float64, renderer-neutral. The id map is the ground truth of
which object each pixel centre sees; renderers' own id buffers are checked
against it, and per-region statistics use it.
"""

from __future__ import annotations

import numpy as np

from .errors import SceneError
from .ir import Camera, DirectionalLight, PointLight, Rectangle, Scene, Sphere, SphereLight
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

#: Objects without a surface (punctual and directional lights): no ray hits them, no pixel shows them.
NO_SURFACE = (PointLight, DirectionalLight)


def has_surface(obj: object) -> bool:
    """True for objects a ray can hit (rectangles, spheres, sphere lights); False for point and directional lights.

    Raises
    ------
    SceneError
        For a type this module does not know.
    """
    if isinstance(obj, (Rectangle, Sphere, SphereLight)):
        return True
    if isinstance(obj, NO_SURFACE):
        return False
    raise SceneError(getattr(obj, "label", type(obj).__name__), f"{type(obj).__name__} is not supported here")


def camera_rays(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Rays through the pixel centres.

    Returns ``(origin, directions)``: origin (3,), directions (H, W, 3) unit
    vectors. Row 0 is the top of the image, column 0 the left; the field of
    view spans pixel edges (Mitsuba's and OpenGL's convention).
    """
    right, up, fwd = camera.basis()
    w, h = camera.width, camera.height
    tx = np.tan(np.radians(camera.fov_x_deg) / 2)
    ty = np.tan(np.radians(camera.fov_y_deg) / 2)
    x = (2 * (np.arange(w) + 0.5) / w - 1) * tx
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
    xn = (p @ right) / (z * tx)
    yn = (p @ up) / (z * ty)
    return np.stack([(xn + 1) / 2 * camera.width, (1 - yn) / 2 * camera.height], axis=-1)


def _hit_rectangle(o: np.ndarray, d: np.ndarray, r: Rectangle) -> np.ndarray:
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (r.center, r.u, r.v))
    n = np.asarray(r.normal)
    denom = d @ n
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = ((c - o) @ n) / denom  # ±inf or nan for rays parallel to the plane
        p = o + t[..., None] * d - c
        s = (p @ u) / (u @ u)
        q = (p @ v) / (v @ v)
    ok = (np.abs(s) <= 1 + tol.edge) & (np.abs(q) <= 1 + tol.edge) & (t > 0) & np.isfinite(t)
    return np.where(ok, t, np.inf)


def _hit_sphere(o: np.ndarray, d: np.ndarray, sph: Sphere | SphereLight) -> np.ndarray:
    oc = o - np.asarray(sph.center, dtype=np.float64)
    b = np.einsum("...i,...i->...", d, oc)
    cc = np.einsum("...i,...i->...", oc, oc) - sph.radius**2
    disc = b * b - cc
    root = np.sqrt(np.maximum(disc, 0.0))
    t0, t1 = -b - root, -b + root
    t = np.where(t0 > 0, t0, t1)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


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
        t = _hit_rectangle(o, d, obj) if isinstance(obj, Rectangle) else _hit_sphere(o, d, obj)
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

    The same answer as :func:`intersect` on the repeated origins, about twice as
    fast: every per-origin term is computed once per origin instead of once
    per ray. Returns ``(ids, t)`` of shape (P, K).
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(dirs, dtype=np.float64)
    P, K = d.shape[:2]
    best = np.full((P, K), np.inf)
    ids = np.zeros((P, K), dtype=np.int32)
    flat = d.reshape(-1, 3)
    for k, obj in enumerate(scene.objects, start=1):
        if not has_surface(obj):
            continue  # point and directional lights: nothing to hit
        oc = o - np.asarray(obj.center, dtype=np.float64)
        if isinstance(obj, Rectangle):
            n = np.asarray(obj.normal)
            u, v = (np.asarray(a, dtype=np.float64) for a in (obj.u, obj.v))
            u, v = u / (u @ u), v / (v @ v)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                t = (-(oc @ n))[:, None] / (flat @ n).reshape(P, K)
                s = (oc @ u)[:, None] + t * (flat @ u).reshape(P, K)
                q = (oc @ v)[:, None] + t * (flat @ v).reshape(P, K)
            ok = (np.abs(s) <= 1 + tol.edge) & (np.abs(q) <= 1 + tol.edge) & (t > 0) & np.isfinite(t)
        else:
            b = np.einsum("pkj,pj->pk", d, oc)
            disc = b * b - (np.einsum("pj,pj->p", oc, oc) - obj.radius**2)[:, None]
            root = np.sqrt(np.maximum(disc, 0.0))
            t = np.where(-b - root > 0, -b - root, -b + root)
            ok = (disc >= 0) & (t > 0)
        closer = ok & (t < best)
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
    rectangle), −1 where the pixel sees a sphere or nothing.
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, t = intersect(scene, o, d)
    cells = np.full(ids.shape, -1, dtype=np.int64)
    for k in np.unique(ids[ids > 0]):
        obj = scene.objects[k - 1]
        if not isinstance(obj, Rectangle):
            continue
        m = ids == k
        rows, cols = obj.material.grid.shape
        c, u, v = (np.asarray(a, dtype=np.float64) for a in (obj.center, obj.u, obj.v))
        q = o + t[m][:, None] * d[m] - c
        j = np.clip(np.floor(((q @ u) / (u @ u) + 1) / 2 * cols), 0, cols - 1).astype(np.int64)
        i = np.clip(np.floor(((q @ v) / (v @ v) + 1) / 2 * rows), 0, rows - 1).astype(np.int64)
        cells[m] = i * cols + j
    return ids, cells


def _corners(obj: Rectangle | Sphere | SphereLight) -> np.ndarray:
    """Corners of an object's bounding box (rectangles: their four corners), (K, 3)."""
    if isinstance(obj, Rectangle):
        c, u, v = (np.asarray(a, dtype=np.float64) for a in (obj.center, obj.u, obj.v))
        return np.array([c + a * u + b * v for a in (-1, 1) for b in (-1, 1)])
    if not isinstance(obj, (Sphere, SphereLight)):
        raise SceneError(obj.label, f"{type(obj).__name__} is not supported here")
    c = np.asarray(obj.center, dtype=np.float64)
    r = obj.radius
    return np.array([c + np.array([x, y, z]) * r for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])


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
    pts = np.concatenate([_corners(ob) for ob in drawn]) if drawn else o[None] + 1.0
    far = float(np.linalg.norm(pts - o, axis=1).max()) * 1.01
    small = cam.model_copy(update={"width": 64, "height": max(1, round(64 * cam.height / cam.width))})
    _, depth = id_map(scene, small)
    finite = depth[np.isfinite(depth)]
    near = 0.5 * float(finite.min()) if finite.size else far * 1e-3
    return max(near, far * tol.near_min_fraction), max(far, near * 2)
