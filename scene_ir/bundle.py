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

Colour bundles
--------------
A render with :attr:`~scene_ir.result.RenderResult.channels` other than ``("Y",)`` (:data:`COLOUR_CHANNELS`:
``X, Y, Z``; linear Rec. 709 ``R, G, B``; Stockman & Sharpe 2° ``L, M, S``) writes the same files:

* ``PREFIX.exr``: float32, one channel per render channel under its own name (``X``, ``Y``, ``Z`` /
  ``R``, ``G``, ``B`` / ``L``, ``M``, ``S``), and for ``L, M, S`` an extra ``Y`` (luminance is no function of
  the cone fundamentals). An ``R, G, B`` file holds R, G, B only: its luminance is their Rec. 709 Y,
  ``Y = 0.2126 R + 0.7152 G + 0.0722 B`` (:func:`rgb_luminance`, the row of
  ``scene_ir.colour.rgb_to_xyz("linear-rec709")``), which :func:`read_bundle` computes.
* ``PREFIX.se.exr``: the per-pixel standard error of every render channel under the same names, plus ``Y``
  where ``Y`` is not a render channel (RGB, LMS): Y's error is no function of the channels' errors.
* ``PREFIX.batches.exr``: each batch as an EXR layer ``B{b}`` with one channel per render channel and Y:
  ``B0.X``, ``B0.Y``, ``B0.Z``, ``B1.X``, … (RGB: ``B0.R``, ``B0.G``, ``B0.B``, ``B0.Y``, …).
* ``PREFIX.png``: display sRGB, 8-bit RGB (XYZ or RGB → linear Rec. 709 → clipped to [0, 1] → sRGB
  encoding; :func:`scene_ir.images.display_rgb`); an ``L, M, S`` render's PNG is its Y in grey.
* ``PREFIX.json``: ``channels`` (the render's channel names) and, per region, each channel's mean ± SE and the
  CIE (x, y) ± SE (:class:`scene_ir.records.RegionStat`); ``mean`` ± ``se`` stay Y's.

A grey bundle's files and sidecar are exactly as before colour.

Every output name of a render lives here: a stereo pair's eyes are bundles of their own at
``PREFIX.left`` and ``PREFIX.right`` (:func:`eye_prefix`); ``render --comparison-response`` adds
``PREFIX.response.exr`` (channels ``C0`` … ``C3``) and ``PREFIX.response.batches.exr`` (channel ``C{k}_B{b}``:
channel k of batch b; :func:`response_files`, :func:`response_channel`). A colour response's channels are
``C{k}_{m}`` and ``C{k}_{m}_B{b}``, m its component (``R``; ``b03X``: band 3, response X; the sidecar's
``components``).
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
from .images import display_rgb, read_exr_channels, write_exr_channels, write_ids_png, write_png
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
    "parse_response_key",
    "sidecar",
    "write_bundle",
    "read_bundle",
    "stored_batches",
    "COLOUR_CHANNELS",
    "rgb_luminance",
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

#: The channel sets of a colour bundle (:mod:`scene_ir.colour`): CIE 1931 XYZ, linear Rec. 709, S & S 2° cones.
COLOUR_CHANNELS = (("X", "Y", "Z"), ("R", "G", "B"), ("L", "M", "S"))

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


def parse_response_key(key: str) -> tuple[str, str | None, int] | None:
    """(channel, component or None, batch) of a ``.response.batches.exr`` channel name, or None for another name."""
    m = re.fullmatch(r"(C\d+)(?:_([A-Za-z0-9]+))?_B(\d+)", key)
    return None if m is None else (m.group(1), m.group(2), int(m.group(3)))


def response_files(output: str | Path, response: Any) -> tuple[dict[str, Any], dict[Path, Any]]:
    """The sidecar record and the path -> writer of a render's comparison response (:attr:`RenderResult.response`).

    ``response`` gives ``to_json()`` (its ``channels`` name the channels), ``mean`` (K, H, W) and
    ``batches`` (B, K, H, W).
    """
    paths = response_paths(output)
    record = response.to_json()
    names = list(record["channels"])
    mean = response.mean
    comps = record.get("components")
    if comps is not None:  # a colour response: (K, M, H, W) means, (B, K, M, H, W) batches
        flat = {f"{c}_{m}": mean[k, j] for k, c in enumerate(names) for j, m in enumerate(comps)}
        per_batch = {
            response_channel(f"{c}_{m}", b): response.batches[b, k, j]
            for b in range(len(response.batches))
            for k, c in enumerate(names)
            for j, m in enumerate(comps)
        }
        writers = {
            paths["response"]: lambda p: write_exr_channels(p, flat),
            paths["response_batches"]: lambda p: write_exr_channels(p, per_batch),
        }
        return {"comparison_response": {**record, "files": {k: p.name for k, p in paths.items()}}}, writers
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


def rgb_luminance(rgb: np.ndarray) -> np.ndarray:
    """float32 Rec. 709 luminance of linear R, G, B on axis −3 (``(3, H, W)`` or ``(B, 3, H, W)``)."""
    from .colour import rgb_to_xyz

    row = rgb_to_xyz("linear-rec709")[1]
    return np.einsum("j,...jhw->...hw", row, np.asarray(rgb, dtype=np.float64)).astype(np.float32)


def _is_colour(result: RenderResult) -> bool:
    return result.colour is not None and tuple(result.channels) != ("Y",)


def _exr_channels(result: RenderResult) -> dict[str, np.ndarray]:
    """The main EXR's channels: ``Y``, or the render's channels (plus ``Y`` for L, M, S)."""
    if not _is_colour(result):
        return {"Y": result.luminance}
    out = dict(zip(result.channels, result.colour, strict=True))
    if "Y" not in out and "R" not in out:
        out["Y"] = result.luminance
    return out


def _se_channels(result: RenderResult) -> dict[str, np.ndarray]:
    """The SE file's channels: ``Y``, or every render channel's SE plus Y's."""
    if not _is_colour(result):
        return {"Y": result.stderr}
    out = dict(zip(result.channels, result.colour_stderr, strict=True))
    out.setdefault("Y", result.stderr)
    return out


def _batch_channels(result: RenderResult) -> dict[str, np.ndarray]:
    """The batches file's channels: ``B{b}``, or ``B{b}.{channel}`` for every render channel and Y."""
    if not _is_colour(result):
        return stored_batches(result.batches)
    names = list(result.channels)
    stack = result.colour_batches
    if "Y" not in names:
        names.append("Y")
        stack = np.concatenate([stack, np.asarray(result.batches)[:, None]], axis=1)
    return {f"{key}.{c}": img[k] for key, img in stored_batches(stack).items() for k, c in enumerate(names)}


def _file_contents(result: RenderResult, paths: dict[str, Path]) -> dict[str, str]:
    """The sidecar's ``file_contents`` (a colour bundle's name its channels)."""
    if not _is_colour(result):
        return {k: v for k, v in FILE_CONTENTS.items() if k in paths}
    names = ", ".join(result.channels)
    exr = ", ".join(_exr_channels(result))
    extra = "" if "Y" in result.channels else " and Y"
    png = (
        "8-bit sRGB-encoded luminance Y, clipped at 1 (L, M, S have no display colour)"
        if display_rgb(result.channels, result.colour[:, :1, :1]) is None
        else "8-bit display sRGB (linear Rec. 709 clipped to [0, 1], sRGB-encoded)"
    )
    if "R" in result.channels:
        exr += " (luminance Y = Rec. 709 Y of R, G, B)"
    contents = {
        "exr": f"float32 linear channels {exr}",
        "se": f"float32 per-pixel standard error of {names}{extra} (same channel names), from the batches' spread",
        "batches": f"float32 {names}{extra} of each independent batch b as layer B{{b}} (B0.{result.channels[0]}, "
        "...); their mean is exr",
        "png": png,
        "ids": FILE_CONTENTS["ids"],
    }
    return {k: v for k, v in contents.items() if k in paths}


def sidecar(result: RenderResult, scene: Scene, paths: dict[str, Path], scene_file: str | None) -> dict[str, Any]:
    """The JSON sidecar of a bundle."""
    out: dict[str, Any] = {
        "tool": f"scene-ir {__version__}",
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "scene_file": None if scene_file is None else str(scene_file),
        "scene_sha256": scene_hash(scene),
        "scene_content_sha256": scene_hash(scene, content_only=True),
        "units": "linear luminance, same scale as the scene's radiances",
    }
    if _is_colour(result):
        out["units"] = "linear channels, same scale as the scene's radiances; Y is luminance"
        out["channels"] = list(result.channels)
    out.update(result.meta)
    out["files"] = {k: p.name for k, p in paths.items()}
    out["file_contents"] = _file_contents(result, paths)
    out["ids_legend"] = records_json(result.legend)
    out["regions"] = records_json(result.regions)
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
        outs.write(paths["se"], lambda p: write_exr_channels(p, _se_channels(result)))
    if "batches" in paths:
        outs.write(paths["batches"], lambda p: write_exr_channels(p, _batch_channels(result)))
    outs.write(paths["exr"], lambda p: write_exr_channels(p, _exr_channels(result)))
    shown = display_rgb(result.channels, result.colour) if _is_colour(result) else None
    outs.write(paths["png"], lambda p: write_png(p, result.luminance if shown is None else shown))
    outs.write(paths["ids"], lambda p: write_ids_png(p, result.ids))
    outs.write(paths["json"], lambda p: p.write_text(text, encoding="utf-8"))


def read_bundle(path: str | Path) -> RenderResult:
    """Read a luminance or colour EXR and whatever of its bundle lies beside it (batches, SE, sidecar).

    A colour bundle (module docstring) gives a result with ``channels``, ``colour``, ``colour_stderr`` and
    ``colour_batches`` beside its Y (``luminance``, ``stderr``, ``batches``).
    """
    p = Path(path)
    prefix = prefix_of(p)
    bpath, spath, jpath = (Path(f"{prefix}{EXTENSIONS[k]}") for k in ("batches", "se", "json"))
    meta: dict[str, Any] = {}
    if jpath.is_file():
        try:
            meta = json.loads(jpath.read_text(encoding="utf-8"))
        except (ValueError, UnicodeDecodeError):
            raise SceneError(str(jpath), "sidecar is not valid JSON") from None
    chans = read_exr_channels(p, separate=True)
    names = _bundle_channels(chans, meta, p)
    lum, colour = _split(chans, names, p)
    se = colour_se = batches = colour_batches = None
    if spath.is_file():
        se, colour_se = _split(read_exr_channels(spath, separate=True), names, spath, need_y=False)
    if bpath.is_file():
        batches, colour_batches = _read_batches(bpath, lum.shape, names)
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
        channels=names,
        colour=colour,
        colour_stderr=colour_se,
        colour_batches=colour_batches,
    )


def _bundle_channels(chans: dict[str, np.ndarray], meta: dict[str, Any], where: Path) -> tuple[str, ...]:
    """The render's channels: the sidecar's ``channels``, else the first of :data:`COLOUR_CHANNELS` the EXR holds,
    else ``("Y",)``."""
    names = meta.get("channels")
    if names is not None:
        if not isinstance(names, list) or not names or not all(isinstance(c, str) for c in names):
            raise SceneError(str(where), f"sidecar's channels must be a list of channel names (got {names!r})")
        return tuple(names)
    return next((c for c in COLOUR_CHANNELS if all(k in chans for k in c)), ("Y",))


def _split(
    chans: dict[str, np.ndarray], names: tuple[str, ...], where: Path, *, need_y: bool = True
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(Y, (C, H, W) colour or None) of one file's channels; an RGB file's Y is :func:`rgb_luminance` where the file
    has none (``need_y``)."""
    missing = [c for c in (*names, *(() if "R" in names or not need_y else ("Y",))) if c not in chans]
    if missing:
        raise SceneError(str(where), f"has no {missing[0]!r} channel (has {', '.join(chans)})")
    if names == ("Y",):
        return chans["Y"], None
    colour = np.stack([chans[c] for c in names])
    y = chans.get("Y")
    if y is None and need_y:
        y = rgb_luminance(np.stack([chans[c] for c in "RGB"]))
    return y, colour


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


def _read_batches(path: Path, shape: tuple[int, ...], names: tuple[str, ...]) -> tuple[Any, Any]:
    """(batches (B, H, W) of Y, colour batches (B, C, H, W) or None) of a batches file; (None, None) without any."""
    ch = read_exr_channels(path, separate=True)
    if names == ("Y",):
        keys = sorted((k for k in ch if k.startswith("B") and k[1:].isdigit()), key=lambda k: int(k[1:]))
        batches = np.stack([ch[k] for k in keys]) if keys else None
        colour = None
    else:
        layers: dict[int, dict[str, np.ndarray]] = {}
        for key, img in ch.items():
            m = re.fullmatch(r"B(\d+)\.(\w+)", key)
            if m:
                layers.setdefault(int(m.group(1)), {})[m.group(2)] = img
        parts = [_split(layers[b], names, path) for b in sorted(layers)]
        batches = np.stack([y for y, _ in parts]) if parts else None
        colour = np.stack([c for _, c in parts]) if parts else None
    if batches is not None and batches.shape[1:] != shape:
        raise SceneError(
            str(path), f"batches are {batches.shape[2]}x{batches.shape[1]}, image is {shape[1]}x{shape[0]}"
        )
    return batches, colour
