"""USD (``.usda`` / ``.usdc`` / ``.usdz``): IR -> stage, stage -> IR.

Exactness:

* Rectangles are meshes of one quad per check in the unit square
  ([−1, 1]² in z = 0) placed by a double-precision ``xformOp:transform``
  with columns u, v, normalize(u × v) and the centre, so the IR's float64
  geometry is kept exactly. Per-check reflectances are uniform (per-face)
  ``primvars:displayColor`` (float32), read by the UsdPreviewSurface through
  a ``UsdPrimvarReader_float3``.
* Spheres are triangle meshes of the unit UV sphere (``SPHERE_SEGMENTS``)
  placed by a double ``xformOp:translate`` (the centre) and a uniform double
  ``xformOp:scale`` (the radius), tagged ``scene_ir:shape = "sphere"``: the
  IR's centre and radius are exact, and consumers that drop the material
  binding of a ``UsdGeom.Sphere`` (Blender) keep it on a mesh. The importer
  also reads ``UsdGeom.Sphere`` prims (files written before).
* Sphere lights are ``UsdLux.SphereLight`` (radius, intensity = radiance,
  exposure 0, normalize off: emitted radiance = intensity); the uniform
  environment is a ``DomeLight`` without a texture, colour (1, 1, 1) authored.
* Matte surfaces have no specular lobe by UsdPreviewSurface's own
  definition: metallic workflow, metallic 0, ``ior`` 1 (normal-incidence
  reflectance ((ior − 1)/(ior + 1))² = 0), ``specularColor`` 0, roughness 1.
* The camera's field of view is set through focal length and apertures
  (float32 attributes).

The approximations record is in the root layer's ``customLayerData``
(``scene_ir:approximations``), with the values USD cannot hold.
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
