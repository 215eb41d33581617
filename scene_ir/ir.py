"""The renderer-neutral scene description (the IR).

Conventions, for every class here:

* Lengths are in *scene units* (the Snyder room is 5 units wide); the frame is
  right-handed with +y up; a camera looks along ``target - origin``.
* Reflectances are *linear* albedos in [0, 1]; radiances are *linear*
  luminance-like values (W·sr⁻¹·m⁻² up to one common scale factor). Nothing in
  the IR is gamma-encoded: sRGB happens only when an 8-bit PNG is written.
* The scene is grey: reflectance and radiance are scalars, not colours.
* Angles are in degrees.

Every object is an immutable (frozen) pydantic model, validated when it is
built. Bad values raise :class:`scene_ir.errors.SceneError` whose message
names the object and the field, e.g.
``rectangle 'floor': u and v are not perpendicular (u·v = 0.3)``.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from .errors import SceneError
from .tol import tol

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "ROLES",
    "Camera",
    "Diffuse",
    "DirectionalLight",
    "Light",
    "Plastic",
    "PointLight",
    "Rectangle",
    "RenderHints",
    "Scene",
    "Sphere",
    "SphereLight",
    "UniformEnvironment",
    "replace",
]

FORMAT_NAME = "scene-ir"
FORMAT_VERSION = 1

#: Roles an object may carry; regions in reports are grouped by them.
ROLES = ("wall", "standard_patch", "comparison_patch", "sphere", "light")
Role = Literal["wall", "standard_patch", "comparison_patch", "sphere", "light"]

Vec3 = tuple[float, float, float]
Name = Annotated[str, Field(min_length=1, max_length=128, pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$")]


def format_validation_error(exc: ValidationError, data: Any) -> str:
    """Turn the first error of a pydantic ``ValidationError`` into one line.

    ``data`` is the input that was validated; it is walked along the error's
    location to name the objects on the way, so the message reads
    ``shapes[2] rectangle 'floor': center[0]: Input should be a valid number
    (got 'x')``.
    """
    err = exc.errors(include_url=False)[0]
    parts: list[str] = []
    node = data
    path = ""
    for part in err["loc"]:
        if isinstance(part, str) and part in _TYPE_TAGS and isinstance(node, dict) and part not in node:
            continue  # discriminated-union tag that pydantic inserts in the location
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, (list, tuple)) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        else:
            node = None
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            parts.append(f"{path} {node.get('type', 'object')} '{node['name']}'")
            path = ""
    if path:
        parts.append(path)
    msg = err["msg"]
    if err["type"] not in ("missing", "scene_value", "union_tag_invalid", "model_type", "model_attributes_type"):
        text = repr(err.get("input"))
        msg += f" (got {text[:57] + '...' if len(text) > 60 else text})"
    return ": ".join(parts + [msg])


_TYPE_TAGS = (
    "diffuse",
    "plastic",
    "rectangle",
    "sphere",
    "sphere_light",
    "point_light",
    "directional_light",
    "uniform",
)


class IRModel(BaseModel):
    """Base of every IR value: frozen, no unknown keys, one-line errors."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=False)
    _kind: ClassVar[str] = "object"

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            name = data.get("name")
            label = f"{self._kind} '{name}'" if isinstance(name, str) else self._kind
            raise SceneError(label, format_validation_error(exc, data)) from None

    # Tell pydantic this __init__ only converts errors: nested objects are
    # then validated by pydantic-core directly (strict mode and error
    # locations preserved) instead of through this method.
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]

    @property
    def label(self) -> str:
        """How messages refer to this object, e.g. ``rectangle 'floor'``."""
        name = getattr(self, "name", None)
        return f"{self._kind} '{name}'" if name else self._kind

    @staticmethod
    def _fail(what: str) -> PydanticCustomError:
        # Raised inside validators: pydantic adds the location, and
        # format_validation_error names the object it belongs to.
        return PydanticCustomError("scene_value", "{what}", {"what": what})

    def _finite(self, field: str, value: Any) -> None:
        values = value if isinstance(value, tuple) else (value,)
        for i, x in enumerate(values):
            if not math.isfinite(x):
                idx = f"[{i}]" if isinstance(value, tuple) else ""
                raise self._fail(f"{field}{idx} is not finite ({x})")


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec3) -> float:
    return math.sqrt(_dot(a, a))


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


# --------------------------------------------------------------------------- materials


class Diffuse(IRModel):
    """Lambertian reflector.

    Exactly one of ``reflectance`` (uniform linear albedo) or ``checks`` (a
    check grid) is given. A check grid ``G`` of shape (rows, cols) tiles a
    rectangle: ``G[i, j]`` covers local coordinates
    s ∈ [−1 + 2j/cols, −1 + 2(j+1)/cols] along u and
    t ∈ [−1 + 2i/rows, −1 + 2(i+1)/rows] along v, so row 0 lies at the −v
    edge and column 0 at the −u edge. On a sphere only a uniform reflectance
    is allowed.

    ``two_sided``: reflect on both faces; otherwise the back face is black.
    """

    _kind: ClassVar[str] = "diffuse material"
    type: Literal["diffuse"] = "diffuse"
    reflectance: float | None = Field(None, description="uniform linear albedo in [0, 1]")
    checks: tuple[tuple[float, ...], ...] | None = Field(
        None, description="check grid of linear albedos in [0, 1], rows along v (row 0 at the −v edge)"
    )
    two_sided: bool = False

    @model_validator(mode="after")
    def _check(self) -> Diffuse:
        if (self.reflectance is None) == (self.checks is None):
            raise self._fail("give exactly one of 'reflectance' or 'checks'")
        if self.reflectance is not None:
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
                    if not math.isfinite(x) or not 0.0 <= x <= 1.0:
                        raise self._fail(f"checks[{i}][{j}] must be a finite value in [0, 1] (got {x})")
            if len(rows) == 1 and cols == 1:
                # A 1×1 grid is a uniform reflectance: keep one canonical form so
                # that every format round-trips to the same IR. (Done while the
                # object is being built, before anyone can see it.)
                object.__setattr__(self, "reflectance", rows[0][0])
                object.__setattr__(self, "checks", None)
        return self

    @cached_property
    def grid(self) -> np.ndarray:
        """Reflectance as a read-only float64 array of shape (rows, cols); (1, 1) if uniform."""
        if self.checks is not None:
            arr = np.array(self.checks, dtype=np.float64)
        else:
            arr = np.full((1, 1), self.reflectance, dtype=np.float64)
        arr.setflags(write=False)
        return arr

    @property
    def is_uniform(self) -> bool:
        return self.checks is None


class Plastic(IRModel):
    """Smooth dielectric coating over a diffuse base (Mitsuba's ``plastic``).

    ``int_ior`` / ``ext_ior`` are the refractive indices inside the coating
    and of the surrounding medium (int_ior ≥ ext_ior ≥ 1); ``diffuse_reflectance`` is the linear
    albedo of the base (0 = black, leaving pure Fresnel reflection).
    """

    _kind: ClassVar[str] = "plastic material"
    type: Literal["plastic"] = "plastic"
    diffuse_reflectance: float = 0.0
    int_ior: float = 1.49
    ext_ior: float = 1.000277

    @model_validator(mode="after")
    def _check(self) -> Plastic:
        for f in ("diffuse_reflectance", "int_ior", "ext_ior"):
            self._finite(f, getattr(self, f))
        if not 0.0 <= self.diffuse_reflectance <= 1.0:
            raise self._fail(f"diffuse_reflectance must lie in [0, 1] (got {self.diffuse_reflectance})")
        for f in ("int_ior", "ext_ior"):
            if getattr(self, f) < 1.0:
                raise self._fail(f"{f} must be >= 1 (got {getattr(self, f)})")
        if self.int_ior < self.ext_ior:
            raise self._fail(
                f"int_ior ({self.int_ior}) must be >= ext_ior ({self.ext_ior}): the coating is the denser medium"
            )
        return self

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


class _Named(IRModel):
    name: Name
    role: Role | None = Field(None, description="what the object is in the experiment; used to group regions")


class Rectangle(_Named):
    """Planar rectangle with corners ``center ± u ± v`` (scene units).

    ``u`` and ``v`` are half-edge vectors: perpendicular, non-zero. The front
    face normal is ``normalize(u × v)``. Local coordinates (s, t) ∈ [−1, 1]²
    address the point ``center + s·u + t·v``.
    """

    _kind: ClassVar[str] = "rectangle"
    type: Literal["rectangle"] = "rectangle"
    center: Vec3
    u: Vec3
    v: Vec3
    material: Material

    @model_validator(mode="after")
    def _check(self) -> Rectangle:
        for f in ("center", "u", "v"):
            self._finite(f, getattr(self, f))
        nu, nv = _norm(self.u), _norm(self.v)
        if nu == 0.0:
            raise self._fail("u is the zero vector (zero-area rectangle)")
        if nv == 0.0:
            raise self._fail("v is the zero vector (zero-area rectangle)")
        d = _dot(self.u, self.v)
        if abs(d) > tol.perpendicular * nu * nv:
            raise self._fail(f"u and v are not perpendicular (u·v = {d:.6g})")
        return self

    @property
    def normal(self) -> Vec3:
        """Unit front-face normal, normalize(u × v)."""
        n = _cross(self.u, self.v)
        ln = _norm(n)
        return (n[0] / ln, n[1] / ln, n[2] / ln)

    def point(self, s: float, t: float) -> tuple[float, float, float]:
        """World point at local coordinates (s, t) ∈ [−1, 1]²: center + s·u + t·v."""
        return tuple(c + s * a + t * b for c, a, b in zip(self.center, self.u, self.v, strict=False))  # type: ignore[return-value]

    def cell_center(self, i: int, j: int, rows: int, cols: int) -> tuple[float, float, float]:
        """World centre of check grid cell (row i, column j) of a rows × cols grid."""
        return self.point(-1 + (2 * j + 1) / cols, -1 + (2 * i + 1) / rows)

    @property
    def area(self) -> float:
        """Area in square scene units, 4·|u|·|v|."""
        return 4.0 * _norm(self.u) * _norm(self.v)


class Sphere(_Named):
    """Sphere of ``radius`` (scene units) around ``center``; material uniform."""

    _kind: ClassVar[str] = "sphere"
    type: Literal["sphere"] = "sphere"
    center: Vec3
    radius: float
    material: Material

    @model_validator(mode="after")
    def _check(self) -> Sphere:
        self._finite("center", self.center)
        self._finite("radius", self.radius)
        if self.radius <= 0.0:
            raise self._fail(f"radius must be > 0 (got {self.radius})")
        if isinstance(self.material, Diffuse) and not self.material.is_uniform:
            raise self._fail("material: a check grid needs a rectangle; use a uniform reflectance")
        return self


Shape = Annotated[Rectangle | Sphere, Field(discriminator="type")]


# --------------------------------------------------------------------------- lights


class SphereLight(_Named):
    """Spherical area light: a sphere whose surface emits uniform ``radiance``
    (linear, W·sr⁻¹·m⁻² up to the scene's scale) in every outward direction.
    Its surface reflects nothing. Seen from outside at distance d ≫ radius
    it acts as a point light of intensity π·radius²·radiance."""

    _kind: ClassVar[str] = "sphere light"
    type: Literal["sphere_light"] = "sphere_light"
    role: Role | None = "light"
    center: Vec3
    radius: float
    radiance: float

    @model_validator(mode="after")
    def _check(self) -> SphereLight:
        self._finite("center", self.center)
        self._finite("radius", self.radius)
        self._finite("radiance", self.radiance)
        if self.radius <= 0.0:
            raise self._fail(f"radius must be > 0 (got {self.radius})")
        if self.radiance < 0.0:
            raise self._fail(f"radiance must be >= 0 (got {self.radiance})")
        return self

    @property
    def intensity(self) -> float:
        """Equivalent point-light intensity π·r²·L (W·sr⁻¹ up to the scene's scale)."""
        return math.pi * self.radius**2 * self.radiance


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
    intensity: float

    @model_validator(mode="after")
    def _check(self) -> PointLight:
        self._finite("position", self.position)
        self._finite("intensity", self.intensity)
        if self.intensity < 0.0:
            raise self._fail(f"intensity must be >= 0 (got {self.intensity})")
        return self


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
    irradiance: float

    @model_validator(mode="after")
    def _check(self) -> DirectionalLight:
        self._finite("direction", self.direction)
        self._finite("irradiance", self.irradiance)
        if _norm(self.direction) == 0.0:
            raise self._fail("direction is the zero vector")
        if self.irradiance < 0.0:
            raise self._fail(f"irradiance must be >= 0 (got {self.irradiance})")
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
    radiance: float

    @model_validator(mode="after")
    def _check(self) -> UniformEnvironment:
        self._finite("radiance", self.radiance)
        if self.radiance < 0.0:
            raise self._fail(f"radiance must be >= 0 (got {self.radiance})")
        return self


# --------------------------------------------------------------------------- camera and hints


class Camera(IRModel):
    """Pinhole camera at ``origin`` looking at ``target`` with ``up`` roughly up.

    ``fov_deg`` is the full field of view in degrees, measured along the
    image's horizontal (``fov_axis='x'``) or vertical (``'y'``) axis.
    Image size is ``width`` × ``height`` pixels; pixels are square.
    """

    _kind: ClassVar[str] = "camera"
    origin: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_deg: float = Field(description="full field of view, degrees")
    fov_axis: Literal["x", "y"] = "x"
    width: int = Field(description="pixels")
    height: int = Field(description="pixels")

    MAX_PIXELS: ClassVar[int] = 16384

    @model_validator(mode="after")
    def _check(self) -> Camera:
        for f in ("origin", "target", "up", "fov_deg"):
            self._finite(f, getattr(self, f))
        if not 0.0 < self.fov_deg < 180.0:
            raise self._fail(f"fov_deg must lie in (0, 180) (got {self.fov_deg})")
        for f in ("width", "height"):
            n = getattr(self, f)
            if not 1 <= n <= self.MAX_PIXELS:
                raise self._fail(f"{f} must lie in [1, {self.MAX_PIXELS}] (got {n})")
        d = tuple(t - o for t, o in zip(self.target, self.origin, strict=False))
        if _norm(d) == 0.0:
            raise self._fail("target equals origin (no view direction)")
        nu = _norm(self.up)
        if nu == 0.0:
            raise self._fail("up is the zero vector")
        if _norm(_cross(d, self.up)) <= tol.parallel * _norm(d) * nu:
            raise self._fail("up is parallel to the view direction")
        return self

    @property
    def fov_x_deg(self) -> float:
        """Horizontal full field of view, degrees."""
        if self.fov_axis == "x":
            return self.fov_deg
        return math.degrees(2 * math.atan(math.tan(math.radians(self.fov_deg) / 2) * self.width / self.height))

    @property
    def fov_y_deg(self) -> float:
        """Vertical full field of view, degrees."""
        if self.fov_axis == "y":
            return self.fov_deg
        return math.degrees(2 * math.atan(math.tan(math.radians(self.fov_deg) / 2) * self.height / self.width))

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Orthonormal (right, up, forward) vectors in world space (float64)."""
        fwd = np.subtract(self.target, self.origin, dtype=np.float64)
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, np.asarray(self.up, dtype=np.float64))
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        return right, up, fwd


class RenderHints(IRModel):
    """How the reference should be rendered unless told otherwise.

    ``spp``: samples per pixel; ``max_depth``: longest path in segments
    (−1 = unlimited, as in Mitsuba); ``seed``: base random seed.
    """

    _kind: ClassVar[str] = "render"
    spp: int = 4096
    max_depth: int = -1
    seed: int = 0

    @model_validator(mode="after")
    def _check(self) -> RenderHints:
        if not 1 <= self.spp <= 2**24:
            raise self._fail(f"spp must lie in [1, {2**24}] (got {self.spp})")
        if self.max_depth == 0 or self.max_depth < -1:
            raise self._fail(f"max_depth must be -1 (unlimited) or >= 1 (got {self.max_depth})")
        if not 0 <= self.seed < 2**31:
            raise self._fail(f"seed must lie in [0, 2^31) (got {self.seed})")
        return self


# --------------------------------------------------------------------------- scene


class Scene(IRModel):
    """A complete stimulus scene. Object names are unique across shapes and lights."""

    _kind: ClassVar[str] = "scene"
    format: Literal["scene-ir"] = FORMAT_NAME
    version: Literal[1] = FORMAT_VERSION
    name: Name = "scene"
    shapes: tuple[Shape, ...] = ()
    lights: tuple[Light, ...] = ()
    environment: UniformEnvironment | None = None
    camera: Camera
    render: RenderHints = RenderHints()

    @model_validator(mode="after")
    def _check(self) -> Scene:
        seen: dict[str, str] = {}
        places = [f"shapes[{i}]" for i in range(len(self.shapes))] + [f"lights[{i}]" for i in range(len(self.lights))]
        for place, obj in zip(places, self.objects, strict=False):
            if obj.name in seen:
                raise self._fail(f"{place} {obj.label}: name is used twice (also by {seen[obj.name]})")
            seen[obj.name] = obj.label
        return self

    @property
    def label(self) -> str:
        return f"scene '{self.name}'"

    @property
    def objects(self) -> tuple[Rectangle | Sphere | SphereLight | PointLight | DirectionalLight, ...]:
        """Shapes then lights, in file order: the order of ids in id maps (id = index + 1)."""
        return tuple(self.shapes) + tuple(self.lights)

    def get(self, name: str) -> Rectangle | Sphere | SphereLight:
        """The object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)

    def by_role(self, role: str) -> tuple[Rectangle | Sphere | SphereLight, ...]:
        return tuple(o for o in self.objects if o.role == role)


def replace(obj: IRModel, **changes: Any) -> IRModel:
    """A copy of ``obj`` with ``changes`` applied, validated again."""
    data = {name: getattr(obj, name) for name in type(obj).model_fields}
    data.update(changes)
    return type(obj)(**data)
