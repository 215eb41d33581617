"""What every USD job shares: the pxr import and constants."""

from __future__ import annotations

from scene_ir.errors import SceneError

#: Focal length written to cameras (tenths of a scene unit); apertures follow from the field of view.
FOCAL_LENGTH = 50.0

#: Longitude x latitude segments of the sphere mesh (as the glTF export's).
SPHERE_SEGMENTS = (64, 32)


def _pxr():
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt
    except ImportError:  # pragma: no cover
        raise SceneError("usd", "usd-core is not installed; run: pip install usd-core") from None
    return Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt
