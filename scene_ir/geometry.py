"""Pure geometry of the IR shared by every exporter: frames and camera matrices (meshes: :mod:`scene_ir.mesh`).

numpy only; no renderer or file format. Conventions: a rectangle's local
frame maps the unit square [−1, 1]² in z = 0 onto center ± u ± v; a camera's
frame looks down −Z with +Y up (glTF, USD, OpenGL).
"""

from __future__ import annotations

import numpy as np

from .errors import SceneError
from .ir import Camera
from .surfaces import grid_cell
from .tol import tol

__all__ = [
    "snapped",
    "camera_matrix",
    "grid_from_cells",
]


def camera_matrix(cam: Camera) -> np.ndarray:
    """4×4 camera-to-world matrix in the glTF/USD/OpenGL convention (looks down −Z, +Y up)."""
    right, up, fwd = cam.basis()
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, -fwd, cam.origin
    return m


def grid_from_cells(points: np.ndarray, centres: np.ndarray, values: np.ndarray, where: str) -> np.ndarray:
    """Rebuild a check grid from a unit-square mesh: ``points`` (local s, t in [−1, 1]), each cell's
    (or triangle's) local ``centres`` and its ``values``. Rows and columns are read off the vertex grid."""
    cols = len(np.unique(np.round(points[:, 0], 5))) - 1
    rows = len(np.unique(np.round(points[:, 1], 5))) - 1
    grid = np.full((rows, cols), np.nan)
    i, j = grid_cell(centres[:, 0], centres[:, 1], rows, cols)
    grid[i, j] = values
    if np.isnan(grid).any():
        raise SceneError(where, "check grid has cells without faces")
    return grid


def snapped(a) -> tuple[float, float, float]:
    """A 3-vector as floats, with float noise around zero (|x| < ``tol.snap_zero``) cleared to 0."""
    return tuple(0.0 if abs(float(x)) < tol.snap_zero else float(x) for x in a)  # type: ignore[return-value]
