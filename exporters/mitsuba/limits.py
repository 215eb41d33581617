"""What this renderer cannot fix, said before a render: gaps under Mitsuba's ray offset, tiny lights, few
batches."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from scene_ir.frame import extent as scene_extent
from scene_ir.frame import smallest_gap
from scene_ir.ir import DirectionalLight, PointLight, Scene, SphereLight
from scene_ir.kinds import dispatch
from scene_ir.tol import tol

__all__ = ["RAY_OFFSET_PER_UNIT", "FLOAT32_CONE_PRECISION", "TINY_LIGHT_NOTICE", "ray_offset", "warn_limits"]

#: Mitsuba 3.9.1 offsets secondary rays by (1 + max|p|) times this along the normal (scene units).
RAY_OFFSET_PER_UNIT = 8.94e-5
#: Relative precision of a float32 solid angle near 1 (Mitsuba samples a sphere light's cone in float32).
FLOAT32_CONE_PRECISION = 1.2e-7
#: Warn about a light whose irradiance float32 cone sampling makes uncertain by more than this (relative).
TINY_LIGHT_NOTICE = 1e-3


def ray_offset(scene: Scene) -> float:
    """Mitsuba 3.9.1's secondary-ray offset at the scene's largest coordinate: (1 + max|p|)·8.94e-5."""
    _, _, biggest = scene_extent(scene)
    return (1.0 + biggest) * RAY_OFFSET_PER_UNIT


def warn_limits(scene: Scene, rscene: Scene, batches: int, notice: Callable[[str], None]) -> None:
    """Notices for what this renderer cannot fix: gaps under its ray offset, tiny lights, few batches."""
    gap = smallest_gap(rscene)
    if gap is not None and gap[0] < ray_offset(rscene):
        notice(
            f"notice: rectangles '{gap[1]}' and '{gap[2]}' are {gap[0]:.3g} apart, less than Mitsuba's ray "
            f"offset ({ray_offset(rscene):.2g}) at these coordinates: light may leak between them "
            "(docs/hard_cases.md)"
        )
    _, diag, _ = scene_extent(scene)
    for light in scene.lights:
        _cone_notice(light, scene, diag, notice)
    spheres_lit = any(lt.has_surface for lt in scene.lights)  # point/directional: no mirror image
    if batches < 16 and spheres_lit and any(o.material.specular for o in scene.shapes):
        notice(
            f"notice: {batches} batches: smooth plastic shapes reflect the small lights, and the rare bright "
            "caustic paths make standard errors from few batches optimistic (docs/hard_cases.md); use 16 or more"
        )


_cone_notice = dispatch("the Mitsuba reference's limits")


@_cone_notice.register
def _(light: PointLight | DirectionalLight, scene: Scene, diag: float, notice: Callable[[str], None]) -> None:
    """Delta lights: no cone to sample."""


@_cone_notice.register
def _(light: SphereLight, scene: Scene, diag: float, notice: Callable[[str], None]) -> None:
    """Mitsuba samples a sphere light's cone in float32: 1 − cos(theta_max) ≈ (r/d)²/2 keeps ~ulp(1)/(that)
    relative precision in the solid angle (measured in tests/hard/test_lights.py); d: the light's distance to
    what the camera looks at."""
    d = min(diag, float(np.linalg.norm(np.subtract(light.center, scene.camera.target))))
    ratio = light.radius / max(d, light.radius)
    err = FLOAT32_CONE_PRECISION / max(ratio**2, tol.tiny)
    if err > TINY_LIGHT_NOTICE:
        notice(
            f"notice: light '{light.name}' subtends only {ratio:.2g} rad from the camera target: Mitsuba's "
            f"float32 cone sampling makes its irradiance uncertain by about {err:.1%}; a larger radius "
            "with the same pi r^2 L gives the same light to far surfaces"
        )
