"""Direct light in the bake: visibility of every light and the irradiance it gives (scene radiance × sr).

Sphere lights: the fraction of the light's cone each point sees unoccluded
and above its horizon (``light_samples`` fixed directions); point and
directional lights: 0 or 1 from one shadow ray. Secondary rays start
:func:`ray_eps` off the surface they leave.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..ir import DirectionalLight, PointLight, Scene, SphereLight
from ..kinds import dispatch
from ..raycast import has_surface, intersect_bundle, occluded
from ..tol import tol
from .channels import MONO, BakeChannels
from .faces import BakedFace, BakeSettings
from .sampling import tangent_frame
from .shapes import REFLECTING, TIER, shape_bake

__all__ = [
    "light_visibility",
    "punctual_irradiance",
    "punctual_visibility",
    "ray_eps",
    "visible_fraction",
]


def ray_eps(scene: Scene) -> float:
    """How far secondary rays start off a surface: ``tol.ray_offset`` × the largest coordinate of a surface."""
    surfaces = [o for o in scene.objects if has_surface(o)]
    ext = max([np.abs(o.frame.center).max() + shape_bake(o).reach(o) for o in surfaces] + [1.0])
    return tol.ray_offset * ext


def visible_fraction(scene: Scene, p: np.ndarray, n: np.ndarray, light: SphereLight, samples: int) -> np.ndarray:
    """Fraction of the light sphere's visible cap that each point p sees unoccluded and above its horizon.

    ``samples`` fixed directions spread evenly (in solid angle) over the
    cone the sphere subtends from p; 0 inside the light.
    """
    c = light.frame.center
    light_id = scene.objects.index(light) + 1
    origin = p + ray_eps(scene) * n
    w = c - origin
    dist = np.linalg.norm(w, axis=1)
    inside = dist <= light.radius
    w /= np.maximum(dist, tol.tiny)[:, None]
    cos_max = np.sqrt(np.clip(1.0 - (light.radius / np.maximum(dist, light.radius)) ** 2, 0.0, 1.0))
    t1, t2 = tangent_frame(w)
    k = np.arange(samples) + 0.5
    phi = math.pi * (1 + 5**0.5) * k
    cos_t = 1.0 - (k / samples)[None, :] * (1.0 - cos_max[:, None])  # uniform in solid angle over the cap
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    d = (
        sin_t[..., None] * (np.cos(phi)[None, :, None] * t1[:, None] + np.sin(phi)[None, :, None] * t2[:, None])
        + cos_t[..., None] * w[:, None]
    )
    above = np.einsum("nkj,nj->nk", d, n) > 0
    ids, _ = intersect_bundle(scene, origin, d)
    clear = (ids == light_id) & above
    return np.where(inside, 0.0, clear.mean(axis=1))


#: ``_towards(light, p)``: unit direction from each point p (N, 3) to the light, and the distance (inf: directional).
_towards = dispatch(TIER)


@_towards.register
def _(light: DirectionalLight, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = -np.asarray(light.unit_direction, dtype=np.float64)
    return np.tile(w, (len(p), 1)), np.full(len(p), np.inf)


@_towards.register
def _(light: PointLight, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = np.asarray(light.position, dtype=np.float64) - p
    dist = np.linalg.norm(w, axis=1)
    return w / np.maximum(dist, tol.tiny)[:, None], dist


def punctual_visibility(scene: Scene, p: np.ndarray, n: np.ndarray, light: PointLight | DirectionalLight) -> np.ndarray:
    """1 where points p (N, 3) with normals n see the light along one unoccluded shadow ray, else 0.

    The ray leaves p + ε·n (:func:`ray_eps`) towards a point light's position
    (blocked by anything closer than it) or along −direction to infinity for a
    directional light. Points whose horizon hides the light get 0.
    """
    origin = p + ray_eps(scene) * n
    w, dist = _towards(light, origin)
    above = np.einsum("ij,ij->i", w, n) > 0
    return (above & ~occluded(scene, origin, w, dist)).astype(np.float64)


#: ``_visibility(light, scene, p, n, samples)``: what :func:`light_visibility` computes, per light kind.
_visibility = dispatch(TIER)
_visibility.register(SphereLight, lambda light, scene, p, n, samples: visible_fraction(scene, p, n, light, samples))
_visibility.register(
    PointLight | DirectionalLight, lambda light, scene, p, n, samples: punctual_visibility(scene, p, n, light)
)


def light_visibility(scene: Scene, p: np.ndarray, n: np.ndarray, light: Any, samples: int) -> np.ndarray:
    """Visibility of ``light`` from points p (N, 3) with normals n: a fraction (sphere light) or 0/1 (punctual).

    Raises
    ------
    SceneError
        For a light type the bake does not know.
    """
    return _visibility(light, scene, p, n, samples)


#: ``_unshadowed(light, p, n, ch=MONO)``: irradiance (scene radiance × sr) the light gives points p (N, 3) with
#: normals n, ignoring occlusion (cos θ clamped at 0), in channels ``ch``: (N,) grey, (N, C) colour.
_unshadowed = dispatch(TIER)


@_unshadowed.register
def _(light: SphereLight, p: np.ndarray, n: np.ndarray, ch: BakeChannels = MONO) -> np.ndarray:
    """π r² L cos θ / max(d, r)²."""
    d = light.frame.center - p
    dist = np.linalg.norm(d, axis=1)
    cos = np.einsum("ij,ij->i", d / np.maximum(dist, tol.tiny)[:, None], n)
    return ch.emission(light.intensity) * ch.col(np.maximum(cos, 0.0)) / ch.col(np.maximum(dist, light.radius) ** 2)


@_unshadowed.register
def _(light: PointLight, p: np.ndarray, n: np.ndarray, ch: BakeChannels = MONO) -> np.ndarray:
    """I cos θ / d²."""
    w, dist = _towards(light, p)
    cos = np.maximum(np.einsum("ij,ij->i", w, n), 0.0)
    out = np.zeros(ch.shape(len(p)))
    return np.divide(ch.emission(light.intensity) * ch.col(cos), ch.col(dist**2), out=out, where=ch.col(dist > 0))


@_unshadowed.register
def _(light: DirectionalLight, p: np.ndarray, n: np.ndarray, ch: BakeChannels = MONO) -> np.ndarray:
    """E cos θ."""
    w, _ = _towards(light, p)
    return ch.emission(light.irradiance) * ch.col(np.maximum(np.einsum("ij,ij->i", w, n), 0.0))


def punctual_irradiance(
    scene: Scene, light: PointLight | DirectionalLight, p: np.ndarray, n: np.ndarray, ch: BakeChannels = MONO
) -> np.ndarray:
    """Exact direct irradiance of a point (I cos θ / d²) or directional (E cos θ) light with one shadow ray each.

    Parameters
    ----------
    scene
        The scene (occluders).
    light
        The light.
    p, n
        (N, 3) surface points (scene units) and the unit normals of the side that is lit.
    ch
        The channels (:mod:`scene_ir.bake.channels`; grey by default).

    Returns
    -------
    numpy.ndarray
        (N,) irradiance in the scene's radiance units × sr; (N, C) in colour channels.
    """
    return ch.col(punctual_visibility(scene, p, n, light)) * _unshadowed(light, p, n, ch)


def _direct_irradiance(
    scene: Scene, p: np.ndarray, n: np.ndarray, vis: dict[str, np.ndarray], ch: BakeChannels = MONO
) -> np.ndarray:
    """Σ over lights of visibility · unshadowed irradiance (sphere lights as seen whole from outside)."""
    e = np.zeros(ch.shape(len(p)))
    for light in scene.lights:
        e += ch.col(vis[light.name]) * _unshadowed(light, p, n, ch)
    return e


def _light_vertices(scene: Scene, faces: list[BakedFace], settings: BakeSettings, ch: BakeChannels = MONO) -> None:
    """Per-vertex visibility of every light and the direct irradiance it gives."""
    for f in faces:
        if f.kind in REFLECTING:
            probe = f.probes if f.probes is not None else f.positions
            f.visibility = {
                lt.name: light_visibility(scene, probe, f.normals, lt, settings.light_samples) for lt in scene.lights
            }
            f.direct = _direct_irradiance(scene, f.positions, f.normals, f.visibility, ch)
        else:
            f.direct = np.zeros(ch.shape(len(f.positions)))
