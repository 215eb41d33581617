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
    #: The baked glTF moves each sheet of a two-sided surface this fraction of the scene's diagonal along its own
    #: normal, so that front and back never share a plane (Cycles ignores back-face culling and z-fights them).
    baked_sheet_offset: float = 1e-4
    # ---- importing what other tools write (scene_ir.recognize); their files hold float32 geometry
    #: Vertices closer than this (relative to the mesh's extent) are one vertex (float32 seams: ~6e-8).
    import_weld: float = 1e-7
    #: Two triangles lie in one plane when 1 − n_a·n_b < import_coplanar (1e-8: an angle of 0.008°).
    import_coplanar: float = 1e-8
    #: A planar part's vertices lie within this (relative to its size) of its plane.
    import_planar: float = 1e-6
    #: A rectangle's corner angles are right when |cos| ≤ this (float32 corners: ~1e-7); the shear left is removed.
    import_perpendicular: float = 1e-5
    #: The triangles of a rectangle cover its outline's area to this relative precision (no holes, no overlaps).
    import_area: float = 1e-5
    #: A tessellated sphere's vertices lie on the fitted sphere within this fraction of the radius.
    import_sphere_vertex: float = 1e-5
    #: The facets' solid angles about the centre add up to 4π within this fraction (closed, facing out).
    import_closed: float = 1e-3
    #: Coarsest tessellation read as a sphere: facets at most this fraction of the radius inside it (a cube: 42%).
    import_sphere_facets: float = 0.05
    #: Texture coordinates are one affine map of a rectangle within this (in image widths), and its edges fall on
    #: texel boundaries within this fraction of a texel.
    import_uv: float = 1e-4
    #: A point light at an emissive sphere's centre is that sphere light when its intensity is π r² L within this
    #: (relative; float32 radii); it must sit within this fraction of the radius of the centre.
    import_light_match: float = 1e-4
    #: Colours are grey when their channels agree within this (relative).
    import_grey: float = 1e-6
    #: Guard against division by zero (never a tolerance on a result).
    tiny: float = 1e-300


#: The tolerances in force.
tol = Tolerances()
