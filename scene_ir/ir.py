"""The renderer-neutral scene description (the IR).

Conventions, for every class here:

* Lengths are in *scene units* (the Snyder room is 5 units wide); the frame is
  right-handed with +y up; a camera looks along ``target - origin``.
* Reflectances are *linear* albedos in [0, 1]; radiances are *linear*
  luminance-like values (W·sr⁻¹·m⁻² up to one common scale factor). Nothing in
  the IR is gamma-encoded: sRGB happens only when an 8-bit PNG is written.
* Colour: every reflectance and light value is a grey number, linear RGB in a named space or a
  spectrum (:mod:`scene_ir.colour`, which defines what Y, XYZ and a light's ``luminance`` mean). A
  scene with any colour value is file version 2 and says what it needs in :attr:`Scene.colour_model`.
* Angles are in degrees.

Every object is an immutable (frozen) pydantic model, validated when it is
built. Bad values raise :class:`scene_ir.errors.SceneError` whose message
names the object and the field, e.g.
``rectangle 'floor': u and v are not perpendicular (u·v = 0.3)``.

Materials, shapes and the scene are defined here; the lights in
:mod:`scene_ir.lights`, the camera and render hints in :mod:`scene_ir.camera`
and the model base in :mod:`scene_ir.irbase`. Every one of them is importable
from this module. Shapes and sphere lights carry their own ray geometry
(cached frame, local coordinates, intersection, normals: :mod:`scene_ir.surfaces`).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from .camera import EYES, Camera, RenderHints, StereoRig
from .colour import Reflectance, colour_model, colour_values, is_grey, luminance, scene_colour_model, values_model
from .errors import SceneError
from .irbase import (
    COLOUR_VERSION,
    FORMAT_NAME,
    FORMAT_VERSION,
    ROLES,
    IRModel,
    Name,
    Role,
    Vec3,
    _cross,
    _dot,
    _Named,
    _norm,
    cached,
    format_validation_error,
    moved_point,
    not_supported,
    replace,
    scaled,
)
from .lights import DirectionalLight, Light, PointLight, SphereLight, UniformEnvironment
from .surfaces import DiskGeometry, RectangleGeometry, SphereGeometry
from .tol import tol

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "ROLES",
    "EYES",
    "Camera",
    "Diffuse",
    "DirectionalLight",
    "Disk",
    "IRModel",
    "Light",
    "Name",
    "Plastic",
    "PointLight",
    "Rectangle",
    "ReflectedLighting",
    "RenderHints",
    "Role",
    "Scene",
    "Sphere",
    "SphereLight",
    "StereoRig",
    "UniformEnvironment",
    "Vec3",
    "format_validation_error",
    "not_supported",
    "replace",
]


# --------------------------------------------------------------------------- materials


class Diffuse(IRModel):
    """Lambertian reflector.

    Exactly one of ``reflectance`` (uniform linear albedo) or ``checks`` (a
    check grid) is given. A check grid ``G`` of shape (rows, cols) tiles a
    rectangle: ``G[i, j]`` covers local coordinates
    s ∈ [−1 + 2j/cols, −1 + 2(j+1)/cols] along u and
    t ∈ [−1 + 2i/rows, −1 + 2(i+1)/rows] along v, so row 0 lies at the −v
    edge and column 0 at the −u edge. On a sphere only a uniform reflectance
    is allowed. Each albedo is a grey number, linear RGB or a spectrum
    (:mod:`scene_ir.colour`), every value in [0, 1].

    ``two_sided``: reflect on both faces; otherwise the back face is black.
    """

    _kind: ClassVar[str] = "diffuse material"
    type: Literal["diffuse"] = "diffuse"
    reflectance: Reflectance | None = Field(
        None, description="uniform linear albedo in [0, 1]: a number (grey), RGB or a spectrum"
    )
    checks: tuple[tuple[Reflectance, ...], ...] | None = Field(
        None, description="check grid of linear albedos in [0, 1], rows along v (row 0 at the −v edge)"
    )
    two_sided: bool = False

    @model_validator(mode="after")
    def _check(self) -> Diffuse:
        if (self.reflectance is None) == (self.checks is None):
            raise self._fail("give exactly one of 'reflectance' or 'checks'")
        if self.reflectance is not None:
            if is_grey(self.reflectance):
                self._finite("reflectance", self.reflectance)
                if not 0.0 <= self.reflectance <= 1.0:
                    raise self._fail(f"reflectance must lie in [0, 1] (got {self.reflectance})")
        else:
            rows = self.checks
            if len(rows) == 0 or len(rows[0]) == 0:
                raise self._fail("checks must have at least one row and one column")
            cols = len(rows[0])
            for i, row in enumerate(rows):
                if len(row) != cols:
                    raise self._fail(f"checks row {i} has {len(row)} values, row 0 has {cols}")
                for j, x in enumerate(row):
                    if is_grey(x) and (not math.isfinite(x) or not 0.0 <= x <= 1.0):
                        raise self._fail(f"checks[{i}][{j}] must be a finite value in [0, 1] (got {x})")
            if len(rows) == 1 and cols == 1:
                # A 1×1 grid is a uniform reflectance: keep one canonical form so
                # that every format round-trips to the same IR. (Done while the
                # object is being built, before anyone can see it.)
                object.__setattr__(self, "reflectance", rows[0][0])
                object.__setattr__(self, "checks", None)
        return self

    @property
    def is_grey(self) -> bool:
        """True when every albedo is a plain number."""
        return self.colour_model == "mono"

    @cached
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its albedos need (:func:`scene_ir.colour.values_model`)."""
        return values_model(x for row in self.values for x in row)

    @cached
    def grid(self) -> np.ndarray:
        """Grey reflectance as a read-only float64 array of shape (rows, cols); (1, 1) if uniform.

        Grey materials only: an RGB or spectral material raises a one-line error (a tier that draws
        colour reads :attr:`values`; :attr:`luminance_grid` is the luminous albedo Y of each cell).
        """
        if not self.is_grey:
            raise SceneError(self.label, "has colour; this step reads grey albedos only")
        return self.luminance_grid

    @cached
    def luminance_grid(self) -> np.ndarray:
        """The luminous albedo Y of each cell (its own value for a grey cell), read-only (rows, cols)."""
        arr = np.array([[luminance(x) for x in row] for row in self.values], dtype=np.float64)
        arr.setflags(write=False)
        return arr

    @property
    def values(self) -> tuple[tuple[Any, ...], ...]:
        """The albedo of every cell, rows along v, as given (numbers, RGB or spectra); ((r,),) if uniform."""
        return self.checks if self.checks is not None else ((self.reflectance,),)

    #: No mirror-like (delta) reflection: nothing sees the lamps in it.
    specular: ClassVar[bool] = False

    @property
    def is_uniform(self) -> bool:
        return self.checks is None

    @property
    def cells(self) -> tuple[int, int]:
        """(rows, cols) of the check grid; (1, 1) if uniform."""
        return (len(self.values), len(self.values[0]))


class Plastic(IRModel):
    """Smooth dielectric coating over a diffuse base (Mitsuba's ``plastic``).

    ``int_ior`` / ``ext_ior`` are the refractive indices inside the coating
    and of the surrounding medium (int_ior ≥ ext_ior ≥ 1); ``diffuse_reflectance`` is the linear
    albedo of the base (0 = black, leaving pure Fresnel reflection).
    """

    _kind: ClassVar[str] = "plastic material"
    type: Literal["plastic"] = "plastic"
    diffuse_reflectance: Reflectance = Field(0.0, description="linear albedo of the base: a number, RGB or a spectrum")
    int_ior: float = 1.49
    ext_ior: float = 1.000277

    @model_validator(mode="after")
    def _check(self) -> Plastic:
        grey = is_grey(self.diffuse_reflectance)
        fields = ("diffuse_reflectance", "int_ior", "ext_ior") if grey else ("int_ior", "ext_ior")
        self._problems([p for f in fields for p in self._not_finite(f, getattr(self, f))])
        problems = []
        if grey and not 0.0 <= self.diffuse_reflectance <= 1.0:
            problems.append(f"diffuse_reflectance must lie in [0, 1] (got {self.diffuse_reflectance})")
        low = [f"{f} must be >= 1 (got {getattr(self, f)})" for f in ("int_ior", "ext_ior") if getattr(self, f) < 1.0]
        problems += low
        if not low and self.int_ior < self.ext_ior:
            problems.append(
                f"int_ior ({self.int_ior}) must be >= ext_ior ({self.ext_ior}): the coating is the denser medium"
            )
        self._problems(problems)
        return self

    #: One material over the whole surface: no check grid.
    is_uniform: ClassVar[bool] = True
    #: The coat reflects like a mirror: small lamps show in it.
    specular: ClassVar[bool] = True
    cells: ClassVar[tuple[int, int]] = (1, 1)

    @cached
    def colour_model(self) -> str:
        """'mono', 'rgb' or 'spectral': what its base albedo needs."""
        return colour_model(self.diffuse_reflectance)

    @property
    def eta(self) -> float:
        """Relative index of refraction int_ior / ext_ior."""
        return self.int_ior / self.ext_ior

    @property
    def normal_fresnel(self) -> float:
        """Fresnel reflectance of the coating at normal incidence, ((η−1)/(η+1))²."""
        return ((self.eta - 1.0) / (self.eta + 1.0)) ** 2


Material = Annotated[Diffuse | Plastic, Field(discriminator="type")]


# --------------------------------------------------------------------------- shapes


class Rectangle(_Named, RectangleGeometry):
    """Planar rectangle with corners ``center ± u ± v`` (scene units).

    ``u`` and ``v`` are half-edge vectors: perpendicular, non-zero. The front
    face normal is ``normalize(u × v)``. Local coordinates (s, t) ∈ [−1, 1]²
    address the point ``center + s·u + t·v``.
    """

    _kind: ClassVar[str] = "rectangle"
    has_surface: ClassVar[bool] = True
    type: Literal["rectangle"] = "rectangle"
    center: Vec3
    u: Vec3
    v: Vec3
    material: Material

    @model_validator(mode="after")
    def _check(self) -> Rectangle:
        self._problems([p for f in ("center", "u", "v") for p in self._not_finite(f, getattr(self, f))])
        nu, nv = _norm(self.u), _norm(self.v)
        problems = [f"{f} is the zero vector (zero-area rectangle)" for f, n in (("u", nu), ("v", nv)) if n == 0.0]
        d = _dot(self.u, self.v)
        if not problems and abs(d) > tol.perpendicular * nu * nv:
            problems.append(f"u and v are not perpendicular (u·v = {d:.6g})")
        self._problems(problems)
        return self

    @property
    def normal(self) -> Vec3:
        """Unit front-face normal, normalize(u × v)."""
        n = _cross(self.u, self.v)
        ln = _norm(n)
        return (n[0] / ln, n[1] / ln, n[2] / ln)

    def point(self, s: float, t: float) -> tuple[float, float, float]:
        """World point at local coordinates (s, t) ∈ [−1, 1]²: center + s·u + t·v."""
        x, y, z = self.world(s, t)
        return (float(x), float(y), float(z))

    def cell_center(self, i: int, j: int, rows: int, cols: int) -> tuple[float, float, float]:
        """World centre of check grid cell (row i, column j) of a rows × cols grid."""
        return self.point(-1 + (2 * j + 1) / cols, -1 + (2 * i + 1) / rows)

    @property
    def area(self) -> float:
        """Area in square scene units, 4·|u|·|v|."""
        return 4.0 * _norm(self.u) * _norm(self.v)

    def moved(self, offset: Any, scale: float) -> Rectangle:
        """This rectangle under p → (p − offset)·scale (lengths ×scale)."""
        return replace(
            self, center=moved_point(self.center, offset, scale), u=scaled(self.u, scale), v=scaled(self.v, scale)
        )


class Sphere(_Named, SphereGeometry):
    """Sphere of ``radius`` (scene units) around ``center``; material uniform."""

    _kind: ClassVar[str] = "sphere"
    has_surface: ClassVar[bool] = True
    type: Literal["sphere"] = "sphere"
    center: Vec3
    radius: float
    material: Material

    @model_validator(mode="after")
    def _check(self) -> Sphere:
        problems = self._not_finite("center", self.center) + self._not_finite("radius", self.radius)
        if math.isfinite(self.radius) and self.radius <= 0.0:
            problems.append(f"radius must be > 0 (got {self.radius})")
        if not self.material.is_uniform:
            problems.append("material: a check grid needs a rectangle; use a uniform reflectance")
        self._problems(problems)
        return self

    def moved(self, offset: Any, scale: float) -> Sphere:
        """This sphere under p → (p − offset)·scale (radius ×scale)."""
        return replace(self, center=moved_point(self.center, offset, scale), radius=self.radius * scale)


class Disk(_Named, DiskGeometry):
    """Flat circular patch of ``radius`` (scene units) around ``center``, its front face towards ``normal``.

    ``normal`` may have any non-zero length (it is normalised). Local coordinates (s, t), in units of the
    radius along two in-plane axes (:class:`scene_ir.surfaces.DiskFrame`), address center + r·(s·e1 + t·e2),
    s² + t² ≤ 1. The material is uniform (a check grid needs a rectangle). Mitsuba's ``disk``.
    """

    _kind: ClassVar[str] = "disk"
    has_surface: ClassVar[bool] = True
    type: Literal["disk"] = "disk"
    center: Vec3
    normal: Vec3
    radius: float
    material: Material

    @model_validator(mode="after")
    def _check(self) -> Disk:
        problems = [p for f in ("center", "normal", "radius") for p in self._not_finite(f, getattr(self, f))]
        if _norm(self.normal) == 0.0:
            problems.append("normal is the zero vector")
        if math.isfinite(self.radius) and self.radius <= 0.0:
            problems.append(f"radius must be > 0 (got {self.radius})")
        if not self.material.is_uniform:
            problems.append("material: a check grid needs a rectangle; use a uniform reflectance")
        self._problems(problems)
        return self

    @property
    def unit_normal(self) -> Vec3:
        """``normal`` normalised: the front face's direction."""
        n = self.frame.normal
        return (float(n[0]), float(n[1]), float(n[2]))

    def moved(self, offset: Any, scale: float) -> Disk:
        """This disk under p → (p − offset)·scale (radius ×scale, normal kept)."""
        return replace(self, center=moved_point(self.center, offset, scale), radius=self.radius * scale)


Shape = Annotated[Rectangle | Sphere | Disk, Field(discriminator="type")]


# --------------------------------------------------------------------------- scene


class ReflectedLighting(IRModel):
    """A named alternative light set that some objects show instead of the scene's own lighting.

    A light path whose first surface seen from the eye is one of ``objects`` (shape names) continues
    in the *reflected scene*: the same shapes, lit by ``lights`` and ``environment`` instead of the
    scene's lights and environment. Every other path is unchanged. So those objects (typically the
    specular spheres of a cue-conflict condition) reflect a lighting that nothing else in the image
    shows. ``lights`` are lights as anywhere else (a sphere light is an emitting, occluding sphere in
    the reflected scene only); ``environment`` None means the reflected scene has none.
    """

    _kind: ClassVar[str] = "reflected lighting"
    name: Name
    objects: tuple[Name, ...]
    lights: tuple[Light, ...] = ()
    environment: UniformEnvironment | None = None

    @model_validator(mode="after")
    def _check(self) -> ReflectedLighting:
        problems = [] if self.objects else ["objects is empty: name the shapes that show this lighting"]
        seen: set[str] = set()
        for i, light in enumerate(self.lights):
            if light.name in seen:
                problems.append(f"lights[{i}] {light.label}: name is used twice")
            seen.add(light.name)
        self._problems(problems)
        return self

    @property
    def label(self) -> str:
        return f"reflected lighting '{self.name}'"


class Scene(IRModel):
    """A complete stimulus scene. Object names are unique across shapes and lights."""

    _kind: ClassVar[str] = "scene"
    format: Literal["scene-ir"] = FORMAT_NAME
    version: Literal[1, 2] = Field(
        FORMAT_VERSION, description="1 for a grey scene; 2 when any value is RGB or a spectrum (colour)"
    )
    name: Name = "scene"
    shapes: tuple[Shape, ...] = ()
    lights: tuple[Light, ...] = ()
    environment: UniformEnvironment | None = None
    camera: Camera
    render: RenderHints = RenderHints()
    reflected_lighting: ReflectedLighting | None = None

    @model_validator(mode="after")
    def _check(self) -> Scene:
        problems = []
        seen: dict[str, str] = {}
        places = [f"shapes[{i}]" for i in range(len(self.shapes))] + [f"lights[{i}]" for i in range(len(self.lights))]
        for place, obj in zip(places, self.objects, strict=False):
            if obj.name in seen:
                problems.append(f"{place} {obj.label}: name is used twice (also by {seen[obj.name]})")
            else:
                seen[obj.name] = obj.label
        problems += self._version()
        alt = self.reflected_lighting
        if alt is not None:
            shapes = {s.name for s in self.shapes}
            for i, name in enumerate(alt.objects):
                if name not in shapes:
                    problems.append(f"reflected_lighting.objects[{i}]: no shape is called {name!r}")
            for i, light in enumerate(alt.lights):
                if light.name in seen:
                    problems.append(
                        f"reflected_lighting.lights[{i}] {light.label}: name is used twice (also by {seen[light.name]})"
                    )
        self._problems(problems)
        return self

    def _version(self) -> list[str]:
        """A scene with colour is version 2: set when not given, refused when a file says 1."""
        if self.colour_model == "mono" or self.version == COLOUR_VERSION:
            return []
        if "version" in self.model_fields_set:
            label, path, _ = next(colour_values(self))
            return [
                f"version: {label + ' ' if label else ''}{path} is a colour, which needs version {COLOUR_VERSION} (got {self.version})"
            ]
        object.__setattr__(self, "version", COLOUR_VERSION)  # while being built, before anyone sees it
        return []

    @cached
    def colour_model(self) -> str:
        """What the scene needs: 'mono' (every value a number), 'rgb' (some RGB) or 'spectral' (a spectrum)."""
        return scene_colour_model(self)

    @property
    def label(self) -> str:
        return f"scene '{self.name}'"

    @property
    def objects(self) -> tuple[Rectangle | Sphere | Disk | SphereLight | PointLight | DirectionalLight, ...]:
        """Shapes then lights, in file order: the order of ids in id maps (id = index + 1)."""
        return tuple(self.shapes) + tuple(self.lights)

    def get(self, name: str) -> Rectangle | Sphere | Disk | SphereLight | PointLight | DirectionalLight:
        """The object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)

    def by_role(self, role: str) -> tuple[Rectangle | Sphere | SphereLight, ...]:
        return tuple(o for o in self.objects if o.role == role)
