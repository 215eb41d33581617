"""The render bundle: the files one render writes beside a prefix, and reading them back.

=====================  ==============================================================
``PREFIX.exr``         float32 linear luminance, channel ``Y``
``PREFIX.se.exr``      float32 per-pixel standard error of that luminance (``Y``)
``PREFIX.batches.exr`` float32 luminance of each independent batch (``B0``, ``B1``, …)
``PREFIX.png``         8-bit sRGB-encoded luminance (clipped at 1), for looking at
``PREFIX.ids.png``     object id per pixel (0 = nothing), legend in the sidecar
``PREFIX.json``        sidecar: scene hashes, renderer, settings, timings, regions
=====================  ==============================================================

The ``se`` and ``batches`` files exist only for renders with error bars.
Every file of a bundle is written atomically (all or none).

Every output name of a render lives here: a stereo pair's eyes are bundles of their own at
``PREFIX.left`` and ``PREFIX.right`` (:func:`eye_prefix`); ``render --comparison-response`` adds
``PREFIX.response.exr`` (channels ``C0`` … ``C3``) and ``PREFIX.response.batches.exr`` (channel ``C{k}_B{b}``:
channel k of batch b; :func:`response_files`, :func:`response_channel`).
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .errors import SceneError
from .images import read_exr, read_exr_channels, write_exr, write_exr_channels, write_ids_png, write_png
from .ir import Scene
from .outputs import OutputSet, atomic_outputs, check_writable
from .records import Approximation, LegendEntry, RegionStat, records_json
from .result import RenderResult
from .scenefile import scene_hash

__all__ = [
    "EXTENSIONS",
    "RESPONSE_EXTENSIONS",
    "prefix_of",
    "eye_prefix",
    "bundle_paths",
    "response_paths",
    "response_files",
    "response_channel",
    "parse_response_channel",
    "sidecar",
    "write_bundle",
    "read_bundle",
    "stored_batches",
]

#: kind -> file name suffix after the prefix.
EXTENSIONS = {
    "exr": ".exr",
    "se": ".se.exr",
    "batches": ".batches.exr",
    "png": ".png",
    "ids": ".ids.png",
    "json": ".json",
}

#: kind -> file name suffix of the comparison response's files (``render --comparison-response``).
RESPONSE_EXTENSIONS = {"response": ".response.exr", "response_batches": ".response.batches.exr"}

FILE_CONTENTS = {
    "exr": "float32 linear luminance (channel Y)",
    "se": "float32 per-pixel standard error of the luminance (channel Y), from the batches' spread",
    "batches": "float32 luminance of each independent batch (channels B0, B1, ...); their mean is exr",
    "png": "8-bit sRGB-encoded luminance, clipped at 1",
    "ids": "object id per pixel (0 = nothing); see ids_legend",
}

#: Stored batches beyond this many are merged into equal groups (see :func:`stored_batches`).
MOST_STORED_BATCHES = 64


def prefix_of(path: str | Path) -> Path:
    """``out/ref`` for ``out/ref``, ``out/ref.exr``, ``out/ref.png`` or ``out/ref.json``."""
    p = Path(path)
    return p.with_suffix("") if p.suffix.lower() in (".exr", ".png", ".json") else p


def eye_prefix(output: str | Path, eye: str | None) -> Path:
    """The output prefix of one view: ``OUT`` for a single camera, ``OUT.left`` / ``OUT.right`` for an eye."""
    prefix = prefix_of(output)
    return prefix if eye is None else Path(f"{prefix}.{eye}")


def bundle_paths(output: str | Path, *, error_bars: bool) -> dict[str, Path]:
    """kind -> path of every file the bundle will hold, each checked writable now (before a long render)."""
    prefix = prefix_of(output)
    kinds = [k for k in EXTENSIONS if error_bars or k not in ("se", "batches")]
    paths = {k: Path(f"{prefix}{EXTENSIONS[k]}") for k in kinds}
    for p in paths.values():
        check_writable(p)
    return paths


def response_paths(output: str | Path, *, check: bool = True) -> dict[str, Path]:
    """``response`` and ``response_batches`` paths of a render's prefix, checked writable unless ``check`` is False."""
    prefix = prefix_of(output)
    paths = {k: Path(f"{prefix}{ext}") for k, ext in RESPONSE_EXTENSIONS.items()}
    for p in paths.values() if check else ():
        check_writable(p)
    return paths


def response_channel(channel: str, batch: int) -> str:
    """The ``.response.batches.exr`` channel of ``channel`` (``C0`` …) in batch ``batch``: ``C0_B3``."""
    return f"{channel}_B{batch}"


def parse_response_channel(key: str) -> tuple[str, int] | None:
    """(channel, batch) of a ``.response.batches.exr`` channel name, or None for another name."""
    m = re.fullmatch(r"(C\d+)_B(\d+)", key)
    return None if m is None else (m.group(1), int(m.group(2)))


def response_files(output: str | Path, response: Any) -> tuple[dict[str, Any], dict[Path, Any]]:
    """The sidecar record and the path -> writer of a render's comparison response (:attr:`RenderResult.response`).

    ``response`` gives ``to_json()`` (its ``channels`` name the channels), ``mean`` (K, H, W) and
    ``batches`` (B, K, H, W).
    """
    paths = response_paths(output)
    record = response.to_json()
    names = list(record["channels"])
    mean = response.mean
    per_batch = {
        response_channel(c, b): response.batches[b, k]
        for b in range(len(response.batches))
        for k, c in enumerate(names)
    }
    writers = {
        paths["response"]: lambda p: write_exr_channels(p, dict(zip(names, mean, strict=True))),
        paths["response_batches"]: lambda p: write_exr_channels(p, per_batch),
    }
    return {"comparison_response": {**record, "files": {k: p.name for k, p in paths.items()}}}, writers


def stored_batches(batches: np.ndarray, most: int = MOST_STORED_BATCHES) -> dict[str, np.ndarray]:
    """Batches for the .batches.exr: as rendered, or (beyond ``most``) merged into equal groups.

    Merging g consecutive batches of equal spp keeps the groups independent and
    of equal weight, so their mean is still the image and their spread its error.
    """
    n = len(batches)
    g = next(k for k in range(1, n + 1) if n % k == 0 and n // k <= most)
    groups = batches.reshape(n // g, g, *batches.shape[1:]).mean(axis=1)
    return {f"B{b}": img for b, img in enumerate(groups)}


def sidecar(result: RenderResult, scene: Scene, paths: dict[str, Path], scene_file: str | None) -> dict[str, Any]:
    """The JSON sidecar of a bundle."""
    out: dict[str, Any] = {
        "tool": f"scene-ir {__version__}",
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "scene_file": None if scene_file is None else str(scene_file),
        "scene_sha256": scene_hash(scene),
        "scene_content_sha256": scene_hash(scene, content_only=True),
        "units": "linear luminance, same scale as the scene's radiances",
        **result.meta,
        "files": {k: p.name for k, p in paths.items()},
        "file_contents": {k: v for k, v in FILE_CONTENTS.items() if k in paths},
        "ids_legend": records_json(result.legend),
        "regions": records_json(result.regions),
    }
    if result.approximations:
        out["approximations"] = records_json(result.approximations)
    return out


def write_bundle(
    paths: dict[str, Path],
    result: RenderResult,
    scene: Scene,
    scene_file: str | None = None,
    *,
    extra: dict[str, Any] | None = None,
    extra_files: dict[Path, Any] | None = None,
    outs: OutputSet | None = None,
) -> dict[str, Any]:
    """Write ``result`` to the files of :func:`bundle_paths` atomically; returns the sidecar written.

    ``extra``: further sidecar keys; ``extra_files``: path -> writer (called with a temporary path), written in
    the same all-or-nothing step (e.g. ``render --comparison-response``). ``outs``: an open
    :func:`~scene_ir.outputs.atomic_outputs` set to write into (several bundles, e.g. both eyes of a stereo
    pair, then appear together or not at all); default: a set of its own.
    """
    meta = {**sidecar(result, scene, paths, scene_file), **(extra or {})}
    if outs is None:
        with atomic_outputs() as own:
            _write_files(own, paths, result, meta, extra_files)
    else:
        _write_files(outs, paths, result, meta, extra_files)
    return meta


def _write_files(
    outs: OutputSet,
    paths: dict[str, Path],
    result: RenderResult,
    meta: dict[str, Any],
    extra_files: dict[Path, Any] | None,
) -> None:
    """Every file of one bundle, through ``outs``."""
    text = json.dumps(meta, indent=1) + "\n"
    for path, writer in (extra_files or {}).items():
        outs.write(path, writer)
    if "se" in paths:
        outs.write(paths["se"], lambda p: write_exr(p, result.stderr))
    if "batches" in paths:
        outs.write(paths["batches"], lambda p: write_exr_channels(p, stored_batches(result.batches)))
    outs.write(paths["exr"], lambda p: write_exr(p, result.luminance))
    outs.write(paths["png"], lambda p: write_png(p, result.luminance))
    outs.write(paths["ids"], lambda p: write_ids_png(p, result.ids))
    outs.write(paths["json"], lambda p: p.write_text(text, encoding="utf-8"))


def read_bundle(path: str | Path) -> RenderResult:
    """Read a luminance EXR and whatever of its bundle lies beside it (batches, SE, sidecar)."""
    p = Path(path)
    lum = read_exr(p)
    prefix = prefix_of(p)
    bpath, spath, jpath = (Path(f"{prefix}{EXTENSIONS[k]}") for k in ("batches", "se", "json"))
    batches = _read_batches(bpath, lum.shape) if bpath.is_file() else None
    se = read_exr(spath) if spath.is_file() else None
    meta: dict[str, Any] = {}
    if jpath.is_file():
        try:
            meta = json.loads(jpath.read_text(encoding="utf-8"))
        except (ValueError, UnicodeDecodeError):
            raise SceneError(str(jpath), "sidecar is not valid JSON") from None
    regions, legend, approx = _sidecar_records(meta, jpath)
    return RenderResult(
        luminance=lum,
        stderr=se,
        batches=batches,
        meta=meta,
        regions=regions,
        legend=legend,
        approximations=approx,
        name=str(p),
    )


def _sidecar_records(
    meta: dict[str, Any], where: Path
) -> tuple[dict[str, RegionStat], dict[str, LegendEntry], list[Approximation]]:
    """The sidecar's ``regions``, ``ids_legend`` and ``approximations`` as records (empty where absent)."""
    try:
        return (
            {k: RegionStat.from_json(v) for k, v in meta.get("regions", {}).items()},
            {k: LegendEntry.from_json(v) for k, v in meta.get("ids_legend", {}).items()},
            [Approximation.from_json(a) for a in meta.get("approximations", [])],
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise SceneError(
            str(where), f"sidecar's regions, ids_legend or approximations are malformed ({exc!r})"
        ) from None


def _read_batches(path: Path, shape: tuple[int, ...]) -> np.ndarray | None:
    ch = read_exr_channels(path)
    keys = sorted((k for k in ch if k.startswith("B") and k[1:].isdigit()), key=lambda k: int(k[1:]))
    if not keys:
        return None
    batches = np.stack([ch[k] for k in keys])
    if batches.shape[1:] != shape:
        raise SceneError(
            str(path), f"batches are {batches.shape[2]}x{batches.shape[1]}, image is {shape[1]}x{shape[0]}"
        )
    return batches
