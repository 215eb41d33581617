"""The bake's resolution on a surface: its physical size, not only its check grid.

A rectangle's *bake grid* refines every check cell into k_v × k_u equal bake cells, the fewest for which no
bake cell edge is longer than the scene's bake length L = :data:`CELL_FRACTION` × the bounding-box diagonal
of the scene's surfaces (scene units; the camera and point or directional lights do not count, so a bake does
not depend on the view). Each bake cell then gets what a check cell had before: ``subdiv``² sub-quads with
vertices of their own, ``gather_per_check``² gather patches and its own refinement test. Albedo stays the
material's own check cell's.

Why 1/12 of the diagonal (measured at 128² against 1024-spp references): on the Snyder room's geometry with
uniform walls (diagonal 12.2, so L = 1.02) the walls read +57% with the check grid alone; at 1/8, 1/12 and 1/16
the walls read +1.2%, +0.7% and −0.1%, the worst wall +2.3%, +1.2% and −2.2%, the standard patch +4.9%, +2.1% and
+3.0% (RGB; the grey twin alike). 1/12 is the coarsest with every wall within 1.5%, and the default Snyder room
(diagonal ≈ 12.6, checks of 0.5 and patches of 0.75) keeps its grid, so its bake is bit-identical.
"""

from __future__ import annotations

import math

import numpy as np

from ..ir import Rectangle, Scene
from ..raycast import has_surface

__all__ = ["CELL_FRACTION", "bake_length", "check_of", "rect_grid"]

#: A bake cell's edge is at most this fraction of the diagonal of the scene's surfaces' bounding box.
CELL_FRACTION = 1.0 / 12.0


def bake_length(scene: Scene) -> float:
    """The longest bake cell edge L the scene allows (scene units): :data:`CELL_FRACTION` × the diagonal of the
    bounding box of its surfaces' corners (inf for a scene without surfaces)."""
    corners = [o.corners for o in scene.objects if has_surface(o)]
    if not corners:
        return math.inf
    p = np.concatenate(corners)
    return CELL_FRACTION * float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def rect_grid(obj: Rectangle, length: float) -> tuple[int, int]:
    """(rows, cols) of a rectangle's bake grid: each check cell cut into the fewest equal parts along u and v
    whose edges are at most ``length`` (scene units; inf: the check grid itself)."""
    rows, cols = obj.material.cells
    f = obj.frame
    if not math.isfinite(length) or length <= 0:
        return rows, cols
    k_u = max(1, math.ceil(2 * math.sqrt(f.uu) / cols / length * (1 - 1e-9)))
    k_v = max(1, math.ceil(2 * math.sqrt(f.vv) / rows / length * (1 - 1e-9)))
    return rows * k_v, cols * k_u


def check_of(cells: np.ndarray, grid: tuple[int, int], checks: tuple[int, int]) -> np.ndarray:
    """Check cell (row · cols + col of the material's grid ``checks``) of flat bake-grid cell indices ``cells``."""
    (rows_b, cols_b), (rows, cols) = grid, checks
    i, j = np.divmod(np.asarray(cells), cols_b)
    return (i // (rows_b // rows)) * cols + j // (cols_b // cols)
