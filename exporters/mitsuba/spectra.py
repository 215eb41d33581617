"""IR colour values as Mitsuba spectra, for the kind of variant that renders them (mono, rgb or spectral).

One function per kind turns an IR colour value (:mod:`scene_ir.colour`) into the plain dict of a Mitsuba
spectrum (:data:`VALUE`):

* **mono**: a grey number v is ``{"type": "rgb", "value": v}`` (as every grey scene has always been);
* **rgb**: a grey reflectance as in mono, a grey light the equal-energy white of its luminance (:data:`LIGHT`); RGB is its three components in linear Rec. 709 (:meth:`RGBReflectance.in_space`,
  an exact 3×3 transform), Mitsuba's rgb variants' working space;
* **spectral**: grey is ``uniform``; a spectrum is a ``regular`` spectrum of its values on
  :data:`scene_ir.colour.GRID_NM` (360–830 nm, 1 nm: Mitsuba's own wavelength range), exactly the values the
  analytic tests integrate; RGB is ``{"type": "rgb"}``, which Mitsuba upsamples to a smooth spectrum
  (Jakob & Hanika 2019; for an emitter, times its D65): an approximation, recorded (:func:`approximations`).

Check grids (:func:`grid_texture`) are bitmaps with nearest filtering: grey cells one channel, raw (in every
kind, a flat spectrum in spectral); RGB cells three channels, raw in rgb (linear Rec. 709), upsampled in
spectral (recorded). A check grid with a spectrum in a cell is refused in one line: a bitmap holds at most
three numbers per cell, and an exact per-cell spectrum would need a texture plugin of our own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from scene_ir.colour import colour_values, is_grey, light_rgb, spectrum_on_grid
from scene_ir.errors import SceneError

__all__ = [
    "KINDS",
    "LIGHT",
    "VALUE",
    "light_values",
    "variant_kind",
    "needed_kind",
    "grid_texture",
    "approximations",
    "regular",
]

#: Kinds of Mitsuba variant, least first: what each holds exactly (grey; + RGB; + spectra).
KINDS = ("mono", "rgb", "spectral")
#: Wavelength range of a ``regular`` spectrum, nm (:data:`scene_ir.colour.GRID_NM`'s ends).
NM_MIN, NM_MAX = 360.0, 830.0
#: Mitsuba's RGB-to-spectrum upsampling, as the sidecar records it.
UPSAMPLED = "RGB upsampled to a spectrum by Mitsuba (Jakob & Hanika 2019; an emitter's also times D65)"


def variant_kind(variant: str) -> str:
    """``mono``, ``rgb`` or ``spectral``: what a Mitsuba variant name renders."""
    return "mono" if "_mono" in variant else "spectral" if "_spectral" in variant else "rgb"


def needed_kind(model: str, channels: str) -> str:
    """The least kind that renders a scene of colour ``model`` in ``channels`` exactly (or as near as Mitsuba can).

    A grey scene is mono in every channel set (its XYZ, RGB and LMS are Y times the equal-energy white's);
    an RGB scene is rgb, but spectral for LMS (cone responses need a spectrum: Mitsuba upsamples the RGB); a
    scene with a spectrum is spectral.
    """
    if model == "rgb" and channels == "LMS":
        return "spectral"
    return model


def regular(values: np.ndarray) -> dict[str, Any]:
    """A ``regular`` Mitsuba spectrum of values on :data:`scene_ir.colour.GRID_NM` (repr: exact float64 text)."""
    return {
        "type": "regular",
        "wavelength_min": NM_MIN,
        "wavelength_max": NM_MAX,
        "values": ", ".join(repr(float(v)) for v in values),
    }


def _mono(value: Any) -> dict[str, Any]:
    if not is_grey(value):  # to_mitsuba_dict picks the kind from the scene: only a caller's mistake gets here
        raise SceneError("mitsuba", f"a mono variant holds grey values only (got {type(value).__name__})")
    return {"type": "rgb", "value": float(value)}


def _rgb(value: Any) -> dict[str, Any]:
    if is_grey(value):
        return {"type": "rgb", "value": float(value)}
    if value.model != "rgb":
        raise SceneError("mitsuba", "an rgb variant cannot hold a spectrum: render it in a spectral variant")
    return {"type": "rgb", "value": [float(c) for c in value.in_space("linear-rec709")]}


def _spectral(value: Any) -> dict[str, Any]:
    if is_grey(value):
        return {"type": "uniform", "value": float(value)}
    if value.model == "rgb":
        return {"type": "rgb", "value": [float(c) for c in value.in_space("linear-rec709")]}
    return regular(spectrum_on_grid(value))


def _rgb_light(value: Any) -> dict[str, Any]:
    if not is_grey(value):
        return _rgb(value)
    return {"type": "rgb", "value": [float(c) for c in light_rgb(value)]}


#: kind -> the function from an IR colour value (a reflectance) to its Mitsuba spectrum dict.
VALUE: dict[str, Callable[[Any], dict[str, Any]]] = {"mono": _mono, "rgb": _rgb, "spectral": _spectral}
#: kind -> the same for a light's value. It differs from :data:`VALUE` in one place: a grey light in an rgb
#: variant is the equal-energy white of its luminance (a number is a flat spectrum, for light as in the spectral
#: variant's ``uniform``), not the RGB space's white (v, v, v), so that an RGB scene's grey lamps have the same
#: colour whichever variant renders it.
LIGHT: dict[str, Callable[[Any], dict[str, Any]]] = {"mono": _mono, "rgb": _rgb_light, "spectral": _spectral}


def light_values(kind: str, scene_model: str) -> Callable[[Any], dict[str, Any]]:
    """The function from a light's value to its Mitsuba spectrum in a ``kind`` variant, for a scene of colour model
    ``scene_model``. A grey scene's lights stay as they have always been in every variant (an rgb variant gives
    them as (v, v, v), Mitsuba's luminance of which is v exactly: a grey scene's luminance is the same in mono and
    rgb, bit for bit); a scene with colour gets :data:`LIGHT`."""
    return VALUE[kind] if scene_model == "mono" else LIGHT[kind]


def grid_texture(mat: Any, kind: str) -> dict[str, Any]:
    """The ``bitmap`` texture of a check grid (its array in ``"bitmap"``) in a ``kind`` variant.

    Bitmap row 0 maps to uv v in [0, 1/rows): the rectangle's −v edge, which is where the IR puts grid row 0.
    """
    tex: dict[str, Any] = {"type": "bitmap", "filter_type": "nearest", "wrap_mode": "clamp", "raw": True}
    if mat.is_grey:
        tex["bitmap"] = np.ascontiguousarray(mat.grid, dtype=np.float32)
        return tex
    cells = [v for row in mat.values for v in row]
    if any(not is_grey(v) and v.model == "spectral" for v in cells):
        raise SceneError(
            mat.label if hasattr(mat, "label") else "check grid",
            "has a spectrum in a check cell; the Mitsuba reference renders grey or RGB check grids "
            "(a bitmap holds three numbers per cell): give the cells RGB values",
        )
    rgb = [[(float(v),) * 3 if is_grey(v) else tuple(v.in_space("linear-rec709")) for v in row] for row in mat.values]
    tex["bitmap"] = np.ascontiguousarray(rgb, dtype=np.float32)
    if kind == "spectral":
        tex["raw"] = False  # Mitsuba's spectral upsampling of each cell (recorded)
    return tex


def approximations(scene: Any, kind: str, channels: str) -> list[str]:
    """What the render of ``scene`` in a ``kind`` variant approximates, one line each (empty: exact)."""
    out: list[str] = []
    if kind == "spectral":
        for label, path, value in colour_values(scene):
            if value.model == "rgb":
                out.append(f"{label or 'scene'}: {path}: {UPSAMPLED}")
    if scene.colour_model == "rgb" and channels == "LMS":
        out.append("LMS of an RGB scene: rendered spectral from Mitsuba's upsampled RGB (not the RGB's own cones)")
    return out
