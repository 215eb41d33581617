"""What every glTF job shares: the pygltflib import, component codes, number formatting, mesh resolutions."""

from __future__ import annotations

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.tol import tol

#: UV-sphere tessellation (longitude segments, latitude rings) for spheres and lights.
SPHERE_SEGMENTS = (64, 32)

FLOAT, UINT32 = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def _snap(x: float) -> float:
    """Clear float noise around zero (|x| < tol.snap_zero -> 0)."""
    return 0.0 if abs(x) < tol.snap_zero else float(x)


def _col_major(m: np.ndarray) -> list[float]:
    return [_snap(x) for x in m.T.reshape(-1)]


# --------------------------------------------------------------------------- approximations


def _gltf():
    try:
        import pygltflib
    except ImportError:  # pragma: no cover
        raise SceneError("glTF", "pygltflib is not installed; run: pip install pygltflib") from None
    return pygltflib
