"""The bake's tessellation: every surface as drawable faces, from the shape's own mesh (:mod:`.shapes`).

Rectangles are meshed on their bake grid (:mod:`.resolution`). Rectangles and disks give a front and a back face, spheres and sphere lights one; point and directional
lights none.
"""

from __future__ import annotations

from ..ir import Scene
from ..raycast import has_surface
from .channels import MONO, BakeChannels
from .faces import BakedFace, BakeSettings
from .resolution import bake_length
from .shapes import shape_bake

__all__ = ["tessellate"]


def tessellate(scene: Scene, settings: BakeSettings, ch: BakeChannels = MONO) -> list[BakedFace]:
    """Every surface's faces, in scene order (light not yet computed), their values in channels ``ch``;
    point and directional lights have none."""
    faces: list[BakedFace] = []
    length = bake_length(scene)
    for k, obj in enumerate(scene.objects, start=1):
        if has_surface(obj):
            faces.extend(shape_bake(obj).faces(obj, k, settings, ch, length))
    return faces
