"""Shading surface points from the light bake: what a preview or a viewer shows at each pixel.

Given where each pixel's ray first hits the scene (from any rasterizer's
id and depth buffers, or the analytic ray caster), :func:`shade` returns the
linear outgoing radiance towards the eye:

* **Diffuse surfaces**: ρ/π · (E_direct + E_env + E_ind). E_direct is
  computed at the point itself: sphere lights Σ visibility · π r² L cos θ / d²,
  with only the visibility interpolated from the bake's vertices; point lights
  I cos θ / d² and directional lights E cos θ with exact hard-shadow visibility
  from one shadow ray traced from the point. E_env and E_ind are the
  bake's, interpolated within the check cell.
* **Emitters**: their radiance L.
* **Plastic** (Mitsuba's smooth ``plastic``, linear): the coat's mirror
  reflection F(θ) · L(reflected ray), with F the unpolarized dielectric
  Fresnel reflectance for the IR's relative index, plus the base
  ρ/(1 − F_dr,int) · (1 − F(θ_i))(1 − F(θ_o)) / η² · E/π with the bake's
  irradiance E. The reflected ray is traced on the IR and shaded the same
  way (``bounces`` deep; beyond that a plastic surface shows only its base).
  Rays that escape see the uniform environment; point and directional lights
  have no surface, so no ray (camera or mirror) ever sees them.
* **Reflected lighting** (``scene.reflected_lighting``): the pixels of its objects are shaded in the
  reflected scene (:func:`scene_ir.views.reflected_scene`) from that scene's own bake, ``reflected``:
  their mirror rays see the room as the alternative lights light it, and their lamps. Every other
  pixel is shaded as in the scene without it.

Pure numpy: no renderer.
"""

from __future__ import annotations

import math

import numpy as np

from .bake import Bake, BakedFace, interpolate, punctual_irradiance, ray_eps
from .ir import DirectionalLight, Plastic, PointLight, Rectangle, Scene, Sphere, SphereLight, not_supported
from .raycast import has_surface, intersect
from .tol import tol
from .views import reflected_scene

__all__ = ["fresnel", "diffuse_fresnel", "plastic_base_factor", "shade", "surface_normals"]


def fresnel(cos_i: np.ndarray, eta: float) -> np.ndarray:
    """Unpolarized Fresnel reflectance of a dielectric of relative index ``eta``, light arriving from outside."""
    c = np.clip(np.asarray(cos_i, dtype=np.float64), 0.0, 1.0)
    sin_t2 = (1.0 - c * c) / (eta * eta)
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin_t2))
    rs = (c - eta * cos_t) / (c + eta * cos_t)
    rp = (eta * c - cos_t) / (eta * c + cos_t)
    return np.where(sin_t2 >= 1.0, 1.0, 0.5 * (rs * rs + rp * rp))


def diffuse_fresnel(eta: float, n: int = 4096) -> float:
    """Hemispherical (cosine-weighted) average of the Fresnel reflectance, 2∫F(μ)μ dμ (midpoint rule)."""
    mu = (np.arange(n) + 0.5) / n
    return float(2.0 * np.mean(fresnel(mu, eta) * mu))


def plastic_base_factor(mat: Plastic) -> float:
    """ρ/(1 − F_dr,int) · (1 − F_dr,ext) / η²: the plastic base's radiance is this · (1 − F(θ_o)) · E/π."""
    rho = mat.diffuse_reflectance
    if rho <= 0:
        return 0.0
    eta = mat.eta
    return rho / (1.0 - diffuse_fresnel(1.0 / eta)) * (1.0 - diffuse_fresnel(eta)) / eta**2


def surface_normals(scene: Scene, ids: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Geometric front normals at hit points (rectangles: normalize(u × v); spheres: outward)."""
    n = np.zeros_like(points)
    for k in np.unique(ids[ids > 0]):
        m = ids == k
        obj = scene.objects[k - 1]
        if not has_surface(obj):
            raise not_supported(obj, "shading")
        n[m] = obj.normal_at(points[m])
    return n


def _irradiance(b: Bake, scene: Scene, face: BakedFace, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """E_direct + E_env + E_ind (interpolated) at points p on one face, whose lit side has normals n.

    E_direct is evaluated at the points: sphere lights with the bake's visibility interpolated, point and
    directional lights exactly, with one shadow ray per point.
    """
    e = interpolate(b, face, face.environment + face.indirect, p)
    for light in scene.lights:
        if isinstance(light, SphereLight):
            vis = interpolate(b, face, face.visibility[light.name], p)
            d = light.frame.center - p
            dist = np.linalg.norm(d, axis=1)
            cos = np.einsum("ij,ij->i", d / np.maximum(dist, tol.tiny)[:, None], n)
            e += vis * light.intensity * np.maximum(cos, 0.0) / np.maximum(dist, light.radius) ** 2
        elif isinstance(light, (PointLight, DirectionalLight)):
            e += punctual_irradiance(scene, light, p, n)
        else:
            raise not_supported(light)
    return e


def _albedo(face: BakedFace, p: np.ndarray) -> np.ndarray:
    """Diffuse albedo at points p (N, 3) of a face: the check under each point on a rectangle, else the face's own."""
    obj = face.obj
    if not isinstance(obj, Rectangle):
        return np.full(len(p), face.albedo[0])
    grid = obj.material.grid
    i, j = obj.cell_of(p, *grid.shape)
    return grid[i, j]


def shade(
    b: Bake,
    scene: Scene,
    ids: np.ndarray,
    points: np.ndarray,
    dirs: np.ndarray,
    bounces: int = 2,
    reflected: Bake | None = None,
) -> np.ndarray:
    """Radiance leaving each hit point towards −``dirs`` (N,); ``ids`` 0 means the ray escaped.

    ``reflected``: the bake of :func:`scene_ir.views.reflected_scene` (needed, and used only, when the
    scene has reflected lighting): the pixels of its objects are shaded in that scene.
    """
    alt = scene.reflected_lighting
    if alt is None:
        return _shade(b, scene, ids, points, dirs, bounces)
    if reflected is None:
        raise ValueError(f"{alt.label}: shading needs the reflected scene's bake (reflected=...)")
    ks = [k for k, obj in enumerate(scene.objects, start=1) if obj.name in alt.objects]
    m = np.isin(ids, ks)
    out = np.empty(len(ids))
    out[~m] = _shade(b, scene, ids[~m], points[~m], dirs[~m], bounces)
    out[m] = _shade(reflected, reflected_scene(scene), ids[m], points[m], dirs[m], bounces)
    return out


def _shade(b: Bake, scene: Scene, ids: np.ndarray, points: np.ndarray, dirs: np.ndarray, bounces: int) -> np.ndarray:
    """:func:`shade` of a scene whose reflected lighting (if any) is ignored."""
    env = scene.environment.radiance if scene.environment is not None else 0.0
    out = np.full(len(ids), float(env))
    for k in np.unique(ids[ids > 0]):
        m = np.nonzero(ids == k)[0]
        obj = scene.objects[k - 1]
        p, d = points[m], dirs[m]
        faces = b.faces_of(int(k))
        if isinstance(obj, Rectangle):
            n = obj.normal_at(p)
            front = d @ obj.frame.normal < 0
            out[m] = 0.0
            for face, sel in ((faces[0], front), (faces[1], ~front)):
                if sel.any() and face.kind == "diffuse":
                    nn = n[sel] if face is faces[0] else -n[sel]
                    out[m[sel]] = _albedo(face, p[sel]) / math.pi * _irradiance(b, scene, face, p[sel], nn)
            continue
        if not isinstance(obj, (Sphere, SphereLight)):
            raise not_supported(obj)
        face = faces[0]
        if face.kind == "emitter":
            out[m] = face.albedo[0]
            continue
        n = surface_normals(scene, ids[m], p)
        e = _irradiance(b, scene, face, p, n)
        if face.kind == "diffuse":
            out[m] = face.albedo[0] / math.pi * e
        else:
            out[m] = _plastic(b, scene, obj.material, p, d, n, e, bounces)
    return out


def _plastic(
    b: Bake,
    scene: Scene,
    mat: Plastic,
    p: np.ndarray,
    d: np.ndarray,
    n: np.ndarray,
    e: np.ndarray,
    bounces: int,
) -> np.ndarray:
    """Smooth plastic: Fresnel-weighted mirror reflection plus the base under the coat."""
    eta = mat.eta
    cos_o = np.clip(-np.einsum("ij,ij->i", d, n), 0.0, 1.0)
    f = fresnel(cos_o, eta)
    # (1 − F(θ_i)) averaged over the cosine-weighted incident hemisphere is (1 − F_dr,ext)
    base = plastic_base_factor(mat) * (1.0 - f) * e / math.pi
    if bounces <= 0:
        return base
    r = d - 2.0 * np.einsum("ij,ij->i", d, n)[:, None] * n
    origin = p + ray_eps(scene) * n
    hid, t = intersect(scene, origin, r)
    hit = origin + np.where(np.isfinite(t), t, 0.0)[:, None] * r
    return f * _shade(b, scene, hid, hit, r, bounces - 1) + base
