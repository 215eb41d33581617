"""Exporters and renderers built on the scene IR.

One module per target (trimesh style); each imports its heavy dependency
when used and says what to install if it is missing. They depend on
``scene_ir`` (shared geometry lives in :mod:`scene_ir.geometry`) and never on
each other or on the application (``scene_ir_app``: CLI, bench).

* :mod:`exporters.mitsuba` — Mitsuba 3 dict/XML and the reference renderer.
* :mod:`exporters.gltf` — glTF 2.0 (.glb, .gltf), export and import.
* :mod:`exporters.usd` — USD (.usda, .usdc, .usdz), export and import.
* :mod:`exporters.preview` — the rasterized pyrender preview.
"""

from __future__ import annotations

import importlib
import logging
from pathlib import Path
from typing import Any

from scene_ir.errors import SceneError

# Exporters say what they notice on the "exporters" logger and never print; silent until the application
# (scene_ir_app.cli) gives it a handler.
logging.getLogger("exporters").addHandler(logging.NullHandler())

#: File extension -> module with ``write(scene, path) -> approximations`` (and ``read(path)`` if importable).
FORMATS = {
    ".xml": "exporters.mitsuba",
    ".glb": "exporters.gltf",
    ".gltf": "exporters.gltf",
    ".usda": "exporters.usd",
    ".usdc": "exporters.usd",
    ".usdz": "exporters.usd",
}
IMPORTABLE = (".glb", ".gltf", ".usda", ".usdc", ".usdz")


def _module(path: Path, allowed: tuple[str, ...]) -> Any:
    ext = path.suffix.lower()
    if ext not in allowed:
        raise SceneError(str(path), f"unknown format {ext or '(no extension)'!r}; supported: {', '.join(allowed)}")
    return importlib.import_module(FORMATS[ext])


def export(scene: Any, path: str | Path) -> list[dict[str, str]]:
    """Write ``scene`` in the format named by ``path``'s extension; returns the approximations record."""
    p = Path(path)
    return _module(p, tuple(FORMATS)).write(scene, p)


def import_scene(path: str | Path, options: Any = None, report: bool = False) -> Any:
    """Read a glTF or USD file into a :class:`scene_ir.Scene` (with its import report when ``report``).

    ``options`` is a :class:`scene_ir.recognize.ImportOptions`. Refusals raise
    :class:`scene_ir.recognize.ImportRefused` (a :class:`SceneError`) with one line.
    """
    p = Path(path)
    return _module(p, IMPORTABLE).read(p, options, report=report)
