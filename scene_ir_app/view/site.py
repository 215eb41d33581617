"""The viewer's site: scene + bake (+ reference) -> every file of the page, and writing them as a folder.

``viewer.json`` is a :class:`scene_ir.viewer_contract.ViewerConfig`, and the contract's JSON schema travels
beside it (:data:`scene_ir.viewer_contract.SCHEMA_FILE`): the page checks both files against it.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import EYES, Scene
from scene_ir.result import RenderResult
from scene_ir.viewer_contract import SCHEMA_FILE, VIEWER_CONTRACT_VERSION, ViewerConfig, contract_schema

from .common import (
    BOUNCES,
    CUBE_SIZE,
    HERE,
    MODES,
    SITE_MARK,
    STEREO_DEFAULT_MODE,
    THREE_FILES,
    check_supported,
    main_room,
    three_dir,
    view_names,
)
from .record import approximations


def page_files() -> dict[str, Path]:
    """The page's static files: ``index.html`` and every ES module beside it (URL path -> file)."""
    return {p.name: p for p in [HERE / "index.html", *sorted(HERE.glob("*.js"))]}


def _views_config(scene: Scene) -> dict[str, dict[str, float]]:
    """Per view (mono, and each eye of a rig): offset along the camera's right axis (scene units), window
    shift (fraction of the width) and clip planes, so that the page's eye cameras are the IR's exactly."""
    from scene_ir.raycast import clip_range

    cam = scene.camera
    right, _, _ = cam.basis()
    cams = [("mono", cam)] + ([(e, cam.eye(e)) for e in EYES] if cam.stereo is not None else [])
    out = {}
    for name, c in cams:
        near, far = clip_range(scene, c)
        offset = float(np.dot(np.subtract(c.origin, cam.origin), right))
        out[name] = {"offset": offset, "shift_x": c.shift_x, "near": near, "far": far}
    return out


def _references(scene: Scene, reference: RenderResult | dict[str, RenderResult] | None) -> dict[str, RenderResult]:
    """``reference`` as view name -> result (mono, or both eyes of a rig), each checked for the camera's size."""
    if reference is None:
        return {}
    names = view_names(scene)
    refs = reference if isinstance(reference, dict) else {"mono": reference}
    if sorted(refs) != sorted(names):
        raise SceneError("--ref", f"the viewer needs the reference of {' and '.join(names)} (got {', '.join(refs)})")
    cam = scene.camera
    for r in refs.values():
        if r.luminance.shape != (cam.height, cam.width):
            h, w = r.luminance.shape
            raise SceneError(
                "--ref", f"{r.name} is {w}x{h} but the viewer draws {cam.width}x{cam.height} (use --width/--height)"
            )
    return refs


def _lamps(lights: Any, channels: Any) -> list[dict[str, Any]]:
    """The sphere lights the page's mirror spheres trace exactly: centre, radius (scene units), radiance (the lights
    with a surface; point and directional lights have none to see). A colour bake's ``channels`` give the
    radiance as linear Rec. 709 [R, G, B], as the bake draws the lamp's surface."""
    from exporters.gltf import light_rgb_of

    return [
        {"center": list(lt.center), "radius": lt.radius, "radiance": light_rgb_of(channels, lt.radiance)}
        for lt in lights
        if lt.has_surface
    ]


def _colour(bake: Any) -> dict[str, Any] | None:
    """``viewer.json``'s ``colour`` entry of a colour bake (None for grey): what the page's channels are."""
    ch = bake.channels
    if ch.grey:
        return None
    from exporters.gltf import colour_entry

    return colour_entry(ch)


def _reference_files(refs: dict[str, RenderResult]) -> tuple[dict[str, bytes], dict[str, Any] | None]:
    """Each reference view's luminance and SE as raw little-endian float32 (row 0 at the top), and the
    config's ``reference`` entry naming them (None without a reference)."""
    if not refs:
        return {}, None
    files: dict[str, bytes] = {}
    entry: dict[str, Any] = {"name": ", ".join(r.name for r in refs.values()), "views": {}}
    for name, r in refs.items():
        tag = "" if name == "mono" else f".{name}"
        se = r.stderr if r.stderr is not None else np.zeros_like(r.luminance)
        files[f"ref{tag}.f32"] = np.ascontiguousarray(r.luminance, dtype="<f4").tobytes()
        files[f"ref_se{tag}.f32"] = np.ascontiguousarray(se, dtype="<f4").tobytes()
        entry["views"][name] = {"luminance": f"ref{tag}.f32", "stderr": f"ref_se{tag}.f32"}
    return files, entry


def viewer_config(
    scene: Scene, bake: Any, reflected_bake: Any | None, reference: dict[str, Any] | None
) -> ViewerConfig:
    """``viewer.json`` of ``scene``: sizes, camera target, sphere settings, views, modes, lamps, the reflected
    room (None without reflected lighting), the approximations record and ``reference`` (the entry from
    :func:`_reference_files`, or None)."""
    cam = scene.camera
    alt = scene.reflected_lighting
    stereo = cam.stereo is not None
    reflected = None
    if alt is not None:
        reflected = {
            "glb": "reflected.glb",
            "name": alt.name,
            "objects": list(alt.objects),
            "lamps": _lamps(alt.lights, reflected_bake.channels),
        }
    return ViewerConfig(
        contract_version=VIEWER_CONTRACT_VERSION,
        glb="scene.glb",
        width=cam.width,
        height=cam.height,
        camera_target=cam.target,
        cube_size=CUBE_SIZE,
        bounces=BOUNCES,
        environment=_environment(scene, bake),
        views=_views_config(scene),
        snapshot_views=list(view_names(scene)),
        modes=list(MODES) if stereo else ["mono"],
        default_mode=STEREO_DEFAULT_MODE if stereo else "mono",
        lamps=_lamps(scene.lights, bake.channels),
        reflected=reflected,
        approximations=[a.to_json() for a in approximations(scene, bake, reflected_bake)],
        reference=reference,
        colour=_colour(bake),
    )


def _environment(scene: Scene, bake: Any) -> float | list[float]:
    """The uniform environment's radiance as the page draws it (0 without one; colour: linear Rec. 709 RGB)."""
    from exporters.gltf import light_rgb_of

    if scene.environment is None:
        return 0.0 if bake.channels.grey else [0.0, 0.0, 0.0]
    return light_rgb_of(bake.channels, scene.environment.radiance)


def site_files(
    scene: Scene,
    bake: Any,
    reference: RenderResult | dict[str, RenderResult] | None = None,
    reflected_bake: Any | None = None,
) -> dict[str, bytes | Path]:
    """Every file of the viewer for ``scene`` and its light ``bake``: URL path (no leading '/') -> content.

    ``reference``, when given, must have the scene camera's size (for a stereo rig: a dict with each eye's);
    its luminance and standard error travel as raw little-endian float32 (row 0 at the top) for the page's
    read-out and flip. ``reflected_bake`` (the bake of :func:`scene_ir.views.reflected_scene`, see
    :func:`bakes`) is required when the scene has reflected lighting; it becomes ``reflected.glb``.
    ``viewer.json`` is the :func:`viewer_config`; the contract's schema is written beside it.
    """
    from exporters.gltf import encode_glb, to_gltf_baked
    from scene_ir.views import reflected_scene

    check_supported(scene)
    if scene.reflected_lighting is not None and reflected_bake is None:
        raise ValueError(f"{scene.label} has reflected lighting: site_files needs its reflected_bake")
    files: dict[str, bytes | Path] = {**page_files(), "scene.glb": encode_glb(*to_gltf_baked(main_room(scene), bake))}
    if scene.reflected_lighting is not None:
        files["reflected.glb"] = encode_glb(*to_gltf_baked(reflected_scene(scene), reflected_bake))
    ref_files, ref_entry = _reference_files(_references(scene, reference))
    files.update(ref_files)
    config = viewer_config(scene, bake, reflected_bake, ref_entry)
    files[SITE_MARK] = json.dumps(config.model_dump(mode="json"), indent=1).encode()
    files[SCHEMA_FILE] = json.dumps(contract_schema(), indent=1).encode()
    three = three_dir()
    for rel in THREE_FILES:
        files[f"three/{rel}"] = three / rel
    return files


def content(value: bytes | Path) -> bytes:
    """A site file's bytes (read now when it is a file)."""
    return value if isinstance(value, bytes) else value.read_bytes()


def write_site(files: dict[str, bytes | Path], folder: str | Path) -> None:
    """Write the viewer as a static folder, all or nothing (a previous site there is replaced)."""
    folder = Path(folder)
    if folder.exists() and not (folder / SITE_MARK).is_file():
        if not folder.is_dir() or any(folder.iterdir()):
            raise SceneError(str(folder), "exists and is not a scene-ir viewer site (choose a new or empty folder)")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for rel, value in files.items():
            p = tmp / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(content(value))
        if folder.exists():
            old = folder.with_name(f".{folder.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            folder.rename(old)
            tmp.rename(folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            tmp.rename(folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
