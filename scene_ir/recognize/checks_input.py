"""Checks of what a foreign file says, made by the readers before the recognition sees it.

A reader (glTF, USD) walks its own format and calls these on each value it takes: a number that must be
finite and in a range, an index into a list of the file, an array of finite values, indices below a vertex
count, a transform, scene-ir's own ``scene_ir`` record. Each problem is a :class:`~scene_ir.errors.SceneError`
whose one line names the file's object (``where``, e.g. ``accessors[2]``, ``prim </World/floor>``) and field
(e.g. ``count 40 needs 480 bytes, buffer view 1 has 96``), so that no broken file reaches the recognition.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import SceneError

__all__ = [
    "check_matrix",
    "check_meta",
    "finite_array",
    "index",
    "indices_below",
    "integer",
    "number",
    "numbers",
]


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def number(
    value: Any,
    where: str,
    field: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """``value`` as a finite float in [lo, hi] (an open end where ``lo_open``/``hi_open``), else SceneError.

    ``where`` names the file's object, ``field`` the value's name in it (units are the file's).
    """
    if not _is_real(value) or not math.isfinite(float(value)):
        raise SceneError(where, f"{field} {_show(value)} is not a finite number")
    x = float(value)
    low = lo is not None and (x <= lo if lo_open else x < lo)
    high = hi is not None and (x >= hi if hi_open else x > hi)
    if low or high:
        left = "(" if lo_open else "["
        right = ")" if hi_open or hi is None else "]"
        span = f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"
        raise SceneError(where, f"{field} {x:g} is not in {span}")
    return x


def numbers(value: Any, n: int, where: str, field: str) -> tuple[float, ...]:
    """A list of exactly ``n`` finite numbers, as floats."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise SceneError(where, f"{field} {_show(value)} is not a list of {n} numbers")
    return tuple(number(v, where, f"{field}[{i}]") for i, v in enumerate(value))


def integer(value: Any, where: str, field: str, *, lo: int = 0, hi: int | None = None) -> int:
    """An integer in [lo, hi] (a float or a bool is not one)."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise SceneError(where, f"{field} {_show(value)} is not an integer")
    if value < lo or (hi is not None and value > hi):
        raise SceneError(where, f"{field} {int(value)} is not in [{lo}, {'inf' if hi is None else hi}]")
    return int(value)


def index(value: Any, n: int, where: str, field: str, what: str) -> int:
    """An index into the file's list ``what`` of ``n`` entries (e.g. ``what="accessors"``)."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
        raise SceneError(where, f"{field} {_show(value)} is not an index")
    if not 0 <= value < n:
        raise SceneError(where, f"{field} {int(value)} is out of range: the file has {n} {what}")
    return int(value)


#: Largest magnitude a value read from a file may have. Beyond it the recognizer's float64 arithmetic
#: (differences, squared lengths, welding keys) overflows; no stimulus scene comes near it.
MAX_MAGNITUDE = 1e30


def finite_array(arr: np.ndarray, where: str, field: str) -> np.ndarray:
    """``arr`` when every value is finite and at most :data:`MAX_MAGNITUDE`; else SceneError naming how many are not."""
    bad = ~np.isfinite(arr)
    if bad.any():
        raise SceneError(where, f"{field} has {int(bad.sum())} NaN or infinite values")
    huge = np.abs(arr) > MAX_MAGNITUDE
    if huge.any():
        raise SceneError(where, f"{field} has {int(huge.sum())} values beyond ±{MAX_MAGNITUDE:g}")
    return arr


def indices_below(idx: np.ndarray, n: int, where: str, field: str) -> np.ndarray:
    """``idx`` when every index is in [0, n) (vertex indices against the vertex count)."""
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        bad = int(idx.max()) if idx.max() >= n else int(idx.min())
        raise SceneError(where, f"{field} has index {bad}, the mesh has {n} vertices")
    return idx


def check_matrix(m: np.ndarray, where: str, field: str = "transform") -> np.ndarray:
    """A 4×4 transform that is finite and whose linear part maps no axis to zero (a camera, a light, a mesh)."""
    finite_array(m, where, field)
    norms = np.linalg.norm(m[:3, :3], axis=0)
    if not np.all(norms > 0) or not np.all(np.isfinite(norms)):
        raise SceneError(where, f"{field} is degenerate (an axis scaled to zero or beyond float range)")
    return m


def _meta_camera(cam: Any, where: str) -> None:
    if not isinstance(cam, dict):
        raise SceneError(where, f"camera {_show(cam)} is not a record")
    for key in ("width", "height"):
        if key in cam:
            integer(cam[key], where, f"camera.{key}", lo=1)
    if "up" in cam:
        numbers(cam["up"], 3, where, "camera.up")
    if cam.get("fov_axis") not in (None, "x", "y"):
        raise SceneError(where, f"camera.fov_axis {_show(cam['fov_axis'])} is not 'x' or 'y'")
    if "target_distance" in cam:
        number(cam["target_distance"], where, "camera.target_distance", lo=0.0, lo_open=True)
    if "shift_x" in cam:
        number(cam["shift_x"], where, "camera.shift_x")
    if cam.get("stereo") is not None and not isinstance(cam["stereo"], dict):
        raise SceneError(where, f"camera.stereo {_show(cam['stereo'])} is not a record")


def check_meta(meta: Any, where: str) -> dict:
    """scene-ir's own record of a file it wrote (``extras.scene_ir``, ``scene_ir:meta``): the fields the
    recognition reads have their types; the record itself, as a dict."""
    if not isinstance(meta, dict):
        raise SceneError(where, f"{_show(meta)} is not a record")
    if "camera" in meta:
        _meta_camera(meta["camera"], where)
    env = meta.get("environment")
    if env is not None:
        if not isinstance(env, dict):
            raise SceneError(where, f"environment {_show(env)} is not a record")
        if not isinstance(env.get("radiance"), dict):  # a colour is the IR's own record, validated by the IR
            number(env.get("radiance"), where, "environment.radiance", lo=0.0)
    if "render" in meta and not isinstance(meta["render"], dict):
        raise SceneError(where, f"render {_show(meta['render'])} is not a record")
    if "name" in meta and not isinstance(meta["name"], str):
        raise SceneError(where, f"name {_show(meta['name'])} is not a string")
    return meta
