"""A box as six named rectangles: the cube of Doerschner, Boyaci & Maloney (2004), a room, a pedestal.

No new shape kind: :func:`box` gives :class:`scene_ir.ir.Rectangle` objects, one per face, that every tier and
format already draws. Faces are named ``<name>_<face>`` for the faces of :data:`FACES` (``right`` +x, ``left``
−x, ``top`` +y, ``bottom`` −y, ``front`` +z, ``back`` −z, in the box's own frame, before its rotation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import SceneError
from .ir import Diffuse, Plastic, Rectangle, Role

__all__ = ["FACES", "box", "rotation_matrix"]

#: face -> (unit normal, unit u, unit v) in the box's frame, with u × v = normal (u, v scaled by the half-sizes).
FACES: dict[str, tuple[tuple[int, int, int], tuple[int, int, int], tuple[int, int, int]]] = {
    "right": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "left": ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    "top": ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    "bottom": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    "front": ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    "back": ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
}


def rotation_matrix(rotation_deg: float | Sequence[float]) -> np.ndarray:
    """The 3×3 rotation of ``rotation_deg`` (degrees).

    A number turns about the vertical +y axis (right-handed: +90° takes +z to +x). Three numbers (rx, ry, rz)
    turn about the world's x, then y, then z axis: R = Rz · Ry · Rx.
    """
    angles = (0.0, float(rotation_deg), 0.0) if isinstance(rotation_deg, (int, float)) else tuple(rotation_deg)
    rx, ry, rz = (math.radians(a) for a in angles)
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    mx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    my = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    mz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return mz @ my @ mx


def _vec(a: np.ndarray) -> tuple[float, float, float]:
    """A float triple, −0.0 and rounding dust below 1e-15 made 0 (so an unrotated box has exact axes)."""
    return tuple(0.0 if abs(float(x)) < 1e-15 else float(x) for x in a)  # type: ignore[return-value]


def _check(name: str, center: Sequence[float], size: Sequence[float], rotation_deg, omit: Sequence[str]) -> None:
    where = f"box {name!r}"
    if len(center) != 3 or not all(math.isfinite(float(c)) for c in center):
        raise SceneError(where, f"center must be three finite numbers (got {tuple(center)})")
    if len(size) != 3 or not all(math.isfinite(float(s)) and float(s) > 0.0 for s in size):
        raise SceneError(where, f"size must be three finite numbers > 0 (got {tuple(size)})")
    angles = (rotation_deg,) if isinstance(rotation_deg, (int, float)) else tuple(rotation_deg)
    if len(angles) not in (1, 3) or not all(math.isfinite(float(a)) for a in angles):
        raise SceneError(where, f"rotation_deg must be a finite number or three (got {rotation_deg!r})")
    unknown = [f for f in omit if f not in FACES]
    if unknown:
        raise SceneError(where, f"omit: unknown face {unknown[0]!r} (faces: {', '.join(FACES)})")


def box(
    name: str,
    center: Sequence[float],
    size: Sequence[float],
    rotation_deg: float | Sequence[float] = 0.0,
    material: Diffuse | Plastic | None = None,
    role: Role | None = None,
    inward: bool = False,
    omit: Sequence[str] = (),
    names: Mapping[str, str] | None = None,
) -> list[Rectangle]:
    """The faces of a box, each a rectangle, in the order of :data:`FACES`.

    Parameters
    ----------
    name
        Prefix of the faces' names: ``<name>_right`` … ``<name>_back``.
    center
        The box's centre, scene units.
    size
        Its edge lengths (x, y, z) in its own frame, scene units, each > 0.
    rotation_deg
        Its turn about its centre, degrees (:func:`rotation_matrix`): a number about the vertical, or (rx, ry, rz).
    material
        Every face's material (default: grey diffuse of reflectance 0.5).
    role
        Every face's role (e.g. ``wall``), or None.
    inward
        Normals pointing into the box (a room seen from inside) instead of outward.
    omit
        Faces to leave out (e.g. ``("front",)`` for a room open towards the viewer).
    names
        face -> the full name of that face, instead of ``<name>_<face>`` (e.g. ``{"bottom": "floor"}``).

    Returns
    -------
    list of Rectangle
        One per face not omitted; a face's front normal is the face's outward normal (inward with ``inward``).

    Raises
    ------
    SceneError
        One line for a centre or size that is not three finite numbers (sizes > 0), a bad rotation or an
        unknown face.
    """
    _check(name, center, size, rotation_deg, omit)
    material = Diffuse(reflectance=0.5) if material is None else material
    rot, half = rotation_matrix(rotation_deg), np.asarray(size, dtype=np.float64) / 2.0
    return [
        Rectangle(
            name=(names or {}).get(face, f"{name}_{face}"),
            role=role,
            material=material,
            **_face(np.asarray(center, dtype=np.float64), half, rot, axes, -1.0 if inward else 1.0),
        )
        for face, axes in FACES.items()
        if face not in omit
    ]


def _face(c: np.ndarray, half: np.ndarray, rot: np.ndarray, axes: tuple, sign: float) -> dict[str, Any]:
    """``center``, ``u`` and ``v`` of the face of :data:`FACES` axes ``axes`` (``sign`` −1: normal inward)."""
    n, u, v = (np.asarray(a, dtype=np.float64) for a in axes)
    hu, hv, hn = (float(np.abs(a) @ half) for a in (u, v, n))
    return {"center": _vec(c + rot @ (n * hn)), "u": _vec(rot @ (u * hu * sign)), "v": _vec(rot @ (v * hv))}
