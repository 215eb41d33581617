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

**Colour.** A colour bake (:mod:`scene_ir.bake.channels`) is shaded per channel, with the same rays: every
value above is then (N, C), the light and albedo of each channel its own (a plastic base's factor per channel);
Fresnel, visibility and geometry are shared. A grey bake is shaded as it always was, (N,).

Pure numpy: no renderer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .bake import MONO, Bake, BakeChannels, BakedFace, interpolate, punctual_irradiance, ray_eps
from .bake.shapes import shape_bake
from .ir import Diffuse, DirectionalLight, Plastic, PointLight, Scene, SphereLight, not_supported
from .kinds import dispatch
from .raycast import has_surface, intersect
from .tol import tol
from .views import reflected_scene

__all__ = ["fresnel", "diffuse_fresnel", "plastic_base_factor", "shade", "surface_normals"]

TIER = "shading"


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


def plastic_base_factor(mat: Plastic, ch: BakeChannels = MONO) -> Any:
    """ρ/(1 − F_dr,int) · (1 − F_dr,ext) / η²: the plastic base's radiance is this · (1 − F(θ_o)) · E/π.

    A float for grey channels; (C,) per channel of ``ch`` otherwise.
    """
    rho = ch.reflectance(mat.diffuse_reflectance)
    eta = mat.eta
    if not ch.grey:
        return rho / (1.0 - diffuse_fresnel(1.0 / eta)) * (1.0 - diffuse_fresnel(eta)) / eta**2
    if rho <= 0:
        return 0.0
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


#: ``_light_irradiance(light, b, scene, face, p, n)``: one light's direct irradiance at points p on a face.
_light_irradiance = dispatch(TIER)


@_light_irradiance.register
def _(light: SphereLight, b: Bake, scene: Scene, face: BakedFace, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Visibility (interpolated from the bake) · π r² L cos θ / max(d, r)², at the points themselves."""
    ch = b.channels
    vis = interpolate(b, face, face.visibility[light.name], p)
    d = light.frame.center - p
    dist = np.linalg.norm(d, axis=1)
    cos = np.einsum("ij,ij->i", d / np.maximum(dist, tol.tiny)[:, None], n)
    lit = ch.col(vis) * ch.emission(light.intensity) * ch.col(np.maximum(cos, 0.0))
    return lit / ch.col(np.maximum(dist, light.radius) ** 2)


@_light_irradiance.register
def _(
    light: PointLight | DirectionalLight, b: Bake, scene: Scene, face: BakedFace, p: np.ndarray, n: np.ndarray
) -> np.ndarray:
    """Exact, with one shadow ray per point."""
    return punctual_irradiance(scene, light, p, n, b.channels)


def _irradiance(b: Bake, scene: Scene, face: BakedFace, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """E_direct + E_env + E_ind (interpolated) at points p on one face, whose lit side has normals n.

    E_direct is evaluated at the points: sphere lights with the bake's visibility interpolated, point and
    directional lights exactly, with one shadow ray per point.
    """
    e = interpolate(b, face, face.environment + face.indirect, p)
    for light in scene.lights:
        e += _light_irradiance(light, b, scene, face, p, n)
    return e


@dataclass(frozen=True)
class _Hits:
    """Points ``p`` (N, 3) on one reflecting ``face``, seen along unit rays ``d`` (N, 3); ``n``: its lit side's normals."""

    b: Bake
    scene: Scene
    face: BakedFace
    p: np.ndarray
    d: np.ndarray
    n: np.ndarray
    bounces: int


#: ``_reflect(material, hits)``: the radiance a reflecting face of that material sends back along −d.
_reflect = dispatch(TIER, owner=1)


@_reflect.register
def _(mat: Diffuse, h: _Hits) -> np.ndarray:
    """ρ/π · E, ρ the check under each point (per channel)."""
    albedo = shape_bake(h.face.obj).albedo_at(h.face, h.p, h.b.settings)
    return albedo / math.pi * _irradiance(h.b, h.scene, h.face, h.p, h.n)


@_reflect.register
def _(mat: Plastic, h: _Hits) -> np.ndarray:
    """The coat's mirror reflection plus the base (:func:`_plastic`)."""
    e = _irradiance(h.b, h.scene, h.face, h.p, h.n)
    return _plastic(h.b, h.scene, mat, h.p, h.d, h.n, e, h.bounces)


def shade(
    b: Bake,
    scene: Scene,
    ids: np.ndarray,
    points: np.ndarray,
    dirs: np.ndarray,
    bounces: int = 2,
    reflected: Bake | None = None,
) -> np.ndarray:
    """Radiance leaving each hit point towards −``dirs`` (N,), or (N, C) in a colour bake's channels; ``ids`` 0
    means the ray escaped.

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
    out = np.empty(b.channels.shape(len(ids)))
    out[~m] = _shade(b, scene, ids[~m], points[~m], dirs[~m], bounces)
    out[m] = _shade(reflected, reflected_scene(scene), ids[m], points[m], dirs[m], bounces)
    return out


def _shade(b: Bake, scene: Scene, ids: np.ndarray, points: np.ndarray, dirs: np.ndarray, bounces: int) -> np.ndarray:
    """:func:`shade` of a scene whose reflected lighting (if any) is ignored."""
    ch = b.channels
    env = scene.environment.radiance if scene.environment is not None else 0.0
    out = np.full(len(ids), float(env)) if ch.grey else np.full(ch.shape(len(ids)), ch.emission(env))
    for k in np.unique(ids[ids > 0]):
        m = np.nonzero(ids == k)[0]
        out[m] = _shade_object(b, scene, int(k), points[m], dirs[m], bounces)
    return out


def _shade_object(b: Bake, scene: Scene, k: int, p: np.ndarray, d: np.ndarray, bounces: int) -> np.ndarray:
    """Radiance leaving points p of object ``k`` along −d, each shaded on the face its ray sees."""
    obj = scene.objects[k - 1]
    faces = b.faces_of(k)
    front = shape_bake(obj).front(obj, d)
    if front is None:
        sides = [(faces[0], np.ones(len(p), dtype=bool), False)]
    else:
        sides = [(faces[0], front, False), (faces[1], ~front, True)]
    n = surface_normals(scene, np.full(len(p), k), p)
    out = np.zeros(b.channels.shape(len(p)))
    for face, sel, back in sides:
        if not sel.any() or face.kind == "black":
            continue
        if face.kind == "emitter":
            out[sel] = face.albedo[0]
            continue
        nn = -n[sel] if back else n[sel]
        out[sel] = _reflect(obj.material, _Hits(b, scene, face, p[sel], d[sel], nn, bounces))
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
    ch = b.channels
    eta = mat.eta
    cos_o = np.clip(-np.einsum("ij,ij->i", d, n), 0.0, 1.0)
    f = fresnel(cos_o, eta)
    # (1 − F(θ_i)) averaged over the cosine-weighted incident hemisphere is (1 − F_dr,ext)
    base = plastic_base_factor(mat, ch) * ch.col(1.0 - f) * e / math.pi
    if bounces <= 0:
        return base
    r = d - 2.0 * np.einsum("ij,ij->i", d, n)[:, None] * n
    origin = p + ray_eps(scene) * n
    hid, t = intersect(scene, origin, r)
    hit = origin + np.where(np.isfinite(t), t, 0.0)[:, None] * r
    return ch.col(f) * _shade(b, scene, hid, hit, r, bounces - 1) + base
