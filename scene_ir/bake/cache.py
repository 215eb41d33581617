"""The bake's disk cache: bakes stored by the content hash of everything they read."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..ir import Scene
from ..outputs import atomic_outputs
from ..scenefile import canonical_hash, to_data
from .channels import bake_channels
from .faces import Bake, BakedFace, BakeSettings
from .radiosity import bake

__all__ = ["BAKE_FORMAT", "bake_key", "cached_bake"]


BAKE_FORMAT = 3  # bump when the bake's arrays or method change: old cache files then miss
_ARRAYS = (
    "positions",
    "normals",
    "triangles",
    "albedo",
    "local",
    "probes",
    "direct",
    "environment",
    "indirect",
    "grid",
)


def cached_bake(scene: Scene, cache_dir: str | Path, settings: BakeSettings | None = None) -> tuple[Bake, bool]:
    """:func:`bake`, stored in ``cache_dir`` by the scene's content hash and the settings.

    Returns ``(bake, hit)``. The key covers everything the bake reads
    (geometry, materials, lights, environment; not the camera or render hints),
    so a new viewpoint or image size reuses it and any other change misses.
    """
    settings = settings or BakeSettings()
    path = Path(cache_dir) / f"bake_{bake_key(scene, settings)}.npz"
    if path.is_file():
        try:
            return _load(path, scene, settings), True
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    b = bake(scene, settings)
    _store(path, b)
    return b, False


def bake_key(scene: Scene, settings: BakeSettings) -> str:
    """Hash of everything a bake reads: the scene without its camera and render hints, and the settings.

    A colour scene's key also names its bake channels (:mod:`.channels`); a grey scene's key is as before colour.
    """
    data = {k: v for k, v in to_data(scene).items() if k not in ("camera", "render")}
    data["bake_settings"] = asdict(settings)
    data["bake_format"] = BAKE_FORMAT
    channels = bake_channels(scene).key()
    if channels is not None:
        data["bake_channels"] = channels
    return canonical_hash(data)[:32]


def _savez(path: Path, arrays: dict[str, Any]) -> None:
    with path.open("wb") as fh:  # closed here, not left to the garbage collector
        np.savez(fh, **arrays)


def _store(path: Path, b: Bake) -> None:
    arrays: dict[str, Any] = {"time_s": np.array(b.time_s)}
    for i, f in enumerate(b.faces):
        arrays[f"f{i}_meta"] = np.array([f.index, ["diffuse", "plastic", "emitter", "black"].index(f.kind)])
        for a in _ARRAYS:
            if getattr(f, a) is not None:
                arrays[f"f{i}_{a}"] = getattr(f, a)
        for name, vis in f.visibility.items():
            arrays[f"f{i}_vis_{name}"] = vis
    with atomic_outputs() as outs:
        outs.write(path, lambda p: _savez(p, arrays))


def _load(path: Path, scene: Scene, settings: BakeSettings) -> Bake:
    kinds = ["diffuse", "plastic", "emitter", "black"]
    with np.load(path) as z:
        faces = []
        i = 0
        while f"f{i}_meta" in z.files:
            index, kind = (int(x) for x in z[f"f{i}_meta"])
            arr = {a: (z[f"f{i}_{a}"] if f"f{i}_{a}" in z.files else None) for a in _ARRAYS}
            vis = {lt.name: z[f"f{i}_vis_{lt.name}"] for lt in scene.lights if f"f{i}_vis_{lt.name}" in z.files}
            faces.append(BakedFace(scene.objects[index - 1], index, kinds[kind], visibility=vis, **arr))
            i += 1
        return Bake(faces, settings, float(z["time_s"]), bake_channels(scene))
