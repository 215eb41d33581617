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

__all__ = ["Camera", "RenderHints"]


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
