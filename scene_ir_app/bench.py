"""Speed against error: Mitsuba configurations, the preview and the browser viewer, measured side by side.

Every configuration renders the same scene at a ladder of sample counts, each
rung as ``BATCHES`` independent renders (their spread gives the standard
errors). Errors are measured against the converged image of the *published*
configuration (100× upsampled 8-bit check textures with bilinear filtering,
independent sampler, Gaussian reconstruction filter, unlimited depth), which
is rendered once at high spp and cached; its own noise is estimated from its
batches and subtracted from every MSE.

Each configuration runs in a child process, so that its peak memory (max RSS)
and its first-render (JIT) time are its own.
"""

from __future__ import annotations

import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exporters.mitsuba import load as em_load
from scene_ir.errors import SceneError
from scene_ir.ir import Diffuse, Rectangle, Scene
from scene_ir.raycast import id_map
from scene_ir.scenefile import dumps, loads, scene_hash
from scene_ir.stats import PATCH_ROLES, interior, mean_se, region_masks, render_batches
from scene_ir.tol import tol

__all__ = ["Config", "CONFIGS", "run_bench", "published_dict", "BATCHES"]

BATCHES = 4
UPSAMPLE = 100  # the published stimulus upsampled each check to 100×100 texels
REFERENCE_SEED = 7_000  # base seed of the converged reference (rungs use job seed · 1000 + rung)


@dataclass(frozen=True)
class Config:
    """One way of rendering. ``textures``: 'grid' (exact, nearest) or 'published' (100× 8-bit, bilinear)."""

    name: str
    kind: str = "mitsuba"  # or "preview"
    variant: str = "llvm_ad_rgb"
    sampler: str = "independent"
    rfilter: str = "gaussian"
    max_depth: int = -1
    textures: str = "grid"
    env_weight: float = 1.0
    rr_depth: int = 5
    light_weights: str = "uniform"
    integrator: str = "path"
    repeats: int = 1  # denoised: independent full renders per rung (for its bias ± SE)
    split: int = 1  # splitpath: continuations per first hit
    note: str = ""

    @property
    def biased(self) -> bool:
        """True when the converged image differs from the published one."""
        return self.kind in ("preview", "viewer", "denoised") or self.rfilter != "gaussian" or self.max_depth != -1


CONFIGS = [
    Config(
        "published",
        variant="scalar_rgb",
        textures="published",
        note="scalar_rgb, 100x upsampled 8-bit PNG checks, bilinear, independent, gaussian",
    ),
    Config("scalar_rgb", variant="scalar_rgb", note="exact check grid (nearest), otherwise as published"),
    Config("llvm_rgb", note="llvm_ad_rgb, independent"),
    Config("llvm_mono", variant="llvm_ad_mono", note="llvm_ad_mono, independent"),
    Config("llvm_stratified", sampler="stratified"),
    Config("llvm_multijitter", sampler="multijitter"),
    Config("llvm_orthogonal", sampler="orthogonal"),
    Config("llvm_ldsampler", sampler="ldsampler"),
    Config(
        "llvm_ld_envw",
        sampler="ldsampler",
        env_weight=0.1,
        note="ldsampler, environment emitter sampling_weight 0.1 (mostly occluded inside the room)",
    ),
    Config(
        "llvm_mono_env0",
        variant="llvm_ad_mono",
        env_weight=0.0,
        note="the reference default: llvm_ad_mono, independent, environment sampling weight 0 (unbiased)",
    ),
    Config(
        "llvm_mono_envw01",
        variant="llvm_ad_mono",
        env_weight=0.1,
        note="independent sampler, environment sampling weight 0.1 (the old -5.9% row used the ldsampler)",
    ),
    Config(
        "env0_power",
        variant="llvm_ad_mono",
        env_weight=0.0,
        light_weights="power",
        note="default + lamps weighted by power (equal lamps: same as uniform)",
    ),
    Config(
        "env0_rr1", variant="llvm_ad_mono", env_weight=0.0, rr_depth=1, note="default, Russian roulette from depth 1"
    ),
    Config(
        "env0_rr3", variant="llvm_ad_mono", env_weight=0.0, rr_depth=3, note="default, Russian roulette from depth 3"
    ),
    Config(
        "env0_rr10", variant="llvm_ad_mono", env_weight=0.0, rr_depth=10, note="default, Russian roulette from depth 10"
    ),
    Config(
        "env0_prb",
        variant="llvm_ad_mono",
        env_weight=0.0,
        integrator="prb",
        note="default estimator written in Python on Dr.Jit (mi.ad prb integrator, primal): JIT speed check",
    ),
    Config(
        "env0_splitpath",
        variant="llvm_ad_mono",
        env_weight=0.0,
        integrator="splitpath",
        note="default estimator in our own Python/Dr.Jit integrator (scene_ir_app.integrators), split 1",
    ),
    Config(
        "env0_split4",
        variant="llvm_ad_mono",
        env_weight=0.0,
        integrator="splitpath",
        split=4,
        note="our integrator, 4 path continuations per first hit (spp counts camera rays x 4)",
    ),
    Config(
        "denoised",
        kind="denoised",
        variant="llvm_ad_mono",
        env_weight=0.0,
        rfilter="box",
        repeats=4,
        note="render --denoise: box filter, OIDN with albedo/normal guides, filter match (biased)",
    ),
    Config("llvm_box", rfilter="box", note="box filter: another converged image (biased vs published)"),
    Config("llvm_depth5", max_depth=5, note="max_depth 5: biased (light paths cut)"),
    Config("preview", kind="preview", note="pyrender preview (deterministic)"),
    Config("viewer", kind="viewer", note="three.js viewer, headless Chromium on SwiftShader; time = one frame"),
]


def _published_bitmap(mi: Any, grid: np.ndarray) -> Any:
    codes = np.round(np.asarray(grid) * 255.0).astype(np.uint8)
    up = np.kron(codes, np.ones((UPSAMPLE, UPSAMPLE), dtype=np.uint8))
    return mi.Bitmap(up[..., None], pixel_format=mi.Bitmap.PixelFormat.Y)


def published_dict(scene: Scene, d: dict[str, Any], mi: Any) -> dict[str, Any]:
    """Replace the exact check grids of a Mitsuba dict with the published 100× 8-bit bilinear textures."""
    for obj in scene.shapes:
        if isinstance(obj, Rectangle) and isinstance(obj.material, Diffuse) and not obj.material.is_uniform:
            bsdf = d[obj.name]["bsdf"]
            inner = bsdf["bsdf"] if bsdf["type"] == "twosided" else bsdf
            inner["reflectance"] = {
                "type": "bitmap",
                "bitmap": _published_bitmap(mi, obj.material.grid),
                "filter_type": "bilinear",
                "raw": True,
                "wrap_mode": "clamp",
            }
    return d


def _mitsuba_dict(scene: Scene, cfg: Config, spp: int) -> Any:
    import exporters.mitsuba as em

    em.choose_variant(cfg.variant, notice=lambda m: None)
    import mitsuba as mi

    d = em.to_mitsuba_dict(
        scene,
        spp=spp,
        sampler=cfg.sampler,
        rfilter=cfg.rfilter,
        max_depth=cfg.max_depth,
        env_sampling_weight=cfg.env_weight,
        rr_depth=cfg.rr_depth,
        light_weights=cfg.light_weights,
        integrator=cfg.integrator,
    )
    if cfg.integrator == "splitpath":
        from scene_ir_app.integrators import register

        register()
        d["integrator"]["split"] = cfg.split
    if cfg.textures == "published":
        d = published_dict(scene, d, mi)
    return mi, d


def _worker(job: dict[str, Any]) -> dict[str, Any]:
    """Render one configuration's whole ladder (runs in the child process)."""
    scene = loads(job["scene"])
    cfg = Config(**job["config"])
    out: dict[str, Any] = {"rungs": []}
    t0 = time.perf_counter()
    if cfg.kind == "preview":
        _preview_rungs(scene, Path(job["dir"]), out)
    elif cfg.kind == "viewer":
        _viewer_rungs(scene, Path(job["dir"]), out)
    elif cfg.kind == "denoised":
        _denoised_rungs(scene, cfg, job, out)
    else:
        import drjit as dr

        mi, d = _mitsuba_dict(scene, cfg, 1)
        dr.set_thread_count(job["threads"])
        sc = em_load(d)
        tj = time.perf_counter()
        np.asarray(mi.render(sc, seed=10**6, spp=1))
        out["jit_s"] = time.perf_counter() - tj  # first render: kernel compile (or cache load) + 1 spp
        out["load_s"] = tj - t0

        def one(seed: int, n: int) -> np.ndarray:
            return np.asarray(mi.render(sc, seed=seed, spp=n), dtype=np.float32)[..., 0]

        for rung, spp in enumerate(job["ladder"]):
            per = max(1, spp // BATCHES // cfg.split)  # splitting: the same number of path continuations
            b = render_batches(one, job["seed"] * 1000 + rung, per, BATCHES)
            actual = int(sc.sensors()[0].sampler().sample_count()) if cfg.sampler != "independent" else per
            actual *= cfg.split
            name = f"rung{rung}.npy"
            np.save(Path(job["dir"]) / name, b.stack())  # binary: keeps the harness out of the peak RSS
            out["rungs"].append({"spp": actual * BATCHES, "spp_asked": spp, "time_s": sum(b.times_s), "batches": name})
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def _preview_rungs(scene: Scene, wd: Path, out: dict[str, Any]) -> None:
    """The preview, cold (bake computed) and warm (bake from the cache): in this process and as a whole CLI process."""
    from exporters.preview import render_preview

    cache = wd / "cache"
    cold = render_preview(scene, cache_dir=cache)
    warm = render_preview(scene, cache_dir=cache)
    out["jit_s"] = 0.0
    np.save(wd / "rung0.npy", warm.luminance[None].astype(np.float32))
    scene_file = wd / "scene.json"
    scene_file.write_text(dumps(scene))
    process = []
    for run in ("cold", "warm"):  # the whole command: interpreter start, imports, bake or cache, draw, shade, files
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "scene_ir_app.cli", "preview", str(scene_file), "-o", str(wd / f"cli_{run}")]
            + ["--cache", str(wd / "cli_cache")],
            check=True,
            capture_output=True,
        )
        process.append(time.perf_counter() - t0)
    for note, p, proc in (("cold", cold, process[0]), ("warm", warm, process[1])):
        out["rungs"].append(
            {
                "spp": 0,
                "time_s": p.meta["wall_s"],
                "process_s": proc,
                "bake_s": p.meta["bake_s"],
                "note": note,
                "batches": "rung0.npy",
            }
        )


def _denoised_rungs(scene: Scene, cfg: Config, job: dict[str, Any], out: dict[str, Any]) -> None:
    """Each rung: ``cfg.repeats`` independent denoised renders at the rung's spp (their spread: bias ± SE);
    time is one render's (path tracing + guides + denoising + filter match)."""
    import drjit as dr

    import exporters.mitsuba as em

    mi, d = _mitsuba_dict(scene, cfg, 1)
    dr.set_thread_count(job["threads"])
    sc = em_load(d)
    tj = time.perf_counter()
    np.asarray(mi.render(sc, seed=10**6, spp=1))
    em.denoise_luminance(np.zeros((8, 8), np.float32), np.zeros((8, 8, 3), np.float32), np.zeros((8, 8, 3), np.float32))
    out["jit_s"] = time.perf_counter() - tj
    for rung, spp in enumerate(job["ladder"]):
        imgs, times = [], []
        for r in range(cfg.repeats):
            t = time.perf_counter()
            raw = np.asarray(mi.render(sc, seed=(job["seed"] * 1000 + rung) * 100 + r, spp=spp), dtype=np.float32)
            imgs.append(em.denoised_image(scene, raw[..., 0])[0])
            times.append(time.perf_counter() - t)
        name = f"rung{rung}.npy"
        np.save(Path(job["dir"]) / name, np.stack(imgs).astype(np.float32))
        out["rungs"].append(
            {
                "spp": spp,
                "time_s": float(np.mean(times)),
                "batches": name,
                "each": True,
                "note": f"{cfg.repeats} repeats",
            }
        )


def _viewer_rungs(scene: Scene, wd: Path, out: dict[str, Any]) -> None:
    """The browser viewer: its frame read back in float; time is the median frame (the bake is a one-off)."""
    from scene_ir.bake import cached_bake
    from scene_ir_app import view

    t0 = time.perf_counter()
    b, _ = cached_bake(scene, wd / "cache")
    bake_s = time.perf_counter() - t0
    rep = view.snapshot_served(view.serve(view.site_files(scene, b)), frames=30)
    if rep["error"]:
        raise SceneError("bench viewer", rep["error"])
    frames = rep["frame_ms"][1:]  # frame 0 compiles the shaders
    out["jit_s"] = rep["frame_ms"][0] / 1000.0
    np.save(wd / "rung0.npy", rep["luminance"][None].astype(np.float32))
    out["rungs"].append(
        {
            "spp": 0,
            "time_s": float(np.median(frames)) / 1000.0,
            "process_s": None,
            "bake_s": bake_s,
            "note": f"median of {len(frames)} frames; page ready in {rep['info']['load_ms'] / 1000:.2f} s",
            "batches": "rung0.npy",
        }
    )


def _run_child(job: dict[str, Any], tmp: Path) -> dict[str, Any]:
    jf, of = tmp / "job.json", tmp / "out.json"
    jf.write_text(json.dumps(job))
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[1])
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
            f"bench config '{job['config']['name']}'", (r.stderr.strip().splitlines() or ["failed"])[-1][:300]
        )
    return json.loads(of.read_text())


def _reference(scene: Scene, spp: int, cache: Path, threads: int, progress: Any) -> dict[str, np.ndarray]:
    """Converged image of the published configuration (llvm variant: same expected image), cached."""
    key = f"{scene_hash(scene)[:16]}_{scene.camera.width}x{scene.camera.height}_{spp}"
    f = cache / f"reference_{key}.npz"
    if f.is_file():
        z = np.load(f)
        return {k: z[k] for k in z.files}
    import drjit as dr

    cfg = Config("reference", textures="published")
    nb = 16
    mi, d = _mitsuba_dict(scene, cfg, spp // nb)
    dr.set_thread_count(threads)
    sc = em_load(d)
    t = time.perf_counter()

    def one(seed: int, n: int) -> np.ndarray:
        return np.asarray(mi.render(sc, seed=seed, spp=n), dtype=np.float32)[..., 0]

    done = render_batches(
        one, REFERENCE_SEED, spp // nb, nb, on_batch=lambda r: progress(f"reference batch {len(r.images)}/{nb}")
    )
    b = done.stack().astype(np.float64)
    ref = {
        "mean": b.mean(axis=0),
        "var_mean": b.var(axis=0, ddof=1) / nb,
        "spp": np.array(spp),
        "time_s": np.array(time.perf_counter() - t),
    }
    cache.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(f, **ref)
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


def run_bench(
    scene: Scene,
    out_prefix: Path,
    *,
    quick: bool = False,
    ref_spp: int | None = None,
    ladder: list[int] | None = None,
    configs: list[Config] | None = None,
    threads: int | None = None,
    progress: Any = None,
) -> dict[str, Any]:
    """Run the benchmark; write ``<prefix>.csv/.json/.png/.md``; return the results."""
    progress = progress or (lambda m: None)
    threads = threads or os.cpu_count() or 1
    ladder = ladder or ([16, 64, 256] if quick else [16, 64, 256, 1024])
    ref_spp = ref_spp or (4096 if quick else 16384)
    configs = configs or CONFIGS
    cache = out_prefix.parent / "cache"
    ref = _reference(scene, ref_spp, cache, threads, progress)
    r_mean, r_var = ref["mean"], ref["var_mean"]
    denom = float(np.mean(r_mean**2))
    masks = _patch_masks(scene)
    edges = _edge_mask(scene)
    rows: list[dict[str, Any]] = []
    per_config: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as td:
        for cfg in configs:
            progress(f"config {cfg.name}")
            wd = Path(td) / cfg.name
            wd.mkdir()
            job = {
                "scene": dumps(scene),
                "config": asdict(cfg),
                "ladder": ladder,
                "seed": 1,
                "threads": threads,
                "dir": str(wd),
            }
            res = _run_child(job, wd)
            per_config[cfg.name] = {
                "config": asdict(cfg),
                "biased": cfg.biased,
                "jit_s": res["jit_s"],
                "peak_rss_mb": res["peak_rss_mb"],
            }
            for rung in res["rungs"]:
                b = np.load(wd / rung["batches"]).astype(np.float64)
                # "each": the rung's images are independent whole renders (denoised): the error of one
                each = b if rung.get("each") else b.mean(axis=0)[None]
                sq = ((each - r_mean) ** 2).mean(axis=0)
                mse = float(np.mean(sq) - np.mean(r_var))
                row: dict[str, Any] = {
                    "config": cfg.name,
                    "spp": rung["spp"],
                    "time_s": rung["time_s"],
                    "jit_s": res["jit_s"],
                    "peak_rss_mb": res["peak_rss_mb"],
                    "rel_mse": mse / denom,
                    "biased": cfg.biased,
                    "note": rung.get("note", ""),
                    "process_s": rung.get("process_s"),
                }
                for name, m in masks.items():
                    rv = float(r_mean[m].mean())
                    mean, se = mean_se(b[:, m].mean(axis=1))
                    row[f"{name}_bias_pct"] = 100 * (mean - rv) / rv
                    row[f"{name}_se_pct"] = 100 * (se or 0.0) / rv
                for part, m in (("edge", edges), ("flat", ~edges & (r_mean > 0))):
                    row[f"{part}_rel_mse"] = float(np.mean(sq[m] - r_var[m]) / np.mean(r_mean[m] ** 2))
                row["efficiency"] = 1.0 / (max(row["rel_mse"], tol.tiny) * row["time_s"])
                rows.append(row)
    summary = _summary(rows, ladder)
    result = {
        "machine": _machine(threads),
        "scene": scene.name,
        "scene_sha256": scene_hash(scene),
        "width": scene.camera.width,
        "height": scene.camera.height,
        "reference": {
            "config": "published content, llvm_ad_rgb",
            "spp": int(ref["spp"]),
            "time_s": float(ref["time_s"]),
            "rel_mse_of_reference": float(np.mean(r_var)) / denom,
        },
        "ladder": ladder,
        "batches": BATCHES,
        "configs": per_config,
        "rows": rows,
        "summary": summary,
    }
    _write(out_prefix, result)
    return result


def _summary(rows: list[dict[str, Any]], ladder: list[int]) -> dict[str, Any]:
    """Per configuration: rel_mse × time (constant when unbiased: lower is better), slope, speed-up at equal error."""
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by.setdefault(r["config"], []).append(r)
    out: dict[str, Any] = {}
    pub = by.get("published")
    target = None
    if pub:
        k = float(np.median([r["rel_mse"] * r["spp"] for r in pub if r["rel_mse"] > 0]))
        target = k / 4096.0  # rel_mse of the published 4096-spp render (variance-dominated, ∝ 1/spp)
    for name, rs in by.items():
        rs = [r for r in rs if r["rel_mse"] > 0]
        entry: dict[str, Any] = {}
        if len(rs) >= 2 and rs[0]["spp"] > 0:
            x = np.log([r["spp"] for r in rs])
            y = np.log([r["rel_mse"] for r in rs])
            entry["mse_slope"] = float(np.polyfit(x, y, 1)[0])
        if rs and rs[0]["spp"] > 0:
            t_per_spp = float(np.median([r["time_s"] / r["spp"] for r in rs]))
            entry["time_per_spp_s"] = t_per_spp
            if target is not None:
                # unbiased: rel_mse ≈ c/spp, so spp needed = c/target (measured c at the largest rung)
                last = rs[-1]
                floor = min(r["rel_mse"] for r in rs)
                if floor <= target or not any(r["biased"] for r in rs):
                    c = last["rel_mse"] * last["spp"]
                    entry["spp_to_published_4096_error"] = c / target
                    entry["time_to_published_4096_error_s"] = c / target * t_per_spp
                else:
                    entry["time_to_published_4096_error_s"] = None  # its bias floor lies above the target
        out[name] = entry
    if target is not None and "published" in out and out["published"].get("time_to_published_4096_error_s"):
        tp = out["published"]["time_to_published_4096_error_s"]
        for e in out.values():
            t = e.get("time_to_published_4096_error_s")
            e["speedup_vs_published"] = tp / t if t else None
        out["_target_rel_mse"] = target
    return out


def _machine(threads: int) -> dict[str, Any]:
    import platform

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "threads": threads,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def _write(prefix: Path, result: dict[str, Any]) -> None:
    from scene_ir.outputs import atomic_outputs

    rows = result["rows"]
    fields = list(rows[0].keys()) if rows else []

    def write_csv(p: Path) -> None:
        with p.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(rows)

    with atomic_outputs() as outs:
        outs.write(Path(f"{prefix}.csv"), write_csv)
        outs.write(Path(f"{prefix}.json"), lambda p: p.write_text(json.dumps(result, indent=1) + "\n"))
        outs.write(Path(f"{prefix}.md"), lambda p: p.write_text(markdown(result)))
        outs.write(Path(f"{prefix}.png"), lambda p: _plot(p, result))


def markdown(result: dict[str, Any]) -> str:
    """The results as a markdown table."""
    m = result["machine"]
    s = result["summary"]
    lines = [
        f"# Speed against error: {result['scene']} at {result['width']}x{result['height']}",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores ({m['threads']} threads), Python {m['python']}.",
        f"Reference: the published configuration's content rendered with llvm_ad_rgb at {result['reference']['spp']} "
        f"spp in {result['reference']['time_s']:.0f} s; its own relative MSE "
        f"{result['reference']['rel_mse_of_reference']:.2e} is subtracted from every MSE.",
        f"Each rung: {result['batches']} independent batches. Error target: the published configuration at "
        f"4096 spp, relative MSE {s.get('_target_rel_mse', float('nan')):.2e}.",
        "",
        "| config | spp | time s | JIT s | peak MB | rel. MSE | std. patch bias % (± SE) | comp. patch bias % (± SE) "
        "| efficiency |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        sb = f"{r.get('standard_bias_pct', float('nan')):+.2f} ± {r.get('standard_se_pct', float('nan')):.2f}"
        cb = f"{r.get('comparison_bias_pct', float('nan')):+.2f} ± {r.get('comparison_se_pct', float('nan')):.2f}"
        lines.append(
            f"| {r['config']}{' (' + r['note'] + ')' if r.get('note') else ''} | {r['spp']} | {r['time_s']:.2f}"
            f"{' (process ' + format(r['process_s'], '.2f') + ')' if r.get('process_s') else ''} "
            f"| {r['jit_s']:.2f} | {r['peak_rss_mb']:.0f} "
            f"| {r['rel_mse']:.3e} | {sb} | {cb} | {r['efficiency']:.3g} |"
        )
    lines += [
        "",
        "| config | MSE slope vs spp | s per spp | time to the published 4096-spp error | speed-up |",
        "|---|---|---|---|---|",
    ]
    for name, e in s.items():
        if name.startswith("_"):
            continue
        t = e.get("time_to_published_4096_error_s")
        sp = e.get("speedup_vs_published")
        t_txt = f"{t:.1f} s" if t else "not reached (bias floor)"
        sp_txt = f"{sp:.1f}×" if sp else "-"
        slope = e.get("mse_slope", float("nan"))
        lines.append(f"| {name} | {slope:.2f} | {e.get('time_per_spp_s', float('nan')):.4f} | {t_txt} | {sp_txt} |")
    return "\n".join(lines) + "\n"


def _plot(path: Path, result: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6), dpi=100)
    by: dict[str, list[dict[str, Any]]] = {}
    for r in result["rows"]:
        by.setdefault(r["config"], []).append(r)
    for name, rs in by.items():
        t = [r["time_s"] for r in rs]
        e = [max(r["rel_mse"], 1e-12) for r in rs]
        if name == "published":
            ax.plot(t, e, "o-", color="k", lw=3, label=name + " (highlighted)", zorder=5)
        elif name == "llvm_mono_env0":
            ax.plot(t, e, "o-", color="#e07000", lw=3, label=name + " (the default)", zorder=4)
        elif name == "preview":
            ax.plot(t, e, "*", ms=14, color="#c03030", label=name)
        elif name == "viewer":
            ax.plot(t, e, "P", ms=12, color="#2060c0", label=name + " (one frame)")
        elif name == "denoised":
            ax.plot(t, e, "D-", ms=7, lw=2, color="#20a060", label=name + " (biased)")
        else:
            ax.plot(
                t,
                e,
                "o-" if not rs[0]["biased"] else "s--",
                lw=1.2,
                label=name + (" (biased)" if rs[0]["biased"] else ""),
            )
    tgt = result["summary"].get("_target_rel_mse")
    if tgt:
        ax.axhline(tgt, color="k", ls=":", lw=1, label="published @ 4096 spp")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("render time, s (JIT excluded)")
    ax.set_ylabel("relative MSE vs converged published image")
    ax.set_title(f"{result['scene']} {result['width']}x{result['height']}, {result['machine']['cores']} cores")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(str(path), format="png")
    plt.close(fig)


if __name__ == "__main__":  # child process: python -m scene_ir_app.bench job.json out.json
    job_path, out_path = sys.argv[1], sys.argv[2]
    Path(out_path).write_text(json.dumps(_worker(json.loads(Path(job_path).read_text()))))
