"""The bake's data: its settings, the baked faces and the bake of one scene (units: scene radiance, irradiance = radiance × sr)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..ir import Rectangle, Sphere, SphereLight
from .channels import MONO, BakeChannels

__all__ = ["Bake", "BakeSettings", "BakedFace", "FaceKind"]


@dataclass(frozen=True)
class BakeSettings:
    """Resolution of the bake (the defaults are the preview's, measured in docs/hard_cases.md)."""

    subdiv: int = 4  # sub-quads per bake cell edge (shadow-edge resolution: bake cell size / subdiv)
    light_samples: int = 48  # points on each light's cone for per-vertex visibility
    hemi_samples: int = 96  # cosine-weighted directions for environment visibility and the gather
    gather_per_check: int = 2  # gather patches per bake cell edge (a bake cell: a check or part of one)
    sphere_segments: tuple[int, int] = (48, 24)  # UV-sphere tessellation (longitude, latitude)
    sphere_points: int = 32  # gather points per sphere
    # Final gather at the vertices of bake cells whose gather patches disagree by more than this
    # fraction of their largest value (0: never): where an occluder's shadow edge crosses a cell.
    refine: float = 0.3


class FaceKind(StrEnum):
    """What a baked face is, for the bake's solve and for a viewer (the viewer contract's face kinds).

    A member equals its string value (``FaceKind.PLASTIC == "plastic"``), so code comparing strings works.
    """

    DIFFUSE = "diffuse"  # Lambertian reflector (an object's front, or both sides when two-sided)
    PLASTIC = "plastic"  # a plastic sphere: its diffuse base is baked; the coat's mirror reflection is not
    EMITTER = "emitter"  # a sphere light's surface (``albedo`` holds its emitted radiance)
    BLACK = "black"  # the back of a one-sided rectangle: emits and reflects nothing


@dataclass
class BakedFace:
    """One drawable face: vertices, normals, triangles, albedo and the light arriving at each vertex.

    ``kind`` is a :class:`FaceKind` (a string of one of its values is converted; any other raises
    ``ValueError``): diffuse, plastic, emitter (``albedo`` then holds the emitted radiance) or black (the
    back of a one-sided rectangle).
    """

    obj: Rectangle | Sphere | SphereLight
    index: int  # object id (1-based)
    kind: FaceKind
    positions: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    triangles: np.ndarray  # (M, 3) uint32, counter-clockwise seen from the normal's side
    albedo: np.ndarray  # (N,) or (N, C) diffuse reflectance (plastic: its base), or radiance for emitters
    local: np.ndarray | None = None  # (N, 2) rectangle (s, t) of each vertex
    probes: np.ndarray | None = None  # (N, 3) where each vertex's lighting is evaluated
    grid: tuple[int, int] | None = None  # rectangles: (rows, cols) of the bake grid (:mod:`.resolution`)
    visibility: dict[str, np.ndarray] = field(default_factory=dict)
    direct: np.ndarray | None = None  # (N,) or (N, C) irradiance from the lights
    environment: np.ndarray | None = None  # (N,) or (N, C) irradiance from the environment
    indirect: np.ndarray | None = None  # (N,) or (N, C) irradiance from other surfaces

    def __post_init__(self) -> None:
        self.kind = FaceKind(self.kind)  # call sites pass plain strings; an unknown one raises ValueError
        if self.grid is not None:  # a cached bake gives an array
            self.grid = (int(self.grid[0]), int(self.grid[1]))

    @property
    def incident(self) -> np.ndarray:
        """Mean radiance arriving from everything but the lights: (environment + indirect) / π."""
        return (self.environment + self.indirect) / math.pi

    @property
    def radiance(self) -> np.ndarray:
        """Outgoing radiance of the diffuse part: ρ/π · (direct + environment + indirect); emitters: L.

        A plastic face's coat reflection is not included (it depends on the view).
        """
        if self.kind == "emitter":
            return self.albedo.copy()
        if self.kind == "black":
            return np.zeros(np.shape(self.albedo))
        return self.albedo / math.pi * (self.direct + self.environment + self.indirect)


@dataclass
class Bake:
    """The bake of one scene: a face list (rectangles give a front and a back face), its settings and time (s).

    ``channels``: what its per-vertex arrays hold (:mod:`.channels`): grey (N,) or colour (N, C).
    """

    faces: list[BakedFace]
    settings: BakeSettings
    time_s: float
    channels: BakeChannels = MONO

    def faces_of(self, index: int) -> list[BakedFace]:
        """The faces of object ``index`` (1-based): [front, back] for a rectangle, [face] for a sphere."""
        return [f for f in self.faces if f.index == index]
