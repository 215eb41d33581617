"""``render --comparison-response`` files and ``scene-ir comparison``: the stimulus at any comparison albedo.

``render SCENE -o OUT --comparison-response`` writes, beside the usual bundle,
``OUT.response.exr`` (channels C0 … C3: per-pixel means over the batches of the
light of paths with k = 0, 1, 2 and ≥ 3 reflections off the comparison patch)
and ``OUT.response.batches.exr`` (channel ``C{k}_B{b}``: channel k of batch b);
the sidecar's ``comparison_response`` names the patch and its albedo α₀.
``comparison OUT --albedo A -o IMG`` synthesises I(A) = Σ_k C_k (A/α₀)^k from
the batches, with per-pixel standard errors: ``IMG.exr``, ``IMG.se.exr``,
``IMG.batches.exr`` and ``IMG.json``.

A colour response (an RGB or spectral render; its sidecar record has ``components``) synthesises the render's
channels (e.g. X, Y, Z) at ``--reflectance R`` (``0.4``, ``r,g,b``, ``{"rgb": …}``, ``{"spectrum": …}`` or a JSON
file; ``--albedo A`` is the flat reflectance A): ``IMG.exr``/``IMG.se.exr`` hold one channel per render channel
(and Y), ``IMG.batches.exr`` layers ``B{b}.X`` …, and ``IMG.json`` each object's channel means ± SE and (x, y).
A spectrum on an RGB response is its linear Rec. 709 RGB under the equal-energy white (recorded in the
sidecar's ``approximations``); RGB on a spectral response is refused (its spectrum is not defined).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir import __version__
from scene_ir.bundle import (
    EXTENSIONS,
    parse_response_channel,
    parse_response_key,
    prefix_of,
    response_paths,
    stored_batches,
)
from scene_ir.colour import is_grey, rgb_to_xyz
from scene_ir.errors import SceneError
from scene_ir.images import read_exr_channels, write_exr, write_exr_channels
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.response import check_albedo, colour_factors, parse_reflectance, synthesize, synthesize_colour, value_json
from scene_ir.stats import chromaticity, mean_se, pixel_stats

from .cli_args import number

__all__ = ["read_response", "cmd_comparison", "add_comparison"]


def read_response(output: str | Path) -> tuple[dict[str, Any], np.ndarray]:
    """The sidecar record and (B, K, H, W) batches of a render made with ``--comparison-response``."""
    prefix = prefix_of(output)
    side = Path(f"{prefix}.json")
    if not side.is_file():
        raise SceneError(str(side), "no such file (the sidecar of a render --comparison-response)")
    try:
        record = json.loads(side.read_text(encoding="utf-8"))["comparison_response"]
    except (ValueError, KeyError, TypeError):
        raise SceneError(str(side), "has no comparison_response: render with --comparison-response") from None
    where = response_paths(prefix, check=False)["response_batches"]
    if record.get("components") is not None:
        return record, _colour_batches(where, record)
    chans = read_exr_channels(where)
    names = list(record["channels"])
    found = {}
    for key, img in chans.items():
        parsed = parse_response_channel(key)
        if parsed and parsed[0] in names:
            found[(parsed[1], names.index(parsed[0]))] = img
    n = 1 + max((b for b, _ in found), default=-1)
    if n < 2 or len(found) != n * len(names):
        raise SceneError(str(where), f"expected channels C0_B0 … for {len(names)} channels")
    batches = np.stack([np.stack([found[(b, k)] for k in range(len(names))]) for b in range(n)])
    return record, batches


def _colour_batches(where: Path, record: dict[str, Any]) -> np.ndarray:
    """(B, K, M, H, W) batches of a colour response's ``.response.batches.exr``."""
    names, comps = list(record["channels"]), list(record["components"])
    found = {}
    for key, img in read_exr_channels(where, separate=True).items():
        parsed = parse_response_key(key)
        if parsed and parsed[0] in names and parsed[1] in comps:
            found[(parsed[2], names.index(parsed[0]), comps.index(parsed[1]))] = img
    n = 1 + max((b for b, _, _ in found), default=-1)
    if n < 2 or len(found) != n * len(names) * len(comps):
        raise SceneError(str(where), f"expected channels C0_{comps[0]}_B0 … for {len(names)}x{len(comps)} channels")
    return np.stack([[[found[(b, k, m)] for m in range(len(comps))] for k in range(len(names))] for b in range(n)])


def cmd_comparison(args: argparse.Namespace) -> int:
    if (args.albedo is None) == (args.reflectance is None):
        raise SceneError("comparison", "give --albedo A or --reflectance R (one of them)")
    value = check_albedo(args.albedo) if args.albedo is not None else parse_reflectance(args.reflectance)
    prefix = prefix_of(args.output)
    paths = {k: Path(f"{prefix}{EXTENSIONS[k]}") for k in ("exr", "se", "batches", "json")}
    for p in paths.values():
        check_writable(p)
    record, batches = read_response(args.response)
    if record.get("components") is not None:
        return _colour(args, value, record, batches, paths)
    if not is_grey(value):
        raise SceneError(
            "--reflectance",
            "the response is grey (luminance only): give a grey value, or render "
            "the scene with colour (an RGB or spectral patch or light) for a coloured patch",
        )
    albedo = value
    t0 = time.perf_counter()
    per_batch = synthesize(batches, albedo, record["albedo0"])
    mean, se = (x.astype(np.float32) for x in pixel_stats(per_batch))
    synth_s = time.perf_counter() - t0
    meta = {
        "tool": f"scene-ir {__version__}",
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "source": str(prefix_of(args.response)),
        "patch": record["patch"],
        "albedo": albedo,
        "albedo0": record["albedo0"],
        "ratio": albedo / record["albedo0"],
        "batches": int(len(batches)),
        "synthesis_s": synth_s,
        "synthesis": record.get("synthesis"),
        "files": {k: p.name for k, p in paths.items()},
    }
    text = json.dumps(meta, indent=1) + "\n"
    with atomic_outputs() as outs:
        outs.write(paths["exr"], lambda p: write_exr(p, mean))
        outs.write(paths["se"], lambda p: write_exr(p, se))
        outs.write(paths["batches"], lambda p: write_exr_channels(p, stored_batches(per_batch)))
        outs.write(paths["json"], lambda p: p.write_text(text, encoding="utf-8"))
    print(
        f"synthesised {record['patch']} at albedo {albedo:g} (rendered at {record['albedo0']:g}) from "
        f"{len(batches)} batches in {synth_s * 1000:.1f} ms"
    )
    print("wrote " + " ".join(str(p) for p in paths.values()))
    return 0


def _colour(args: argparse.Namespace, value: Any, record: dict, batches: np.ndarray, paths: dict) -> int:
    """``comparison`` of a colour response: the render's channels at reflectance ``value``, with SE and regions."""
    t0 = time.perf_counter()
    factors, approx = colour_factors(record, value)
    chans, y = synthesize_colour(batches, record, factors)  # (B, C, H, W), (B, H, W)
    names = list(record["render_channels"])
    layers = {n: chans[:, i] for i, n in enumerate(names)}
    if "Y" not in names:
        layers["Y"] = y
    stats = {n: [x.astype(np.float32) for x in pixel_stats(b)] for n, b in layers.items()}
    synth_s = time.perf_counter() - t0
    per_batch = {f"B{b}.{n}": v[b].astype(np.float32) for b in range(len(batches)) for n, v in layers.items()}
    meta = {
        "tool": f"scene-ir {__version__}",
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "source": str(prefix_of(args.response)),
        "patch": record["patch"],
        "reflectance": value_json(value),
        "reflectance0": record["reflectance0"],
        "channels": names,
        "approximations": approx,
        "batches": int(len(batches)),
        "synthesis_s": synth_s,
        "synthesis": record.get("synthesis"),
        "regions": _regions(args.response, layers),
        "files": {k: p.name for k, p in paths.items()},
    }
    text = json.dumps(meta, indent=1) + "\n"
    with atomic_outputs() as outs:
        outs.write(paths["exr"], lambda p: write_exr_channels(p, {n: m for n, (m, _) in stats.items()}))
        outs.write(paths["se"], lambda p: write_exr_channels(p, {n: e for n, (_, e) in stats.items()}))
        outs.write(paths["batches"], lambda p: write_exr_channels(p, per_batch))
        outs.write(paths["json"], lambda p: p.write_text(text, encoding="utf-8"))
    print(
        f"synthesised {record['patch']} at reflectance {args.reflectance or args.albedo} in {', '.join(names)} "
        f"from {len(batches)} batches in {synth_s * 1000:.1f} ms"
    )
    print("wrote " + " ".join(str(p) for p in paths.values()))
    return 0


def _regions(response: str, layers: dict[str, np.ndarray]) -> dict[str, Any]:
    """Each object of the render's id map: every channel's mean ± SE and CIE (x, y) ± SE, from the batches."""
    import imageio.v3 as iio

    prefix = prefix_of(response)
    ids_path, side = Path(f"{prefix}{EXTENSIONS['ids']}"), Path(f"{prefix}.json")
    if not ids_path.is_file():
        return {}
    ids = np.asarray(iio.imread(str(ids_path)))
    legend = json.loads(side.read_text(encoding="utf-8")).get("ids_legend", {})
    xyz = _xyz(layers)
    out = {}
    for key, entry in legend.items():
        mask = ids == int(key)
        if int(key) == 0 or not mask.any():
            continue
        rec: dict[str, Any] = {"role": entry.get("role"), "pixels": int(mask.sum())}
        rec.update({n: list(mean_se(b[:, mask].mean(axis=1))) for n, b in layers.items()})
        if xyz is not None:
            rec["chromaticity"] = {k: list(v) for k, v in chromaticity(xyz[:, :, mask].mean(axis=2)).items()}
        out[entry["name"]] = rec
    return out


def _xyz(layers: dict[str, np.ndarray]) -> np.ndarray | None:
    """(B, 3, H, W) XYZ of the synthesised channels, or None (L, M, S)."""
    if all(c in layers for c in "XYZ"):
        return np.stack([layers[c] for c in "XYZ"], axis=1)
    if all(c in layers for c in "RGB"):
        return np.einsum("ij,bjhw->bihw", rgb_to_xyz("linear-rec709"), np.stack([layers[c] for c in "RGB"], 1))
    return None


def add_comparison(sub) -> None:
    """The ``comparison`` subcommand."""
    s = sub.add_parser("comparison", help="the image at another comparison-patch albedo, from a response render")
    s.add_argument("response", help="prefix (or .exr) of a render made with --comparison-response")
    s.add_argument(
        "--albedo", type=number, help="the comparison patch's albedo, in [0, 1] (colour: a flat reflectance)"
    )
    s.add_argument(
        "--reflectance",
        help="the patch's reflectance for a colour response: 0.4, r,g,b (linear Rec. 709), JSON as in a scene file "
        '({"rgb": [...]}, {"spectrum": [[nm, v], ...]}) or a JSON file',
    )
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.se.exr/.batches.exr/.json")
    s.set_defaults(func=cmd_comparison)
