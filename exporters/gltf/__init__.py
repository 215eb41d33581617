"""glTF 2.0 (``.glb`` / ``.gltf``), as trimesh's ``exchange/`` splits a format by job:

* :mod:`.write`: IR -> document (:func:`to_gltf_document`, pure) and the file write; its docstring says what
  is exact and what the approximations record lists;
* :mod:`.baked`: the core light bake as unlit vertex radiance, for any glTF viewer;
* :mod:`.container`: GLB / self-contained ``.gltf`` bytes and decoding them (buffers beside the file only);
* :mod:`.read`: the thin reader under :mod:`scene_ir.recognize`.
"""

from .baked import baked_approximations, baked_rgb, colour_entry, light_rgb_of, sheet_offset, to_gltf_baked, write_baked
from .common import SPHERE_SEGMENTS
from .container import accessor, decode, encode_glb, encode_gltf
from .read import from_gltf, import_gltf, read, source_of
from .write import approximations, to_gltf, to_gltf_document, write

__all__ = [
    "SPHERE_SEGMENTS",
    "approximations",
    "baked_approximations",
    "baked_rgb",
    "colour_entry",
    "light_rgb_of",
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
