"""USD (``.usda`` / ``.usdc`` / ``.usdz``), split by job:

* :mod:`.write`: IR -> stage (:func:`to_usd`, pure) and the file write; its docstring says what is exact;
* :mod:`.read` and :mod:`.shading`: the thin reader (stage, UsdLux lights, cameras; UsdPreviewSurface
  networks) under :mod:`scene_ir.recognize`.
"""

from .common import FOCAL_LENGTH, SPHERE_SEGMENTS
from .read import check_dependencies, from_usd, import_usd, read, source_of
from .write import approximations, to_usd, validate, write

__all__ = [
    "FOCAL_LENGTH",
    "SPHERE_SEGMENTS",
    "approximations",
    "check_dependencies",
    "from_usd",
    "import_usd",
    "source_of",
    "read",
    "to_usd",
    "validate",
    "write",
]
