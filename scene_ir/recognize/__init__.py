"""Recognition: turn what other tools write (triangle meshes, PBR materials, punctual lights) into IR objects.

Renderer- and format-neutral: a reader (``exporters.gltf.read``, ``exporters.usd.read``) describes its file
with the records of :mod:`scene_ir.recognize.source`; :func:`recognize` finds in them

* **rectangles**: planar parts of a mesh whose triangles tile a rectangle exactly (any vertex order, winding,
  index layout or non-uniform scale), one per part (``<node>.<k>`` when a mesh has several, e.g. a box);
* **spheres**: closed, outward tessellations whose vertices lie on a least-squares sphere (UV spheres of any
  segment count, icospheres), the change from facets to the exact sphere recorded;
* **check grids** from textures (cells of k×k equal texels, decoded as the file says) or vertex colours;
* **materials** (:mod:`.materials`), **lights** (point, directional, sphere; a point light inside an
  emissive sphere of matching intensity is that sphere light) and the **camera** (:mod:`.camera`).

Anything else is refused in one line naming the node or prim (:class:`ImportRefused`); every approximation is
recorded in the :class:`ImportReport`. Tolerances are in :mod:`scene_ir.tol` (``import_*``).
"""

from .report import Approximation, ImportRefused, ImportReport, ReportLine
from .scene import recognize
from .source import ImportOptions, SourceCamera, SourceLight, SourceMaterial, SourceMesh, SourceScene, Texture

__all__ = [
    "Approximation",
    "ImportOptions",
    "ImportRefused",
    "ImportReport",
    "ReportLine",
    "SourceCamera",
    "SourceLight",
    "SourceMaterial",
    "SourceMesh",
    "SourceScene",
    "Texture",
    "recognize",
]
