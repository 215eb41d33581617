"""The commands' side of stereo pairs: one bundle per eye (``OUT.left.*``, ``OUT.right.*``) and which eye a
comparison is of.

A scene whose camera has a stereo rig (:class:`scene_ir.ir.StereoRig`) is rendered, previewed and compared
per eye, each eye as the scene :func:`scene_ir.views.eye_scene` gives; a single camera keeps the file names
and outputs it always had (``OUT.*``, no ``eye`` key in the sidecar). The names are
:func:`scene_ir.bundle.eye_prefix`'s.
"""

from __future__ import annotations

from typing import Any

from scene_ir.errors import SceneError
from scene_ir.ir import EYES, Scene
from scene_ir.scenefile import scene_hash
from scene_ir.views import eye_scene

__all__ = ["eye_record", "compare_view", "EYE_CHOICES"]

#: ``--eye`` choices of ``scene-ir compare``.
EYE_CHOICES = EYES


def eye_record(pair: Scene, eye: str | None) -> dict[str, Any]:
    """Sidecar keys of one view of ``pair``: none for a single camera; for an eye, ``eye`` and ``stereo``.

    ``stereo`` holds the rig (``interocular``, ``screen_distance``, scene units), the eye's window shift
    ``shift_x`` (fraction of the image width) and ``pair_scene_sha256``, the hash of the scene with the rig
    (the sidecar's own ``scene_sha256`` is that of the eye's scene).
    """
    if eye is None:
        return {}
    rig = pair.camera.stereo
    return {
        "eye": eye,
        "stereo": {
            "interocular": rig.interocular,
            "screen_distance": rig.screen_distance,
            "shift_x": pair.camera.eye(eye).shift_x,
            "pair_scene_sha256": scene_hash(pair),
        },
    }


def compare_view(scene: Scene, metas: dict[str, dict[str, Any]], flag: str | None) -> tuple[str | None, Scene]:
    """(eye, scene of that eye) that a comparison of bundles with sidecars ``metas`` (name -> sidecar) is of.

    The eye comes from the sidecars' ``eye`` or from ``flag`` (``--eye``); they must agree. A stereo scene
    needs one; a single camera takes none. Disagreement is a one-line :class:`SceneError`.
    """
    found = {name: m["eye"] for name, m in metas.items() if m.get("eye") is not None}
    if len(set(found.values())) > 1:
        which = ", ".join(f"{name} is the {eye} eye" for name, eye in found.items())
        raise SceneError("compare", f"the two bundles are of different eyes ({which})")
    eyes = set(found.values()) | ({flag} if flag else set())
    if len(eyes) > 1:
        name, eye = next(iter(found.items()))
        raise SceneError("--eye", f"{flag} eye asked for, but {name} is the {eye} eye")
    eye = next(iter(eyes), None)
    if scene.camera.stereo is None:
        if eye is not None:
            raise SceneError("compare", f"the {eye} eye of a stereo pair, but {scene.label} has a single camera")
        return None, scene
    if eye is None:
        raise SceneError(
            "--eye", f"{scene.label} is a stereo pair and the bundles' sidecars name no eye: give --eye left|right"
        )
    return eye, eye_scene(scene, eye)
