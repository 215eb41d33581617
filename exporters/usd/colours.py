"""Colour in the USD export: display colours, UsdPreviewSurface colours and UsdLux intensity × colour.

USD holds linear Rec. 709 RGB (:mod:`scene_ir.colour_io`): per-cell ``displayColor`` and ``diffuseColor`` (float32),
``emissiveColor`` = the radiance (float32), and UsdLux lights as ``intensity`` × ``color`` with intensity = the
largest channel and colour = RGB / intensity. Grey values are written as before. The exact IR value of a coloured
one is kept in the prim's customData (``scene_ir:value``, ``scene_ir:checks``: JSON strings of the scene file's
records).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from scene_ir.colour import is_grey
from scene_ir.colour_io import light_split, to_json, written_rgb
from scene_ir.ir import Diffuse

__all__ = ["cell_rgb", "exact", "keep_exact", "lux_value", "surface_colour"]


def surface_colour(value: Any, reflectance: bool = False) -> Any:
    """A UsdPreviewSurface colour input: the grey number itself, or its linear Rec. 709 RGB (3-tuple)."""
    return value if is_grey(value) else tuple(float(c) for c in written_rgb(value, reflectance))


def cell_rgb(mat: Diffuse) -> np.ndarray:
    """(rows, cols, 3) linear Rec. 709 RGB of a diffuse material's cells (grey: the value in each channel)."""
    if mat.is_grey:
        return np.repeat(mat.grid[..., None], 3, axis=-1)
    return np.array([[written_rgb(x, True) for x in row] for row in mat.values])


def exact(prim: Any, key: str, value: Any) -> None:
    """The exact IR colour value (a JSON string of its scene-file record) in customData ``scene_ir:<key>``."""
    prim.SetCustomDataByKey(f"scene_ir:{key}", json.dumps(to_json(value)))


def keep_exact(prim: Any, mat: Diffuse) -> None:
    """A coloured diffuse material's exact values: ``scene_ir:value`` (uniform) or ``scene_ir:checks`` (rows)."""
    if mat.is_grey:
        return
    if mat.checks is None:
        exact(prim, "value", mat.reflectance)
    else:
        prim.SetCustomDataByKey("scene_ir:checks", json.dumps([[to_json(x) for x in row] for row in mat.values]))


def lux_value(lt: Any, value: Any) -> tuple[float, list[float] | None]:
    """(intensity, colour) of a light value: grey (value, None), or :func:`~scene_ir.colour_io.light_split` of its
    linear Rec. 709 RGB with the exact value in the light prim's customData ``scene_ir:value``."""
    if is_grey(value):
        return float(value), None
    exact(lt.GetPrim(), "value", value)
    return light_split(written_rgb(value))
