"""Colour values of the IR: a grey number, linear RGB in a named space, or a spectrum.

Every reflectance, radiance, intensity and irradiance of the IR (check grids included) is one of:

* a **number**: grey, as in every scene before colour (a grey scene renders in Mitsuba's mono variant);
* **linear RGB** ``{"rgb": [r, g, b], "space": "linear-rec709"}`` in a named space (:data:`SPACES`;
  the default is linear Rec. 709 / sRGB primaries with a D65 white);
* a **spectrum**: sampled ``{"spectrum": [[nm, value], ...]}`` over at least 380–780 nm, or, for
  light only, a named one: ``{"blackbody": kelvin}`` or ``{"illuminant": "D65" | "A" | "E"}``.

Conventions (the numbers every tier and test uses):

* **Y is luminance in the scene's units**: a grey value v, the RGB (v, v, v) and a flat spectrum of
  value v all have Y = v. For a spectrum, X, Y, Z = ∫ s(λ)·(x̄, ȳ, z̄)(λ) dλ / ∫ ȳ(λ) dλ with the CIE 1931
  2° observer, on a 1 nm grid over 360–830 nm (:data:`GRID_NM`, the observer's own domain).
* **A light's spectrum is scaled by the light's luminance**: every spectrum on a radiance, intensity or
  irradiance field has a ``luminance`` (default 1) and means ``luminance · s(λ) / Y(s)``; so ``5`` and
  ``{"illuminant": "E", "luminance": 5}`` are the same light. RGB light values are absolute (Y from the
  space's matrix).
* **Reflectance spectra are absolute** albedos in [0, 1] in every band; named spectra are refused there.
* A sampled spectrum is linear between its samples and **constant beyond its ends** (its first and last
  values continue to 360 and 830 nm), so that a flat spectrum over 380–780 nm is exactly flat.

The standard observer, the cone fundamentals, the illuminants and the colour spaces' matrices come from
``colour-science``, imported only when a colour value is evaluated (grey scenes never import it).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, Discriminator, Field, Tag, model_validator

from .errors import SceneError
from .irbase import _TYPE_TAGS, IRModel

__all__ = [
    "CHANNEL_SETS",
    "COLOUR_MODELS",
    "GRID_NM",
    "SPACES",
    "VISIBLE_NM",
    "Blackbody",
    "Emission",
    "Illuminant",
    "Reflectance",
    "RGBEmission",
    "RGBReflectance",
    "SampledEmission",
    "SampledReflectance",
    "check_channels",
    "colour_model",
    "default_channels",
    "colour_values",
    "is_grey",
    "light_rgb",
    "luminance",
    "require_grey",
    "spectrum_on_grid",
    "white",
    "xyz",
]

#: The wavelengths (nm) every spectrum is evaluated on: the CIE 1931 observer's domain, 1 nm apart.
GRID_NM = np.arange(360.0, 831.0, 1.0)
#: The range a sampled spectrum must cover (nm).
VISIBLE_NM = (380.0, 780.0)
#: What a scene needs, in increasing order: Mitsuba's mono, rgb and spectral variants.
COLOUR_MODELS = ("mono", "rgb", "spectral")

#: Named linear RGB spaces → colour-science's colourspace name. All have a D65 white.
SPACES = {
    "linear-rec709": "sRGB",
    "linear-srgb": "sRGB",
    "linear-rec2020": "ITU-R BT.2020",
    "linear-p3-d65": "P3-D65",
}
SpaceName = Literal["linear-rec709", "linear-srgb", "linear-rec2020", "linear-p3-d65"]


def _colour() -> Any:
    try:
        import colour
    except ImportError:  # pragma: no cover - depends on the install
        raise SceneError("colour-science", "not installed; run: pip install colour-science") from None
    return colour


@functools.cache
def cmfs(name: str = "xyz") -> np.ndarray:
    """(len(GRID_NM), 3) colour-matching functions on :data:`GRID_NM`, read-only.

    ``xyz``: the CIE 1931 2° standard observer. ``lms``: the Stockman & Sharpe (2000) 2° cone
    fundamentals (energy, peak 1), zero below their first wavelength (390 nm).
    """
    colour = _colour()
    key = {"xyz": "CIE 1931 2 Degree Standard Observer", "lms": "Stockman & Sharpe 2 Degree Cone Fundamentals"}[name]
    data = colour.MSDS_CMFS[key]
    out = np.stack([np.interp(GRID_NM, data.wavelengths, data.values[:, k], left=0.0, right=0.0) for k in range(3)], 1)
    out = np.nan_to_num(out)
    out.setflags(write=False)
    return out


@functools.cache
def y_integral() -> float:
    """∫ ȳ(λ) dλ on :data:`GRID_NM` (1 nm steps): the divisor that makes a flat spectrum of 1 have Y = 1."""
    return float(cmfs("xyz")[:, 1].sum())


def integrate(values: np.ndarray, name: str = "xyz") -> np.ndarray:
    """Tristimulus values of spectra sampled on :data:`GRID_NM`: Σ s·cmf / Σ ȳ (last axis = wavelength)."""
    return np.asarray(values, dtype=np.float64) @ cmfs(name) / y_integral()


@functools.cache
def rgb_to_xyz(space: str) -> np.ndarray:
    """3×3 matrix from linear RGB in ``space`` to XYZ (Y of white = 1), from the space's primaries and white."""
    colour = _colour()
    cs = colour.RGB_COLOURSPACES[SPACES[space]]
    m = np.asarray(colour.normalised_primary_matrix(cs.primaries, cs.whitepoint), dtype=np.float64)
    m.setflags(write=False)
    return m


# --------------------------------------------------------------------------- the value types


class _Colour(IRModel):
    """A colour value that is not a plain number; see the module docstring."""

    #: The least Mitsuba variant that renders it exactly.
    model: ClassVar[str] = "rgb"
    #: The largest value a component or band may take (1 for reflectances).
    _upper: ClassVar[float | None] = None

    def xyz(self) -> np.ndarray:
        """(X, Y, Z) with Y in the scene's luminance units (module conventions)."""
        raise NotImplementedError

    def _bounded(self, what: str, values: Any) -> list[str]:
        problems = [f"{what}[{i}] is not finite ({x})" for i, x in enumerate(values) if not math.isfinite(x)]
        problems += [f"{what}[{i}] must be >= 0 (got {x})" for i, x in enumerate(values) if x < 0.0]
        if self._upper is not None:
            problems += [
                f"{what}[{i}] must be <= {self._upper:g}: a reflectance above 1 creates light (got {x})"
                for i, x in enumerate(values)
                if x > self._upper
            ]
        return problems


class _RGB(_Colour):
    _kind: ClassVar[str] = "rgb colour"
    rgb: tuple[float, float, float] = Field(description="linear (not gamma-encoded) red, green, blue")
    space: SpaceName = Field("linear-rec709", description="the RGB primaries and white (all D65)")

    @model_validator(mode="after")
    def _check(self) -> _RGB:
        self._problems(self._bounded("rgb", self.rgb))
        return self

    def xyz(self) -> np.ndarray:
        return rgb_to_xyz(self.space) @ np.asarray(self.rgb, dtype=np.float64)

    def in_space(self, space: str = "linear-rec709") -> np.ndarray:
        """The same colour as linear RGB in ``space`` (exact 3×3 transform; may leave [0, 1])."""
        if space == self.space or {space, self.space} == {"linear-rec709", "linear-srgb"}:
            return np.asarray(self.rgb, dtype=np.float64)
        return np.linalg.solve(rgb_to_xyz(space), self.xyz())


class RGBReflectance(_RGB):
    """Linear RGB albedo, each component in [0, 1]."""

    _upper: ClassVar[float | None] = 1.0


class RGBEmission(_RGB):
    """Linear RGB radiance (intensity, irradiance), absolute: Y from the space's matrix."""


class _Spectrum(_Colour):
    model: ClassVar[str] = "spectral"
    #: Emission spectra are normalised to ``luminance``; reflectance spectra are absolute.
    normalised: ClassVar[bool] = True

    def relative(self) -> np.ndarray:
        """The spectrum's shape on :data:`GRID_NM` (not yet scaled)."""
        raise NotImplementedError

    def on_grid(self) -> np.ndarray:
        """The spectrum on :data:`GRID_NM`, in the scene's units (emission scaled to its ``luminance``)."""
        s = self.relative()
        if not self.normalised:
            return s
        y = float(integrate(s)[1])
        return s * (self.luminance / y) if y > 0.0 else s * 0.0

    def xyz(self) -> np.ndarray:
        return integrate(self.on_grid())


class _Sampled(_Spectrum):
    _kind: ClassVar[str] = "sampled spectrum"
    spectrum: tuple[tuple[float, float], ...] = Field(
        description="(wavelength in nm, value) pairs, wavelengths increasing, covering at least 380-780 nm"
    )

    @model_validator(mode="after")
    def _check(self) -> _Sampled:
        nm = [p[0] for p in self.spectrum]
        problems = [f"spectrum[{i}][0] is not finite ({x})" for i, x in enumerate(nm) if not math.isfinite(x)]
        problems += self._bounded("spectrum values", [p[1] for p in self.spectrum])
        if len(nm) < 2:
            problems.append(f"spectrum needs at least 2 (nm, value) samples (got {len(nm)})")
        bad = [i for i in range(1, len(nm)) if not nm[i] > nm[i - 1]]
        if bad:
            problems.append(
                f"spectrum wavelengths must increase (spectrum[{bad[0]}][0] = {nm[bad[0]]} after {nm[bad[0] - 1]})"
            )
        elif len(nm) >= 2 and not problems and (nm[0] > VISIBLE_NM[0] or nm[-1] < VISIBLE_NM[1]):
            problems.append(f"spectrum covers {nm[0]:g}-{nm[-1]:g} nm; it must cover at least 380-780 nm")
        self._problems(problems)
        return self

    def relative(self) -> np.ndarray:
        nm, v = np.asarray(self.spectrum, dtype=np.float64).T
        return np.interp(GRID_NM, nm, v)  # constant beyond the ends


class SampledReflectance(_Sampled):
    """Spectral albedo: (nm, value) pairs, every value in [0, 1]."""

    _upper: ClassVar[float | None] = 1.0
    normalised: ClassVar[bool] = False


class SampledEmission(_Sampled):
    """Spectral light: the shape of (nm, value) pairs, scaled so that its Y is ``luminance``."""

    luminance: float = Field(1.0, description="Y of the light, in the scene's luminance units")

    @model_validator(mode="after")
    def _scale(self) -> SampledEmission:
        self._problems(self._bounded("luminance", [self.luminance]))
        if float(np.asarray(self.spectrum)[:, 1].max()) == 0.0 and self.luminance > 0.0:
            self._problems(["spectrum is zero everywhere, so it cannot be scaled to a luminance > 0"])
        return self


class Blackbody(_Spectrum):
    """Planck's radiator at ``blackbody`` kelvin, scaled so that its Y is ``luminance``."""

    _kind: ClassVar[str] = "blackbody"
    blackbody: float = Field(description="temperature in kelvin, 500-100000")
    luminance: float = Field(1.0, description="Y of the light, in the scene's luminance units")

    @model_validator(mode="after")
    def _check(self) -> Blackbody:
        problems = self._bounded("luminance", [self.luminance])
        if not (math.isfinite(self.blackbody) and 500.0 <= self.blackbody <= 1e5):
            problems.append(f"blackbody must be a temperature in 500-100000 K (got {self.blackbody})")
        self._problems(problems)
        return self

    def relative(self) -> np.ndarray:
        return np.asarray(_colour().colorimetry.planck_law(GRID_NM * 1e-9, self.blackbody), dtype=np.float64)


class Illuminant(_Spectrum):
    """A CIE illuminant (D65, A) or the equal-energy spectrum (E), scaled so that its Y is ``luminance``."""

    _kind: ClassVar[str] = "illuminant"
    illuminant: Literal["D65", "A", "E"]
    luminance: float = Field(1.0, description="Y of the light, in the scene's luminance units")

    @model_validator(mode="after")
    def _check(self) -> Illuminant:
        self._problems(self._bounded("luminance", [self.luminance]))
        return self

    def relative(self) -> np.ndarray:
        if self.illuminant == "E":
            return np.ones_like(GRID_NM)
        sd = _colour().SDS_ILLUMINANTS[self.illuminant]
        return np.interp(GRID_NM, sd.wavelengths, sd.values)


def _form(value: Any) -> str | None:
    """Which colour form a value is (the discriminator of :data:`Reflectance` and :data:`Emission`)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return "grey-value"
    if isinstance(value, BaseModel):
        return _TAGS.get(value._kind)
    if isinstance(value, dict):
        for key in ("rgb", "spectrum", "blackbody", "illuminant"):
            if key in value:
                return _TAGS[key]
    return None


#: The union tags (pydantic puts them in error locations; :func:`scene_ir.irbase._located` leaves them out).
_TAGS = {
    "rgb": "rgb-value",
    "rgb colour": "rgb-value",
    "spectrum": "sampled-spectrum",
    "sampled spectrum": "sampled-spectrum",
    "blackbody": "blackbody-spectrum",
    "illuminant": "named-illuminant",
}
_TYPE_TAGS.update(_TAGS.values(), ["grey-value"])
_FORMS = "a number, {'rgb': [r, g, b]}, {'spectrum': [[nm, value], ...]}"

#: A reflectance: grey albedo in [0, 1], linear RGB or a sampled spectrum (each value in [0, 1]).
Reflectance = Annotated[
    Annotated[float, Tag("grey-value")]
    | Annotated[RGBReflectance, Tag("rgb-value")]
    | Annotated[SampledReflectance, Tag("sampled-spectrum")],
    Discriminator(
        _form,
        custom_error_type="scene_value",
        custom_error_message=f"a reflectance is {_FORMS} (blackbodies and illuminants are lights)",
    ),
]
#: A radiance, intensity or irradiance: grey, linear RGB, or a spectrum scaled to its ``luminance``.
Emission = Annotated[
    Annotated[float, Tag("grey-value")]
    | Annotated[RGBEmission, Tag("rgb-value")]
    | Annotated[SampledEmission, Tag("sampled-spectrum")]
    | Annotated[Blackbody, Tag("blackbody-spectrum")]
    | Annotated[Illuminant, Tag("named-illuminant")],
    Discriminator(
        _form,
        custom_error_type="scene_value",
        custom_error_message=f"a light's value is {_FORMS}, {{'blackbody': K}} or {{'illuminant': 'D65' | 'A' | 'E'}}",
    ),
]


# --------------------------------------------------------------------------- questions about values


def is_grey(value: Any) -> bool:
    """True for a plain number."""
    return not isinstance(value, _Colour)


def colour_model(value: Any) -> str:
    """'mono' for a number, 'rgb' for RGB, 'spectral' for a spectrum."""
    return "mono" if is_grey(value) else value.model


def luminance(value: Any) -> float:
    """Y of any colour value: the luminance of a light, the luminous albedo of a surface (a number is its own Y)."""
    return float(value) if is_grey(value) else float(value.xyz()[1])


def xyz(value: Any) -> np.ndarray:
    """(X, Y, Z) of any colour value; a number v is the equal-energy grey v·(Xₑ, 1, Zₑ)."""
    if is_grey(value):
        return float(value) * integrate(np.ones_like(GRID_NM))
    return value.xyz()


#: Channel sets a render, the preview and the viewer give (``--channels``) → their channels' names: luminance,
#: CIE 1931 XYZ, Stockman & Sharpe 2° cones, linear Rec. 709.
CHANNEL_SETS = {"Y": ("Y",), "XYZ": ("X", "Y", "Z"), "LMS": ("L", "M", "S"), "RGB": ("R", "G", "B")}


def default_channels(model: str) -> str:
    """``Y`` for a grey scene (colour model ``mono``), ``XYZ`` for a colour one."""
    return "Y" if model == "mono" else "XYZ"


def check_channels(channels: str) -> str:
    """``channels`` if it names a channel set, else a one-line error."""
    if channels not in CHANNEL_SETS:
        raise SceneError("channels", f"unknown channel set {channels!r}; choose one of {', '.join(CHANNEL_SETS)}")
    return channels


@functools.cache
def white(channels: str) -> np.ndarray:
    """The equal-energy white of luminance 1 (a flat spectrum of 1) in ``XYZ``, ``RGB`` (Rec. 709) or ``LMS``."""
    flat = np.ones_like(GRID_NM)
    if channels == "LMS":
        return integrate(flat, "lms")
    xyz = integrate(flat, "xyz")
    return np.linalg.solve(rgb_to_xyz("linear-rec709"), xyz) if channels == "RGB" else xyz


def light_rgb(value: Any, space: str = "linear-rec709") -> np.ndarray:
    """Linear RGB in ``space`` of a light value: a grey number v is the equal-energy white of luminance v (a number
    is a flat spectrum, also for light), RGB is converted exactly, a spectrum is its XYZ through the inverse matrix."""
    if isinstance(value, _RGB):
        return value.in_space(space)
    return np.linalg.solve(rgb_to_xyz(space), xyz(value))


def spectrum_on_grid(value: Any) -> np.ndarray:
    """Any number or spectrum on :data:`GRID_NM` in the scene's units; RGB has no single spectrum and is refused."""
    if is_grey(value):
        return np.full(GRID_NM.shape, float(value))
    if isinstance(value, _Spectrum):
        return value.on_grid()
    raise SceneError("colour", "an RGB value has no spectrum of its own (render it in the rgb or spectral variant)")


def colour_values(obj: Any, where: str = "") -> Iterator[tuple[str, str, Any]]:
    """Every non-grey colour value inside an IR object: (label of the object that holds it, field path, value)."""
    if not isinstance(obj, BaseModel):
        return
    label = getattr(obj, "label", "") if getattr(obj, "name", None) else ""
    for name in type(obj).model_fields:
        yield from _values_in(getattr(obj, name), label, f"{where}{name}", where)


def _values_in(value: Any, label: str, path: str, where: str) -> Iterator[tuple[str, str, Any]]:
    if isinstance(value, _Colour):
        yield label, path, value
    elif isinstance(value, BaseModel):
        sub = bool(getattr(value, "name", None))
        inner = colour_values(value, "" if sub else f"{path}.")
        yield from ((lab or label, p, v) for lab, p, v in inner)
    elif isinstance(value, tuple):
        for i, item in enumerate(value):
            yield from _values_in(item, label, f"{path}[{i}]", where)


def values_model(values: Any) -> str:
    """The least of :data:`COLOUR_MODELS` that holds every value of an iterable of colour values (fast for numbers)."""
    best = "mono"
    for v in values:
        if type(v) is not float and isinstance(v, _Colour):
            if v.model == "spectral":
                return "spectral"
            best = "rgb"
    return best


def widest(models: Any) -> str:
    """The widest of some colour models ('mono' < 'rgb' < 'spectral')."""
    return max(models, key=COLOUR_MODELS.index, default="mono")


def scene_colour_model(scene: Any) -> str:
    """The least of :data:`COLOUR_MODELS` that holds every value of ``scene``: mono for a grey scene.

    From each object's own ``colour_model`` (materials, lights, the environment, the reflected lighting), which
    each computes once: a scene is built often (re-framing, ``replace``), and walking every check cell each time
    was most of its cost."""
    alt = scene.reflected_lighting
    parts = [s.material for s in scene.shapes] + list(scene.lights) + [scene.environment]
    if alt is not None:
        parts += list(alt.lights) + [alt.environment]
    return widest(p.colour_model for p in parts if p is not None)


def require_grey(scene: Any, tier: str, does: str = "draws") -> None:
    """Refuse a scene with colour in a tier that handles grey only: one line naming the first coloured field.

    ``tier`` and ``does`` make the sentence, e.g. "the preview" "draws": ``rectangle 'floor':
    material.checks[0][0] is RGB; the preview draws grey scenes only (render colour with scene-ir render)``.
    """
    if getattr(scene, "colour_model", None) == "mono":
        return
    for label, path, value in colour_values(scene):
        kind = "a spectrum" if value.model == "spectral" else "RGB"
        raise SceneError(
            label or getattr(scene, "label", "scene"),
            f"{path} is {kind}; {tier} {does} grey scenes only (render colour with scene-ir render)",
        )


def scaled_colour(value: Any, k: float) -> Any:
    """A light value times ``k`` (k ≥ 0) in the same form: a number or RGB times k, a spectrum's luminance times k."""
    if is_grey(value):
        return value * k
    if isinstance(value, _RGB):
        return value.model_copy(update={"rgb": tuple(c * k for c in value.rgb)})
    return value.model_copy(update={"luminance": value.luminance * k})
