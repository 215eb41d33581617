"""The IR's camera and render hints.

Split out of :mod:`scene_ir.ir`, which re-exports both; the IR's conventions
(scene units, right-handed +y up, degrees) are described there.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from .irbase import IRModel, Vec3, _cross, _norm
from .tol import tol

__all__ = ["Camera", "RenderHints", "StereoRig", "EYES"]

#: The eyes of a stereo rig, in the order they are rendered and written.
EYES = ("left", "right")

_PIXELS = "pixels, in [1, 16384]: a larger image (over 268 million pixels, gigabytes of floats) can only be a mistake"


class StereoRig(IRModel):
    """Two parallel pinhole eyes with off-axis frusta, sharing one zero-disparity (screen) plane.

    ``interocular``: distance between the eyes, scene units; they sit at ∓interocular/2 along the
    camera's right axis (left eye at −). ``screen_distance``: distance from the eyes to the plane of
    zero disparity, along the view direction, scene units. Each eye's image window is shifted
    (:attr:`Camera.shift_x`) so that the screen plane falls on the same pixels in both eyes.
    """

    _kind: ClassVar[str] = "stereo rig"
    interocular: float = Field(
        description="scene units, > 0; at most 4·screen_distance·tan(fov_x/2)·(1 − |shift_x|) of the camera "
        "(beyond, an eye's window is shifted by more than its width, see Camera.shift_x: likely a unit mistake)"
    )
    screen_distance: float = Field(description="scene units, > 0, from the eyes along the view direction")

    @model_validator(mode="after")
    def _check(self) -> StereoRig:
        problems: list[str] = []
        for f in ("interocular", "screen_distance"):
            bad = self._not_finite(f, getattr(self, f))
            if not bad and getattr(self, f) <= 0.0:
                bad = [f"{f} must be > 0 (got {getattr(self, f)})"]
            problems += bad
        self._problems(problems)
        return self


class Camera(IRModel):
    """Pinhole camera at ``origin`` looking at ``target`` with ``up`` roughly up.

    ``fov_deg`` is the full field of view in degrees, measured along the
    image's horizontal (``fov_axis='x'``) or vertical (``'y'``) axis.
    Image size is ``width`` × ``height`` pixels; pixels are square.

    ``shift_x`` shifts the image window (an off-axis frustum) along the camera's right axis, as a
    fraction of the image width: the ray through pixel column c (centre c + 0.5) passes through
    x = (2(c + 0.5)/width − 1 + 2·shift_x)·tan(fov_x/2) on the plane at unit distance, so positive
    values move the window right. It is Mitsuba's ``principal_point_offset_x``.

    ``stereo``: an optional :class:`StereoRig`; :meth:`eye` gives each eye's camera. A camera with a
    rig describes the pair; its own origin is the midpoint between the eyes.
    """

    _kind: ClassVar[str] = "camera"
    origin: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_deg: float = Field(
        description="full field of view, degrees, in (0, 180): a pinhole sees less than a half space",
        json_schema_extra={"exclusiveMinimum": 0, "exclusiveMaximum": 180},
    )
    fov_axis: Literal["x", "y"] = "x"
    width: int = Field(description=_PIXELS, json_schema_extra={"minimum": 1, "maximum": 16384})
    height: int = Field(description=_PIXELS, json_schema_extra={"minimum": 1, "maximum": 16384})
    shift_x: float = Field(
        0.0,
        description="image window shift along the right axis, fraction of the width, in [−1, 1]: at |shift_x| > 1 "
        "the window no longer overlaps the centred one (turn the camera instead); with a stereo rig, each eye's "
        "shifted window too",
        json_schema_extra={"minimum": -1, "maximum": 1},
    )
    stereo: StereoRig | None = None

    MAX_PIXELS: ClassVar[int] = 16384
    #: Largest |shift_x|: the shifted window spans x/tan(fov_x/2) ∈ [−1 + 2·shift_x, 1 + 2·shift_x] on the plane
    #: at unit distance, the centred one [−1, 1]; beyond 1 they do not overlap, and the image shows nothing of
    #: what the camera looks at.
    MAX_SHIFT: ClassVar[float] = 1.0

    @model_validator(mode="after")
    def _check(self) -> Camera:
        problems = [
            p for f in ("origin", "target", "up", "fov_deg", "shift_x") for p in self._not_finite(f, getattr(self, f))
        ]
        if math.isfinite(self.fov_deg) and not 0.0 < self.fov_deg < 180.0:
            problems.append(f"fov_deg must lie in (0, 180) (got {self.fov_deg})")
        for f in ("width", "height"):
            n = getattr(self, f)
            if not 1 <= n <= self.MAX_PIXELS:
                problems.append(f"{f} must lie in [1, {self.MAX_PIXELS}] (got {n})")
        if math.isfinite(self.shift_x) and abs(self.shift_x) > self.MAX_SHIFT:
            problems.append(
                f"shift_x must lie in [-{self.MAX_SHIFT:g}, {self.MAX_SHIFT:g}] (got {self.shift_x}): "
                "beyond, the image window no longer overlaps the centred one"
            )
        if not problems:
            problems = self._view_problems()
        self._problems(problems)
        return self

    def _view_problems(self) -> list[str]:
        """The problems of the view direction, the up vector and the stereo eyes' windows (valid values given)."""
        problems = []
        d = tuple(t - o for t, o in zip(self.target, self.origin, strict=False))
        if _norm(d) == 0.0:
            problems.append("target equals origin (no view direction)")
        nu = _norm(self.up)
        if nu == 0.0:
            problems.append("up is the zero vector")
        elif _norm(d) != 0.0 and _norm(_cross(d, self.up)) <= tol.parallel * _norm(d) * nu:
            problems.append("up is parallel to the view direction")
        if self.stereo is not None:
            eye_shift = abs(self._eye_shift())
            if abs(self.shift_x) + eye_shift > self.MAX_SHIFT:
                problems.append(
                    f"stereo: the eyes' windows are shifted by ±{eye_shift:.6g} of the width (interocular / "
                    f"(4·screen_distance·tan(fov_x/2))), {abs(self.shift_x) + eye_shift:.6g} with shift_x: it must be "
                    f"<= {self.MAX_SHIFT:g}, or an eye's window no longer overlaps its centred one "
                    "(interocular too large for the screen distance?)"
                )
        return problems

    def _eye_shift(self) -> float:
        """The left eye's window shift added to ``shift_x``, fraction of the width (the right eye's is its negative)."""
        assert self.stereo is not None
        tx = math.tan(math.radians(self.fov_x_deg) / 2)
        return 0.5 * self.stereo.interocular / (2.0 * self.stereo.screen_distance * tx)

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

    def eye(self, eye: str) -> Camera:
        """The camera of one eye (``'left'`` or ``'right'``) of this camera's stereo rig, without a rig.

        The eye sits at ∓interocular/2 along the right axis (left at −), looks along the same direction,
        and its window is shifted by ±interocular / (4 · screen_distance · tan(fov_x/2)) of the width
        (left +), so that a point on the screen plane has zero disparity and a point at distance d
        has the disparity (right minus left, pixels) e·(1/Z − 1/d)·(W/2)/tan(fov_x/2).
        """
        if self.stereo is None:
            raise self._fail("has no stereo rig: no eyes to give")
        if eye not in EYES:
            raise self._fail(f"eye must be one of {EYES} (got {eye!r})")
        sign = -1.0 if eye == "left" else 1.0
        right, _, _ = self.basis()
        half = 0.5 * self.stereo.interocular
        offset = sign * half * right
        shift = -sign * self._eye_shift()
        data = {name: getattr(self, name) for name in type(self).model_fields}
        data.update(
            origin=tuple(float(x) for x in np.add(self.origin, offset)),
            target=tuple(float(x) for x in np.add(self.target, offset)),
            shift_x=self.shift_x + shift,
            stereo=None,
        )
        return Camera(**data)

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
    spp: int = Field(
        4096,
        description="samples per pixel, in [1, 2^24]: beyond, a float32 sample count (2^24 + 1 = 2^24) stops counting",
        json_schema_extra={"minimum": 1, "maximum": 2**24},
    )
    max_depth: int = Field(
        -1,
        description="longest path in segments: -1 (unlimited) or in [1, 65536] (a finite limit above that is "
        "unlimited in practice: write -1)",
    )
    seed: int = Field(
        0,
        description="base random seed, in [0, 2^31) (Mitsuba's seeds are 32-bit)",
        json_schema_extra={"minimum": 0, "maximum": 2**31 - 1},
    )

    MAX_SPP: ClassVar[int] = 2**24
    MAX_DEPTH: ClassVar[int] = 2**16

    @model_validator(mode="after")
    def _check(self) -> RenderHints:
        problems = []
        if not 1 <= self.spp <= self.MAX_SPP:
            problems.append(f"spp must lie in [1, {self.MAX_SPP}] (got {self.spp})")
        if self.max_depth == 0 or self.max_depth < -1:
            problems.append(f"max_depth must be -1 (unlimited) or >= 1 (got {self.max_depth})")
        elif self.max_depth > self.MAX_DEPTH:
            problems.append(
                f"max_depth must be -1 (unlimited) or at most {self.MAX_DEPTH} (got {self.max_depth}): "
                "a longer limit changes nothing a render can resolve; write -1"
            )
        if not 0 <= self.seed < 2**31:
            problems.append(f"seed must lie in [0, 2^31) (got {self.seed})")
        self._problems(problems)
        return self
