"""Running the bench: the cached converged reference, one child process per configuration, and the rows."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.outputs import atomic_outputs
from scene_ir.raycast import id_map
from scene_ir.records import JsonRecord
from scene_ir.scenefile import dumps, scene_hash
from scene_ir.stats import PATCH_ROLES, interior, mean_se, region_masks
from scene_ir.tol import tol

from . import report
from .configs import BATCHES, CONFIGS, PUBLISHED, Config, Job, MitsubaConfig

__all__ = ["run_bench", "BenchRow", "REFERENCE_SEED", "REFERENCE_BATCHES", "JOB_SEED"]

#: Base seed of the converged reference (its batches: :func:`scene_ir.stats.batch_seed`).
REFERENCE_SEED = 7_000
#: Batches of the converged reference.
REFERENCE_BATCHES = 16
#: Base seed of every configuration's ladder.
JOB_SEED = 1


def _run_child(job: Job, tmp: Path) -> dict[str, Any]:
    """``python -m scene_ir_app.bench job.json out.json``: one configuration in its own process."""
    jf, of = tmp / "job.json", tmp / "out.json"
    jf.write_text(json.dumps(job.to_json()))
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run(
        [sys.executable, "-m", "scene_ir_app.bench", str(jf), str(of)],
        env=env,
        capture_output=True,
        text=True,
        timeout=3600,
    )
    if r.returncode != 0:
        raise SceneError(
            f"bench config '{job.config['name']}'", (r.stderr.strip().splitlines() or ["failed"])[-1][:300]
        )
    return json.loads(of.read_text())


def _save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with path.open("wb") as f:  # a file object: np.savez would append .npz to the temporary's name
        np.savez_compressed(f, **arrays)


def _reference(
    scene: Scene, spp: int, cache: Path, threads: int, progress: Callable[[str], None]
) -> dict[str, np.ndarray]:
    """Converged image of the published configuration (llvm variant: same expected image), cached by scene, size
    and spp."""
    key = f"{scene_hash(scene)[:16]}_{scene.camera.width}x{scene.camera.height}_{spp}"
    f = cache / f"reference_{key}.npz"
    if f.is_file():
        with np.load(f) as z:
            return {k: z[k] for k in z.files}
    nb = REFERENCE_BATCHES
    cfg = MitsubaConfig("reference", PUBLISHED, textures="published")
    with cfg.session(scene, threads, spp // nb) as session:
        t = time.perf_counter()
        done = session.batches(
            REFERENCE_SEED, spp // nb, nb, on_batch=lambda r: progress(f"reference batch {len(r.images)}/{nb}")
        )
    b = done.stack().astype(np.float64)
    ref = {
        "mean": b.mean(axis=0),
        "var_mean": b.var(axis=0, ddof=1) / nb,
        "spp": np.array(spp),
        "time_s": np.array(time.perf_counter() - t),
    }
    with atomic_outputs() as outs:
        outs.write(f, lambda p: _save_npz(p, ref))
    return ref


def _edge_mask(scene: Scene) -> np.ndarray:
    """Pixels within one pixel of a check edge or an object's outline (their 3×3 neighbours see another cell)."""
    from scene_ir.raycast import cell_map

    ids, cells = cell_map(scene)
    return ~interior(ids.astype(np.int64) * 1_000_000 + np.maximum(cells, 0), 1) & (ids > 0)


def _patch_masks(scene: Scene) -> dict[str, np.ndarray]:
    ids, _ = id_map(scene)
    regions = region_masks(scene, ids, interior(ids, 2))
    return {name: r.mask for name, r in regions.items() if r.role in PATCH_ROLES}


@dataclass(frozen=True)
class BenchRow(JsonRecord):
    """One rung of one configuration: its time, its errors against the reference and its efficiency.

    Attributes
    ----------
    config, note, biased
        The configuration's name, the rung's note, and whether the configuration is biased.
    spp, time_s, process_s
        Samples per pixel, render time (JIT excluded) and, where it differs, the whole process's time (s).
    jit_s, peak_rss_mb
        The configuration's first-render (JIT) time (s) and peak memory (MB).
    rel_mse, edge_rel_mse, flat_rel_mse
        Relative MSE against the reference (its noise subtracted): every pixel, check-edge and flat pixels.
    patches
        patch name -> (bias in % of the reference, its standard error in %).
    """

    config: str
    spp: int
    time_s: float
    jit_s: float
    peak_rss_mb: float
    rel_mse: float
    biased: bool
    note: str
    process_s: float | None
    patches: dict[str, tuple[float, float]]
    edge_rel_mse: float
    flat_rel_mse: float

    @property
    def efficiency(self) -> float:
        """1 / (relative MSE × time): constant for an unbiased configuration, higher is better."""
        return 1.0 / (max(self.rel_mse, tol.tiny) * self.time_s)

    def to_json(self) -> dict[str, Any]:
        """The row of ``bench.csv`` / ``bench.json``: ``<patch>_bias_pct`` and ``<patch>_se_pct`` per patch."""
        out: dict[str, Any] = {
            "config": self.config,
            "spp": self.spp,
            "time_s": self.time_s,
            "jit_s": self.jit_s,
            "peak_rss_mb": self.peak_rss_mb,
            "rel_mse": self.rel_mse,
            "biased": self.biased,
            "note": self.note,
            "process_s": self.process_s,
        }
        for name, (bias, se) in self.patches.items():
            out[f"{name}_bias_pct"] = bias
            out[f"{name}_se_pct"] = se
        out["edge_rel_mse"] = self.edge_rel_mse
        out["flat_rel_mse"] = self.flat_rel_mse
        out["efficiency"] = self.efficiency
        return out


@dataclass(frozen=True)
class _Yardstick:
    """What every rung is measured against: the reference's mean and noise, the patch and edge masks."""

    mean: np.ndarray
    var: np.ndarray
    patches: dict[str, np.ndarray]
    edges: np.ndarray

    @property
    def denom(self) -> float:
        """Mean squared reference luminance: relative MSE = MSE / this."""
        return float(np.mean(self.mean**2))

    def row(self, cfg: Config, res: dict[str, Any], rung: dict[str, Any], b: np.ndarray) -> BenchRow:
        """One row of the tables: time, errors (overall, per patch, edge and flat pixels) and efficiency."""
        # "each": the rung's images are independent whole renders (denoised): the error of one
        each = b if rung.get("each") else b.mean(axis=0)[None]
        sq = ((each - self.mean) ** 2).mean(axis=0)
        patches = {}
        for name, m in self.patches.items():
            rv = float(self.mean[m].mean())
            mean, se = mean_se(b[:, m].mean(axis=1))
            patches[name] = (100 * (mean - rv) / rv, 100 * (se or 0.0) / rv)
        edge, flat = (
            float(np.mean(sq[m] - self.var[m]) / np.mean(self.mean[m] ** 2))
            for m in (self.edges, ~self.edges & (self.mean > 0))
        )
        return BenchRow(
            config=cfg.name,
            spp=rung["spp"],
            time_s=rung["time_s"],
            jit_s=res["jit_s"],
            peak_rss_mb=res["peak_rss_mb"],
            rel_mse=float(np.mean(sq) - np.mean(self.var)) / self.denom,
            biased=cfg.biased,
            note=rung.get("note", ""),
            process_s=rung.get("process_s"),
            patches=patches,
            edge_rel_mse=edge,
            flat_rel_mse=flat,
        )


def _run_configs(
    scene: Scene, configs: list[Config], ladder: list[int], threads: int, ys: _Yardstick, progress: Any
) -> tuple[list[BenchRow], dict[str, Any]]:
    """Every configuration in its own child process: (rows, per-configuration record)."""
    rows: list[BenchRow] = []
    per_config: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as td:
        for cfg in configs:
            progress(f"config {cfg.name}")
            wd = Path(td) / cfg.name
            wd.mkdir()
            job = Job(dumps(scene), cfg.to_json(), list(ladder), JOB_SEED, threads, str(wd))
            res = _run_child(job, wd)
            per_config[cfg.name] = {
                "config": cfg.to_json(),
                "biased": cfg.biased,
                "jit_s": res["jit_s"],
                "peak_rss_mb": res["peak_rss_mb"],
                **({"setup_s": res["setup_s"], "guide": res.get("guide")} if "setup_s" in res else {}),
            }
            for rung in res["rungs"]:
                rows.append(ys.row(cfg, res, rung, np.load(wd / rung["batches"]).astype(np.float64)))
    return rows, per_config


def run_bench(
    scene: Scene,
    out_prefix: Path,
    *,
    quick: bool = False,
    ref_spp: int | None = None,
    ladder: list[int] | None = None,
    configs: list[Config] | None = None,
    threads: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the benchmark; write ``<prefix>.csv/.json/.png/.md``; return the results."""
    progress = progress or (lambda m: None)
    threads = threads or os.cpu_count() or 1
    ladder = ladder or ([16, 64, 256] if quick else [16, 64, 256, 1024])
    ref_spp = ref_spp or (4096 if quick else 16384)
    ref = _reference(scene, ref_spp, out_prefix.parent / "cache", threads, progress)
    ys = _Yardstick(ref["mean"], ref["var_mean"], _patch_masks(scene), _edge_mask(scene))
    rows, per_config = _run_configs(scene, configs or CONFIGS, ladder, threads, ys, progress)
    table = [r.to_json() for r in rows]
    result = {
        "machine": report.machine(threads),
        "scene": scene.name,
        "scene_sha256": scene_hash(scene),
        "width": scene.camera.width,
        "height": scene.camera.height,
        "reference": {
            "config": "published content, llvm_ad_rgb",
            "spp": int(ref["spp"]),
            "time_s": float(ref["time_s"]),
            "rel_mse_of_reference": float(np.mean(ref["var_mean"])) / ys.denom,
        },
        "ladder": ladder,
        "batches": BATCHES,
        "configs": per_config,
        "rows": table,
        "summary": report.summary(table, ladder, {k: v["setup_s"] for k, v in per_config.items() if "setup_s" in v}),
    }
    report.write(out_prefix, result)
    return result
