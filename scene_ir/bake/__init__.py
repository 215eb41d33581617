"""The light bake: linear irradiance and outgoing radiance on a tessellation of the IR, with no renderer.

:func:`bake` tessellates every object (rectangles into ``subdiv`` × ``subdiv``
sub-quads per bake cell, each face of a rectangle separately; spheres into UV
spheres; a bake cell is a check cell cut so that no edge exceeds 1/12 of the
scene's size, :mod:`.resolution`) and computes, per vertex, with the analytic ray caster:

* ``visibility[light]``: for a sphere light, the fraction of the light
  sphere's cone the vertex sees unoccluded and above its horizon
  (``light_samples`` fixed directions); for a point or directional light, 0 or 1
  from one shadow ray (towards the point; along −direction to infinity);
* ``direct``: irradiance from the lights, Σ visibility · π r² L cos θ / d² for
  sphere lights (exact where the whole light is visible), visibility · I cos θ / d²
  for point lights and visibility · E cos θ for directional lights (exact);
* ``environment``: irradiance from the uniform environment, π L_env · V, with V
  the cosine-weighted fraction of the hemisphere that escapes the scene;
* ``indirect``: irradiance from light reflected by other surfaces, from a
  diffuse radiosity solve (all bounces) on gather patches
  (``gather_per_check``² per bake cell, ``sphere_points`` per sphere).

Where the gather patches of one bake cell disagree by more than ``refine``
(30%: an occluder's shadow edge crosses the cell, e.g. a patch standing in
front of a wall), the vertices of that cell get a final gather instead: the
solved radiosity seen along ``hemi_samples`` rays from the vertex itself.

Everything is linear, in the scene's radiance units (irradiance = radiance ×
sr). Environment and indirect light are solved on the gather patches and
interpolated to the vertices within each check cell (never across a check
edge, where light can change abruptly: a wall meeting a partition).
Spheres reflect diffusely in the solve (plastic: with albedo F(0) + ρ).

Colour scenes bake in several channels (:mod:`.channels`): linear Rec. 709 R, G, B for an RGB scene,
:data:`SPECTRAL_BANDS` equal bands over 360–830 nm for a spectral one (:mod:`.bands`, where the count is
measured). Every per-vertex array then carries the channels last, (N, C); a grey bake is as it always was.

:func:`radiance_image` looks the bake up at the pixels a camera sees, so that
the bake can be checked against a path tracer without any rasterizer.
:func:`cached_bake` stores a bake on disk by the scene's content hash.

The package's modules, in the order a bake runs: :mod:`.faces` (settings and
data), :mod:`.shapes` (what the bake does per shape and material kind: one
registered strategy per shape kind), :mod:`.tessellation`, :mod:`.visibility` (direct light),
:mod:`.radiosity` (the solve and :func:`bake` itself), :mod:`.lookup`
(interpolation and :func:`radiance_image`) and :mod:`.cache`; sample
patterns in :mod:`.sampling`, interpolation grids in :mod:`.interp`. Everything public is importable from
``scene_ir.bake``.
"""

from __future__ import annotations

from .bands import SPECTRAL_BANDS
from .cache import BAKE_FORMAT, bake_key, cached_bake
from .channels import MONO, BakeChannels, bake_channels
from .faces import Bake, BakedFace, BakeSettings
from .lookup import interpolate, lookup, radiance_image
from .radiosity import bake
from .sampling import fibonacci_sphere
from .tessellation import tessellate
from .visibility import light_visibility, punctual_irradiance, punctual_visibility, ray_eps, visible_fraction

__all__ = [
    "BAKE_FORMAT",
    "MONO",
    "SPECTRAL_BANDS",
    "BakeChannels",
    "bake_channels",
    "BakeSettings",
    "BakedFace",
    "Bake",
    "bake",
    "bake_key",
    "interpolate",
    "lookup",
    "ray_eps",
    "radiance_image",
    "cached_bake",
    "fibonacci_sphere",
    "light_visibility",
    "punctual_irradiance",
    "punctual_visibility",
    "tessellate",
    "visible_fraction",
]
