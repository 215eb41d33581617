"""Colour values in formats that hold linear Rec. 709 RGB only (glTF, USD): what is written, what is read back.

What a file gets for an IR colour value (:func:`written_rgb`):

* a grey number v: (v, v, v), exactly;
* linear RGB: the same colour in linear Rec. 709 (``RGB.in_space``: exact for ``linear-rec709``/``linear-srgb``,
  the exact 3×3 transform for the other spaces, components clipped into range);
* a light spectrum (sampled, blackbody, illuminant): its XYZ through the inverse Rec. 709 matrix,
  ``np.linalg.solve(rgb_to_xyz("linear-rec709"), xyz)`` (exact for the light alone), negative components clipped;
* a reflectance spectrum: its RGB under the equal-energy white divided channel by channel by the RGB of that white,
  so that a flat spectrum v stays (v, v, v) (:mod:`scene_ir.colour_room`), clipped to [0, 1].

Formats bound light colours to [0, 1] (``KHR_lights_punctual``, ``emissiveFactor``), so a light is written as
``intensity`` × ``colour`` with intensity = the largest channel and colour = RGB / intensity (:func:`light_split`).
The exact IR value rides along in the file's extras or customData (:func:`to_json`); a reader takes it back
(:func:`matching`) only where the file's RGB is still what the writer made of it.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from .colour import _RGB, Emission, Reflectance, is_grey, rgb_to_xyz, scene_colour_model, white
from .errors import SceneError
from .records import Approximation
from .tol import tol

__all__ = [
    "colour_approximations",
    "exactly_rgb",
    "from_rgb",
    "light_split",
    "matching",
    "parse",
    "to_json",
    "written_rgb",
]


def rec709(value: Any, reflectance: bool = False) -> np.ndarray:
    """(3,) linear Rec. 709 RGB of a colour value, before clipping (module docstring)."""
    if is_grey(value):
        return np.full(3, float(value))
    if isinstance(value, _RGB):
        return np.asarray(value.in_space("linear-rec709"), dtype=np.float64)
    rgb = np.linalg.solve(rgb_to_xyz("linear-rec709"), value.xyz())
    return rgb / white("RGB") if reflectance else rgb


def written_rgb(value: Any, reflectance: bool = False) -> np.ndarray:
    """(3,) what a file holds for ``value``: :func:`rec709` clipped to [0, 1] (reflectances) or to >= 0 (lights)."""
    rgb = rec709(value, reflectance)
    return np.clip(rgb, 0.0, 1.0 if reflectance else None)


def exactly_rgb(value: Any) -> bool:
    """True when the file's linear Rec. 709 RGB is the IR value itself (a number, or RGB in Rec. 709)."""
    return is_grey(value) or (isinstance(value, _RGB) and value.space in ("linear-rec709", "linear-srgb"))


def to_json(value: Any) -> Any:
    """The IR value as the scene file writes it (a number, or the colour's record)."""
    return float(value) if is_grey(value) else value.model_dump(mode="json", exclude_defaults=False)


@functools.cache
def _adapter(reflectance: bool) -> Any:
    from pydantic import TypeAdapter

    return TypeAdapter(Reflectance if reflectance else Emission)


def parse(data: Any, reflectance: bool = False) -> Any | None:
    """An IR value from its JSON record (a number or a colour record), or None when it is not a valid one."""
    try:
        return _adapter(reflectance).validate_python(data)
    except Exception:  # pydantic's and the IR's own errors: a malformed record is ignored
        return None


def from_rgb(rgb: Any, reflectance: bool = False) -> Any:
    """The IR value of a file's linear Rec. 709 RGB: a grey number when the channels agree (within
    ``tol.import_grey``, so that grey files stay grey), else RGB in ``linear-rec709``."""
    a = np.asarray(rgb, dtype=np.float64).reshape(-1)
    r, g, b = (float(x) for x in (np.repeat(a, 3) if a.size == 1 else a[:3]))
    if max(abs(r - g), abs(g - b)) <= tol.import_grey * max(abs(r), abs(g), abs(b), tol.tiny):
        return r
    try:
        return _adapter(reflectance).validate_python({"rgb": [r, g, b], "space": "linear-rec709"})
    except ValueError as exc:  # pydantic's ValidationError: a negative or non-finite channel
        what = "reflectance" if reflectance else "light value"
        first = [ln.strip() for ln in str(exc).splitlines() if ln.strip()][-1].split(" [type=")[0]
        raise SceneError("colour", f"rgb ({r:g}, {g:g}, {b:g}) is not a valid {what}: {first}") from None


def matching(rgb: Any, exact: Any, reflectance: bool = False) -> Any:
    """The exact IR value a scene-ir writer kept (``exact``, its JSON record) when the file's RGB is still what that
    value is written as (float32 rounding allowed); else :func:`from_rgb` of the file's RGB."""
    value = None if exact is None else parse(exact, reflectance)
    if value is not None:
        want, got = written_rgb(value, reflectance), np.asarray(rgb, dtype=np.float64)[:3]
        if np.abs(want - got).max() <= 1e-6 * max(float(np.abs(want).max()), tol.tiny):
            return value
    return from_rgb(rgb, reflectance)


def light_split(rgb: np.ndarray) -> tuple[float, list[float]]:
    """(intensity, colour) of a light's linear RGB: intensity = the largest channel, colour = RGB / intensity
    (each in [0, 1], as glTF and UsdLux colours are); black is (0, white)."""
    m = float(np.max(rgb))
    if m <= 0.0:
        return 0.0, [1.0, 1.0, 1.0]
    return m, [float(c) / m for c in rgb]


def _clipped(value: Any, reflectance: bool) -> bool:
    rgb = rec709(value, reflectance)
    return bool(np.any(rgb < 0.0) or (reflectance and np.any(rgb > 1.0)))


def colour_approximations(scene: Any, extras: str) -> list[Approximation]:
    """The record's entries for a coloured scene in a format of linear Rec. 709 RGB (none for a grey scene).

    ``extras`` names where the exact values are kept (``extras.scene_ir`` or ``customData``)."""
    if scene_colour_model(scene) == "mono":
        return []
    from .colour import colour_values

    values = [(path, v) for _, path, v in colour_values(scene)]
    refl = [p.startswith("material") for p, _ in values]
    out = [
        Approximation(
            "colour",
            "colour",
            "linear Rec. 709 RGB: reflectances as baseColor/diffuseColor and colour primvars, lights as intensity x "
            "colour with intensity = the largest channel and colour = RGB / intensity (each channel in [0, 1]); "
            f"the exact IR value of every coloured object in {extras}",
            "values exact to float64 in factors and light intensities, float32 in vertex and display colours "
            "(relative error < 6e-8); `scene-ir import` reads the exact values back",
        )
    ]
    spectral = [(p, v, r) for (p, v), r in zip(values, refl, strict=True) if not exactly_rgb(v)]
    if spectral:
        clipped = sum(_clipped(v, r) for _, v, r in spectral)
        kinds = sorted({"spectra" if v.model == "spectral" else f"RGB in {v.space}" for _, v, _ in spectral})
        out.append(
            Approximation(
                "colour-spectra",
                "spectra and other RGB spaces",
                f"{', '.join(kinds)} ({len(spectral)} values) written as their linear Rec. 709 RGB: lights' XYZ through "
                "the inverse Rec. 709 matrix; reflectance spectra under the equal-energy white, divided channel by "
                "channel by that white's RGB (white stays 1, 1, 1); other RGB spaces by the exact 3x3 transform",
                "viewers render RGB: exact for one reflection of an equal-energy light, not for light filtered by "
                "spectral lamps and several coloured surfaces (see the coloured room's measurement)"
                + (f"; {clipped} values outside the Rec. 709 gamut clipped into it" if clipped else "")
                + f"; the exact values in {extras}",
            )
        )
    return out


def luminance_of(rgb: Any) -> float:
    """Y of a linear Rec. 709 RGB."""
    return float(rgb_to_xyz("linear-rec709")[1] @ np.asarray(rgb, dtype=np.float64))


def finite_rgb(rgb: Any) -> bool:
    """True when every channel is a finite number."""
    return all(math.isfinite(float(x)) for x in rgb)
