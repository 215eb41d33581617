"""``render --comparison-response`` files and ``scene-ir comparison``: the stimulus at any comparison albedo.

``render SCENE -o OUT --comparison-response`` writes, beside the usual bundle,
``OUT.response.exr`` (channels C0 … C3: per-pixel means over the batches of the
light of paths with k = 0, 1, 2 and ≥ 3 reflections off the comparison patch)
and ``OUT.response.batches.exr`` (channel ``C{k}_B{b}``: channel k of batch b);
the sidecar's ``comparison_response`` names the patch and its albedo α₀.
``comparison OUT --albedo A -o IMG`` synthesises I(A) = Σ_k C_k (A/α₀)^k from
the batches, with per-pixel standard errors: ``IMG.exr``, ``IMG.se.exr``,
``IMG.batches.exr`` and ``IMG.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir import __version__
from scene_ir.bundle import EXTENSIONS, parse_response_channel, prefix_of, response_paths, stored_batches
from scene_ir.errors import SceneError
from scene_ir.images import read_exr_channels, write_exr, write_exr_channels
from scene_ir.outputs import atomic_outputs, check_writable
from scene_ir.response import check_albedo, synthesize
from scene_ir.stats import pixel_stats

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


def cmd_comparison(args: argparse.Namespace) -> int:
    albedo = check_albedo(args.albedo)
    prefix = prefix_of(args.output)
    paths = {k: Path(f"{prefix}{EXTENSIONS[k]}") for k in ("exr", "se", "batches", "json")}
    for p in paths.values():
        check_writable(p)
    record, batches = read_response(args.response)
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


def add_comparison(sub) -> None:
    """The ``comparison`` subcommand."""
    s = sub.add_parser("comparison", help="the image at another comparison-patch albedo, from a response render")
    s.add_argument("response", help="prefix (or .exr) of a render made with --comparison-response")
    s.add_argument("--albedo", type=number, required=True, help="the comparison patch's albedo, in [0, 1]")
    s.add_argument("-o", "--output", required=True, help="output prefix: writes PREFIX.exr/.se.exr/.batches.exr/.json")
    s.set_defaults(func=cmd_comparison)
