"""Every numerical tolerance of the core, in one documented place (trimesh's ``tol`` is the model).

Use ``from scene_ir.tol import tol`` and read ``tol.<name>``. Values are
dimensionless unless the name says otherwise; "relative" means relative to the
size of the quantities compared. Renderer-specific constants (Mitsuba's ray
offset, a rasterizer's depth precision) live with their renderer in
``exporters/``, not here.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "tol"]


@dataclass(frozen=True)
class Tolerances:
    """Named tolerances; see the module docstring."""

    #: u ⟂ v for a rectangle: |u·v| ≤ perpendicular·|u||v|. Exact inputs (the Snyder room) give 0;
    #: 1e-9 leaves room for values that went through a float64 rotation.
    perpendicular: float = 1e-9
    #: Two directions count as parallel when |a × b| ≤ parallel·|a||b| (camera up vs view direction;
    #: rectangles' normals in the gap search use 1 − |n_a·n_b| < parallel).
    parallel: float = 1e-9
    #: Rectangle hits are accepted up to this far outside [−1, 1] in local coordinates, so that rays
    #: through a seam where two walls meet hit one of them instead of slipping through the crack.
    edge: float = 1e-9
    #: Exported coordinates smaller than this in magnitude are written as 0 (float noise of exact frames).
    snap_zero: float = 1e-15
    #: A rasterizer's near plane is at least this fraction of its far plane (depth precision).
    near_min_fraction: float = 1e-6
    #: Images are of one aspect ratio when their width/height ratios differ by at most this.
    aspect: float = 1e-9
    #: A value read back from a float64 format (glTF JSON) must agree with the IR's formula this closely.
    readback_f64: float = 1e-9
    #: A value read back from a float32 format (USD attributes) must agree with the IR's formula this closely.
    readback_f32: float = 1e-6
    #: Lighting probes of the light bake sit this fraction of the way from a vertex towards its check cell's
    #: centre, so that a vertex on a seam does not see past the neighbouring surface.
    probe_inset: float = 1e-3
    #: Secondary rays of the light bake start this far (relative to the scene's extent) off the surface.
    ray_offset: float = 1e-6
    #: The bake's radiosity iteration stops when no sample's radiance changes by more than this (relative).
    radiosity: float = 1e-7
    #: Guard against division by zero (never a tolerance on a result).
    tiny: float = 1e-300


#: The tolerances in force.
tol = Tolerances()
