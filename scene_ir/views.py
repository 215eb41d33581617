"""Scenes derived from one IR scene: each eye of a stereo rig, and the reflected scene of a light set.

Both are plain :class:`scene_ir.ir.Scene` values, so every tier renders, ray-casts, bakes and
compares them as it does any scene:

* :func:`eye_scene` gives the scene one eye of ``scene.camera.stereo`` sees (its camera is
  :meth:`scene_ir.ir.Camera.eye`); :func:`views` lists a scene's views, ``[(None, scene)]`` for a
  single camera and ``[("left", …), ("right", …)]`` for a stereo pair.
* :func:`reflected_scene` gives the scene that ``scene.reflected_lighting``'s objects reflect: the
  same shapes and camera, with the alternative lights and environment.
"""

from __future__ import annotations

from .ir import EYES, Scene, replace
from .records import Approximation

__all__ = ["EYES", "eye_scene", "views", "reflected_scene", "eye_label", "reflected_approximations"]


def eye_scene(scene: Scene, eye: str) -> Scene:
    """``scene`` as one eye of its stereo rig sees it (``eye``: ``'left'`` or ``'right'``)."""
    return replace(scene, camera=scene.camera.eye(eye))


def views(scene: Scene) -> list[tuple[str | None, Scene]]:
    """``[(None, scene)]`` for a single camera; ``[(eye, eye_scene(scene, eye)) for eye in EYES]`` for a rig."""
    if scene.camera.stereo is None:
        return [(None, scene)]
    return [(eye, eye_scene(scene, eye)) for eye in EYES]


def eye_label(eye: str | None) -> str:
    """``''`` for a single camera, else ``' (left eye)'``: for one-line messages."""
    return "" if eye is None else f" ({eye} eye)"


def reflected_scene(scene: Scene) -> Scene:
    """The scene ``scene.reflected_lighting``'s objects reflect: same shapes and camera, the alternative lights.

    Raises ``ValueError`` for a scene without reflected lighting.
    """
    alt = scene.reflected_lighting
    if alt is None:
        raise ValueError(f"{scene.label} has no reflected_lighting")
    return replace(scene, lights=alt.lights, environment=alt.environment, reflected_lighting=None)


def reflected_approximations(scene: Scene, how: str, effect: str | None = None) -> list[Approximation]:
    """An exporter's record entry for a scene with reflected lighting that its format cannot hold (none without).

    ``how``: what the format does with it (e.g. where it is kept instead); ``effect``: what other tools then
    show (default: the reflectors reflecting the scene's own lighting).
    """
    alt = scene.reflected_lighting
    if alt is None:
        return []
    shown = effect or f"other tools show {', '.join(alt.objects)} reflecting the scene's own lighting"
    return [Approximation("reflected-lighting", alt.label, how, shown)]
