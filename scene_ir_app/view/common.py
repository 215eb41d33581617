"""What every part of the viewer shares: where its files are, its settings, and which rooms and views it draws."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from scene_ir.errors import SceneError
from scene_ir.ir import EYES, Diffuse, Plastic, Scene, replace
from scene_ir.irbase import not_supported
from scene_ir.kinds import dispatch

#: The page's static files (index.html and its ES modules).
HERE = Path(__file__).resolve().parents[1] / "viewer"
#: The project's pinned Node tools (three, playwright-core, gltf-validator); override with SCENE_IR_NODE_TOOLS.
NODE_TOOLS = Path(os.environ.get("SCENE_IR_NODE_TOOLS", Path(__file__).resolve().parents[2] / "tools" / "node"))
#: The parts of the three package the page imports (GLTFLoader pulls in the two utils).
THREE_FILES = (
    "LICENSE",
    "build/three.module.js",
    "build/three.core.js",
    "examples/jsm/loaders/GLTFLoader.js",
    "examples/jsm/controls/OrbitControls.js",
    "examples/jsm/utils/BufferGeometryUtils.js",
    "examples/jsm/utils/SkeletonUtils.js",
)
CUBE_SIZE = 256  # texels per cube-map face for the sphere reflections
BOUNCES = 2  # mirror bounces between spheres, as the preview traces them
SITE_MARK = "viewer.json"
#: The page's display modes for a camera with a stereo rig (a single camera has only "mono"): the rig's
#: midpoint camera, one eye, both eyes side by side (parallel: left image on the left; cross-eyed: right
#: image on the left) and a red-cyan anaglyph (red = left eye's linear luminance, green = blue = right's).
MODES = ("mono", "left", "right", "side-by-side", "cross-eyed", "anaglyph")
STEREO_DEFAULT_MODE = "side-by-side"


def three_dir() -> Path:
    """The installed ``three`` package the page is served from (a :class:`SceneError` when it is missing)."""
    d = NODE_TOOLS / "node_modules" / "three"
    if not (d / "build" / "three.module.js").is_file():
        raise SceneError("viewer", f"three.js is not installed in {d.parent} (run tools/setup.sh, or npm ci there)")
    return d


def main_room(scene: Scene) -> Scene:
    """The scene whose bake the viewer draws everywhere except on ``reflected_lighting``'s objects.

    That is ``scene`` without its reflected lighting: a light path enters the reflected scene only where the
    eye's first surface is one of the objects, so every other surface's light is the ordinary bake's (and a
    conflict scene shares its bake, and its cache entry, with the veridical one).
    """
    return scene if scene.reflected_lighting is None else replace(scene, reflected_lighting=None)


#: The tier's name in refusals.
TIER = "the viewer"
_coat = dispatch(TIER, owner=1)


@_coat.register
def _(mat: Diffuse, obj: Any) -> None:
    """Matte surfaces of every shape: drawn from the bake."""


@_coat.register
def _(mat: Plastic, obj: Any) -> None:
    """Plastic coats: the page traces them on spheres only (its coat shader intersects the sphere)."""
    if obj.plane() is not None:
        raise not_supported(obj, TIER, kind=mat)


def check_supported(scene: Scene) -> None:
    """Refuse, in one line and before any bake, what the page cannot draw: plastic rectangles and disks, and
    reflected lighting whose two rooms differ in colour model (one grey, one coloured: the page draws one kind).

    An RGB value in a spectral scene is refused by the bake (:func:`scene_ir.bake.bake_channels`).
    """
    for obj in scene.shapes:
        _coat(obj.material, obj)
    if scene.reflected_lighting is not None:
        from scene_ir.views import reflected_scene

        own, alt = main_room(scene).colour_model, reflected_scene(scene).colour_model
        if (own == "mono") != (alt == "mono"):
            raise SceneError(
                scene.reflected_lighting.label,
                f"{TIER} draws both rooms of reflected lighting in one colour model, but the scene's own room is "
                f"{own} and the reflected one {alt} (give both rooms' lights in colour, or both grey)",
            )


def bakes(scene: Scene, cache_dir: str | Path | None) -> tuple[Any, Any | None, dict[str, Any]]:
    """The viewer's light bakes: ``(main, reflected or None, meta)``, from ``cache_dir`` (None: no cache).

    ``main`` bakes :func:`main_room`; ``reflected`` bakes :func:`scene_ir.views.reflected_scene` when the
    scene has reflected lighting. ``meta``: ``bake_cache`` (hit / miss / None) and ``bake_s`` (seconds), plus
    ``reflected_bake_cache`` and ``reflected_bake_s`` for the second bake.
    """
    from scene_ir.views import reflected_scene

    check_supported(scene)

    def one(s: Scene) -> tuple[Any, str | None, float]:
        from scene_ir.bake import bake, cached_bake

        t0 = time.perf_counter()
        if cache_dir is None:
            return bake(s), None, time.perf_counter() - t0
        b, hit = cached_bake(s, cache_dir)
        return b, "hit" if hit else "miss", time.perf_counter() - t0

    main, hit, secs = one(main_room(scene))
    meta: dict[str, Any] = {"bake_cache": hit, "bake_s": secs}
    if scene.reflected_lighting is None:
        return main, None, meta
    alt, hit, secs = one(reflected_scene(scene))
    meta.update(reflected_bake_cache=hit, reflected_bake_s=secs)
    return main, alt, meta


def view_names(scene: Scene) -> tuple[str, ...]:
    """The frames a snapshot reads back: ``("mono",)`` for a single camera, ``EYES`` for a stereo rig."""
    return EYES if scene.camera.stereo is not None else ("mono",)
