"""glTF 2.0 (``.glb`` / ``.gltf``): IR -> document, document -> IR.

Exactness:

* Rectangles are unit squares ([−1, 1]² in z = 0) placed by a node ``matrix``
  whose columns are u, v, normalize(u × v) and the centre: JSON numbers, so
  the IR's float64 geometry is kept exactly.
* Check reflectances are per-vertex ``COLOR_0`` (linear float32, one quad per
  check) — glTF's base-colour textures are 8-bit sRGB and could not hold
  k/255 linear values exactly. Uniform reflectances are ``baseColorFactor``
  (float64 JSON).
* Spheres and sphere lights share one unit UV-sphere mesh, placed by node
  ``translation`` (centre) and ``scale`` (radius): exact values, tessellated
  surface (the error is recorded).

The document, its buffers, accessors and the GLB container are pygltflib
objects (:func:`to_gltf_document` is the pure IR -> ``pygltflib.GLTF2``
step). What glTF cannot express goes to ``extras.scene_ir`` and is listed in the
document's approximations record (``extras.scene_ir.approximations``),
which the CLI prints.
"""

from .baked import baked_approximations, sheet_offset, to_gltf_baked, write_baked
from .common import SPHERE_SEGMENTS
from .container import accessor, decode, encode_glb, encode_gltf
from .read import from_gltf, import_gltf, read, source_of
from .write import approximations, to_gltf, to_gltf_document, write

__all__ = [
    "SPHERE_SEGMENTS",
    "approximations",
    "baked_approximations",
    "accessor",
    "decode",
    "encode_glb",
    "encode_gltf",
    "from_gltf",
    "import_gltf",
    "source_of",
    "read",
    "sheet_offset",
    "to_gltf",
    "to_gltf_baked",
    "to_gltf_document",
    "write",
    "write_baked",
]
