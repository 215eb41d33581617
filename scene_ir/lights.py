"""The IR's lights: sphere lights, point lights, directional lights and the uniform environment.

Split out of :mod:`scene_ir.ir`, which re-exports every name here; the IR's
conventions (scene units, linear radiance, degrees) are described there.
A sphere light has a surface (rays hit it; :class:`scene_ir.surfaces.SphereGeometry`
gives it the sphere's ray geometry); point and directional lights have none.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field, model_validator

from .colour import Emission, colour_model, is_grey, scaled_colour
from .irbase import IRModel, Role, Vec3, _Named, _norm, moved_point, replace
from .surfaces import SphereGeometry

__all__ = ["DirectionalLight", "Light", "PointLight", "SphereLight", "UniformEnvironment"]


class SphereLight(_Named, SphereGeometry):
    """Spherical area light: a sphere whose surface emits uniform ``radiance``
    (linear, W·sr⁻¹·m⁻² up to the scene's scale) in every outward direction.
    Its surface reflects nothing. Seen from outside at distance d ≫ radius
    it acts as a point light of intensity π·radius²·radiance."""

    _kind: ClassVar[str] = "sphere light"
    has_surface: ClassVar[bool] = True
    type: Literal["sphere_light"] = "sphere_light"
    role: Role | None = "light"
    center: Vec3
    radius: float
    radiance: Emission = Field(
        description="emitted radiance: a number (grey), RGB or a spectrum scaled to its luminance"
    )

    @property
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its ``radiance`` needs."""
        return colour_model(self.radiance)

    @model_validator(mode="after")
    def _check(self) -> SphereLight:
        fields = ("center", "radius", "radiance") if is_grey(self.radiance) else ("center", "radius")
        problems = [p for f in fields for p in self._not_finite(f, getattr(self, f))]
        if math.isfinite(self.radius) and self.radius <= 0.0:
            problems.append(f"radius must be > 0 (got {self.radius})")
        if is_grey(self.radiance) and math.isfinite(self.radiance) and self.radiance < 0.0:
            problems.append(f"radiance must be >= 0 (got {self.radiance})")
        self._problems(problems)
        return self

    @property
    def intensity(self) -> Any:
        """Equivalent point-light intensity π·r²·L (W·sr⁻¹ up to the scene's scale), in the radiance's form."""
        return scaled_colour(self.radiance, math.pi * self.radius**2)

    def moved(self, offset: Any, scale: float) -> SphereLight:
        """This light under p → (p − offset)·scale: centre moved, radius ×scale, radiance kept."""
        return replace(self, center=moved_point(self.center, offset, scale), radius=self.radius * scale)


class PointLight(_Named):
    """Punctual isotropic light at ``position`` (scene units) of radiant ``intensity``.

    ``intensity`` is in the scene's radiance units × area (per steradian, like glTF's candela): a surface at
    distance d whose normal makes the angle θ with the direction to the light receives the irradiance
    intensity·cosθ/d². It has no surface: nothing sees it, in a mirror or otherwise.
    """

    _kind: ClassVar[str] = "point light"
    type: Literal["point_light"] = "point_light"
    role: Role | None = "light"
    position: Vec3
    intensity: Emission = Field(
        description="radiant intensity: a number (grey), RGB or a spectrum scaled to its luminance"
    )

    @property
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its ``intensity`` needs."""
        return colour_model(self.intensity)

    @model_validator(mode="after")
    def _check(self) -> PointLight:
        grey = is_grey(self.intensity)
        problems = self._not_finite("position", self.position) + (
            self._not_finite("intensity", self.intensity) if grey else []
        )
        if grey and math.isfinite(self.intensity) and self.intensity < 0.0:
            problems.append(f"intensity must be >= 0 (got {self.intensity})")
        self._problems(problems)
        return self

    def moved(self, offset: Any, scale: float) -> PointLight:
        """This light under p → (p − offset)·scale: position moved, intensity ×scale² (its irradiance kept)."""
        return replace(
            self,
            position=moved_point(self.position, offset, scale),
            intensity=scaled_colour(self.intensity, scale * scale),
        )


class DirectionalLight(_Named):
    """Collimated light from infinitely far away, travelling along ``direction`` (any non-zero length).

    ``irradiance`` is in the scene's radiance units × steradian (like glTF's lux): a surface whose normal
    makes the angle θ with ``-direction`` receives irradiance·cosθ where nothing shadows it. It has no
    surface: nothing sees it, in a mirror or otherwise.
    """

    _kind: ClassVar[str] = "directional light"
    type: Literal["directional_light"] = "directional_light"
    role: Role | None = "light"
    direction: Vec3
    irradiance: Emission = Field(
        description="irradiance on a surface facing the light: a number (grey), RGB or a spectrum"
    )

    @property
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its ``irradiance`` needs."""
        return colour_model(self.irradiance)

    @model_validator(mode="after")
    def _check(self) -> DirectionalLight:
        grey = is_grey(self.irradiance)
        problems = self._not_finite("direction", self.direction) + (
            self._not_finite("irradiance", self.irradiance) if grey else []
        )
        if _norm(self.direction) == 0.0:
            problems.append("direction is the zero vector")
        if grey and math.isfinite(self.irradiance) and self.irradiance < 0.0:
            problems.append(f"irradiance must be >= 0 (got {self.irradiance})")
        self._problems(problems)
        return self

    def moved(self, offset: Any, scale: float) -> DirectionalLight:
        """This light under p → (p − offset)·scale: itself (direction and irradiance do not depend on either)."""
        return self

    @property
    def unit_direction(self) -> Vec3:
        """``direction`` normalised: where the light travels to."""
        n = _norm(self.direction)
        return (self.direction[0] / n, self.direction[1] / n, self.direction[2] / n)

    @property
    def rotation_from_minus_z(self) -> tuple[float, float, float, float]:
        """Unit quaternion (x, y, z, w) of a rotation taking (0, 0, −1) onto :attr:`unit_direction`.

        glTF and USD distant lights shine along their local −Z. Built from the half-way rotation, well
        conditioned when the direction lies in the −Z hemisphere; otherwise a half turn about +Y (−Z to +Z)
        is composed with the rotation from +Z. The rotated −Z equals the unit direction to float64 rounding.
        """
        bx, by, bz = self.unit_direction
        q = (by, -bx, 0.0, 1.0 - bz) if bz <= 0.0 else (0.0, 1.0 + bz, -by, -bx)
        n = math.sqrt(sum(c * c for c in q))
        return tuple(c / n + 0.0 for c in q)  # type: ignore[return-value]  # (+ 0.0: no −0.0)


Light = Annotated[SphereLight | PointLight | DirectionalLight, Field(discriminator="type")]


class UniformEnvironment(IRModel):
    """Light arriving from infinitely far away with the same linear
    ``radiance`` from every direction (a constant environment)."""

    _kind: ClassVar[str] = "environment"
    type: Literal["uniform"] = "uniform"
    radiance: Emission = Field(description="radiance from every direction: a number (grey), RGB or a spectrum")

    @property
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its ``radiance`` needs."""
        return colour_model(self.radiance)

    @model_validator(mode="after")
    def _check(self) -> UniformEnvironment:
        if not is_grey(self.radiance):
            return self
        self._finite("radiance", self.radiance)
        if self.radiance < 0.0:
            raise self._fail(f"radiance must be >= 0 (got {self.radiance})")
        return self
