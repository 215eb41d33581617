"""Scene files: versioned JSON, validated against the IR (and its JSON Schema).

``dumps``/``loads`` are exact inverses: floats are written with the shortest
repr that reads back to the same float64 (``json`` uses ``repr``).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ValidationError

from .errors import SceneError, read_text
from .ir import FORMAT_NAME, FORMAT_VERSION, Scene, format_validation_error
from .irbase import COLOUR_VERSION, FORMAT_VERSIONS

__all__ = [
    "MAX_FILE_BYTES",
    "canonical_hash",
    "dumps",
    "format_record",
    "json_schema",
    "load",
    "loads",
    "save",
    "scene_hash",
]

#: Scene files larger than this are refused before parsing (a Snyder room is ~30 kB).
MAX_FILE_BYTES = 64 * 1024 * 1024


def to_data(scene: Scene) -> dict[str, Any]:
    """The scene as plain JSON-ready data (dicts, lists, floats, ints, strings).

    Optional parts left unset (None, and a camera ``shift_x`` of 0) are left out, so a scene without
    them has the file and the content hash it had before they existed.
    """
    data = scene.model_dump(mode="json", exclude_none=True)
    _explicit_nones(scene, data)
    if data["camera"].get("shift_x") == 0.0:
        del data["camera"]["shift_x"]
    return data


def _explicit_nones(model: Any, data: dict[str, Any]) -> None:
    """Put back the None values ``exclude_none`` dropped where the field's default is not None (a light's
    ``role`` None is not its default ``'light'``), so that the file reads back as the same scene."""
    for name, field in type(model).model_fields.items():
        value = getattr(model, name)
        if value is None and field.default is not None:
            data[name] = None
        elif isinstance(value, BaseModel) and isinstance(data.get(name), dict):
            _explicit_nones(value, data[name])
        elif isinstance(value, tuple) and isinstance(data.get(name), list):
            for item, sub in zip(value, data[name], strict=False):
                if isinstance(item, BaseModel) and isinstance(sub, dict):
                    _explicit_nones(item, sub)


def dumps(scene: Scene, indent: int | None = 1) -> str:
    """Serialise ``scene`` to JSON text (exact: every float round-trips)."""
    return json.dumps(to_data(scene), indent=indent, allow_nan=False) + "\n"


def _reject_constant(token: str) -> float:
    raise ValueError(f"{token} is not allowed in a scene file")


def loads(text: str | bytes, source: str = "scene") -> Scene:
    """Parse and validate JSON scene text; raises :class:`SceneError` with one line per problem."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise SceneError(source, f"not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    except ValueError as exc:  # NaN / Infinity, or undecodable bytes
        raise SceneError(source, str(exc)) from None
    return from_data(data, source)


def from_data(data: Any, source: str = "scene") -> Scene:
    """Validate already-parsed JSON data into a :class:`Scene` (strict types).

    Every invalid value is reported, not only the first: the :class:`SceneError` has one line
    ``<source>: <path to the field>: <what>`` per problem.
    """
    if not isinstance(data, dict):
        raise SceneError(source, f"top level must be a JSON object (got {type(data).__name__})")
    if data.get("format") != FORMAT_NAME:
        raise SceneError(source, f"format: expected {FORMAT_NAME!r} (got {data.get('format')!r})")
    if data.get("version") not in FORMAT_VERSIONS:
        raise SceneError(
            source,
            f"version: this scene-ir reads versions {', '.join(map(str, FORMAT_VERSIONS))} (got {data.get('version')!r})",
        )
    try:
        # strict: no "1.0" -> 1.0 or 1.0 -> True coercions from a file;
        # validating JSON-compatible data keeps arrays valid for tuple fields.
        return Scene.model_validate_json(json.dumps(data, allow_nan=True), strict=True)
    except ValidationError as exc:
        raise SceneError(source, format_validation_error(exc, data)) from None


def load(path: str | os.PathLike[str]) -> Scene:
    """Read a scene file."""
    return loads(read_text(path, MAX_FILE_BYTES), source=str(path))


def save(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write ``scene`` to ``path`` atomically (a temporary file, then a rename)."""
    from .outputs import atomic_write_text

    atomic_write_text(Path(path), dumps(scene))


def json_schema() -> dict[str, Any]:
    """JSON Schema (2020-12) of the scene file format."""
    schema = Scene.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = f"https://scene-ir.invalid/schema/scene-v{FORMAT_VERSION}.json"
    schema["title"] = f"scene-ir scene file, versions {FORMAT_VERSION} (grey) and {COLOUR_VERSION} (colour)"
    schema.setdefault("required", [])
    for key in ("format", "version"):
        if key not in schema["required"]:
            schema["required"].append(key)
    return schema


def canonical_hash(data: Any) -> str:
    """SHA-256 (hex) of the canonical JSON of plain data: compact separators, sorted keys, no NaN.

    The one content hash of the project: scene files (:func:`scene_hash`), light-bake cache keys and study
    condition ids all use it, so equal content has one name everywhere.
    """
    canon = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode()).hexdigest()


def scene_hash(scene: Scene, content_only: bool = False) -> str:
    """SHA-256 of the canonical (compact, key-sorted) JSON of ``scene``.

    ``content_only`` leaves out the render hints and the image size: the hash
    of what the scene shows, equal for renders of it at any spp or size.
    """
    data = to_data(scene)
    if content_only:
        data.pop("render", None)
        data["camera"] = {k: v for k, v in data["camera"].items() if k not in ("width", "height")}
    return canonical_hash(data)


def format_record(scene: Scene) -> dict[str, Any]:
    """What a 3D format without the IR's notions keeps beside its content (glTF extras, USD layer data).

    The scene's name and render hints, the camera fields a format's
    camera cannot hold (image size, field-of-view axis, up vector, target
    distance; a window shift ``shift_x`` and a ``stereo`` rig where the camera has
    them), and the reflected lighting when there is one. Importers read these
    back; viewers ignore them.
    """
    cam = scene.camera
    extra = {}
    if scene.reflected_lighting is not None:
        extra["reflected_lighting"] = scene.reflected_lighting.model_dump(mode="json", exclude_none=True)
    return {
        "format": FORMAT_NAME,
        "version": scene.version,
        "name": scene.name,
        "render": scene.render.model_dump(mode="json"),
        "camera": {
            "width": cam.width,
            "height": cam.height,
            "fov_axis": cam.fov_axis,
            "fov_deg": cam.fov_deg,
            "up": list(cam.up),
            "target_distance": float(np.linalg.norm(np.subtract(cam.target, cam.origin))),
            # off-axis windows and a stereo rig, only where there are some (old records unchanged)
            **({"shift_x": cam.shift_x} if cam.shift_x != 0.0 else {}),
            **({} if cam.stereo is None else {"stereo": cam.stereo.model_dump(mode="json")}),
        },
        **extra,
    }
