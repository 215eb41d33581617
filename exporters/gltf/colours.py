"""Colour in the glTF export: baseColorFactor, emissive and ``KHR_lights_punctual`` values of IR colour values.

glTF holds linear Rec. 709 RGB: reflectances as ``baseColorFactor`` (float64 JSON, each channel in [0, 1]) and
lights as intensity × colour with intensity = the largest channel and colour = RGB / intensity, each in [0, 1] as
``KHR_lights_punctual`` and ``emissiveFactor`` require (:func:`scene_ir.colour_io.light_split`). Grey values are
written as before (white colour, the value as intensity). The exact IR value of a coloured one goes to
``extras.scene_ir.value``.
"""

from __future__ import annotations

from typing import Any

from scene_ir.colour import is_grey
from scene_ir.colour_io import light_split, to_json, written_rgb

__all__ = ["base_colour", "emission", "punctual"]


def base_colour(rho: Any) -> list[float]:
    """baseColorFactor of a reflectance: (rho, rho, rho, 1) for grey, its linear Rec. 709 RGB for colour."""
    if is_grey(rho):
        rho = float(rho)
        return [rho, rho, rho, 1.0]
    return [*(float(c) for c in written_rgb(rho, True)), 1.0]


def emission(radiance: Any) -> tuple[float, list[float], dict[str, Any]]:
    """(emissiveStrength, emissiveFactor, material extras) of a sphere light's radiance (nits)."""
    if is_grey(radiance):
        return float(radiance), [1.0, 1.0, 1.0], {}
    strength, colour = light_split(written_rgb(radiance))
    return strength, colour, {"scene_ir": {"value": to_json(radiance)}}


def punctual(name: str, kind: str, value: Any, extras: dict[str, Any]) -> dict[str, Any]:
    """A KHR_lights_punctual light record: white and the value (grey), or intensity x colour of its linear Rec. 709
    RGB, the exact value put in ``extras['value']``."""
    if is_grey(value):
        return {"name": name, "type": kind, "color": [1.0, 1.0, 1.0], "intensity": float(value)}
    intensity, colour = light_split(written_rgb(value))
    extras["value"] = to_json(value)
    return {"name": name, "type": kind, "color": colour, "intensity": intensity}
