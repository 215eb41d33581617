"""What the lab's chromatic stimuli share: the turned test patch, argument checks, ColorChecker spectra, the rig.

Used by :mod:`scene_ir.doerschner2004` and :mod:`scene_ir.boyaci2004`; every value is chosen and explained in
``docs/chromatic.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .box import rotation_matrix
from .colour_room import checker_spectrum
from .errors import SceneError
from .ir import Diffuse, Rectangle, StereoRig

__all__ = [
    "CHECKER",
    "INTEROCULAR",
    "MAX_ORIENTATION",
    "checker_names",
    "checker_reflectance",
    "check_number",
    "check_orientation",
    "rig",
    "turned_patch",
]

#: colour-science's ColorChecker data set the builders draw reflectances from.
CHECKER = "BabelColor Average"
#: Distance between the eyes, scene units (metres): a typical adult's 65 mm, as in the Snyder designs.
INTEROCULAR = 0.065
#: |orientation| must stay below this, degrees: at 90° the patch is edge-on to the room's depth axis.
MAX_ORIENTATION = 90.0


def checker_names() -> tuple[str, ...]:
    """The names of the ColorChecker patches (colour-science's ``SDS_COLOURCHECKERS[CHECKER]``), in its order."""
    from .colour import _colour

    return tuple(_colour().SDS_COLOURCHECKERS[CHECKER])


def checker_reflectance(name: str, where: str) -> dict[str, Any]:
    """The sampled reflectance spectrum of ColorChecker patch ``name`` as an IR value; a one-line
    :class:`SceneError` naming the known patches for an unknown name."""
    if not isinstance(name, str) or name not in checker_names():
        known = ", ".join(repr(n) for n in checker_names())
        raise SceneError(where, f"unknown ColorChecker patch {name!r} (known: {known})")
    return {"spectrum": [list(p) for p in checker_spectrum(name)]}


def check_number(
    where: str,
    what: str,
    value: Any,
    low: float,
    high: float | None = None,
    include_low: bool = False,
    include_high: bool = False,
) -> float:
    """``value`` as a float if it is a finite number above ``low`` (at least, with ``include_low``) and below
    ``high`` (at most, with ``include_high``), else a one-line :class:`SceneError`."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value >= low if include_low else value > low)
    ok = ok and (high is None or (value <= high if include_high else value < high))
    if ok:
        return float(value)
    lo = f"{'>=' if include_low else '>'} {low:g}"
    hi = "" if high is None else f" and {'<=' if include_high else '<'} {high:g}"
    raise SceneError(where, f"{what} must be a finite number {lo}{hi} (got {value!r})")


def check_orientation(where: str, orientation: Any) -> float:
    """The patch's orientation in degrees, strictly between ±:data:`MAX_ORIENTATION`, else a SceneError."""
    return check_number(where, "orientation (degrees)", orientation, -MAX_ORIENTATION, MAX_ORIENTATION)


def turned_patch(
    name: str, center: tuple[float, float, float], half: float, orientation: float, reflectance: Any, role: str
) -> Rectangle:
    """A square patch of side 2·``half`` (scene units) at ``center``, turned ``orientation`` degrees about the
    vertical through its centre.

    At 0° it faces +z (towards the viewer); its front normal is (sin θ, 0, cos θ): positive angles turn it
    towards +x. Its ``u`` edge stays horizontal and its ``v`` edge vertical, so its bottom edge stays level.
    """
    rot = rotation_matrix(orientation)
    u = rot @ np.array([half, 0.0, 0.0])
    return Rectangle(
        name=name,
        role=role,
        center=center,
        u=tuple(0.0 if abs(x) < 1e-15 else float(x) for x in u),
        v=(0.0, half, 0.0),
        material=Diffuse(reflectance=reflectance),
    )


def rig(where: str, interocular: float | None, screen_distance: float | None) -> StereoRig | None:
    """The stereo rig of both values (scene units), None for neither; one alone, or a value <= 0, is a SceneError."""
    if interocular is None and screen_distance is None:
        return None
    if interocular is None or screen_distance is None:
        missing = "interocular" if interocular is None else "screen_distance"
        raise SceneError(where, f"a stereo pair needs both interocular and screen_distance ({missing} not given)")
    return StereoRig(
        interocular=check_number(where, "interocular", interocular, 0.0),
        screen_distance=check_number(where, "screen_distance", screen_distance, 0.0),
    )
