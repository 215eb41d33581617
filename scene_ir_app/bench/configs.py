"""The bench's configurations: one small type per kind of tier, each with the ``run`` its child process calls.

Each names its tier of :data:`scene_ir_app.tiers.TIERS` (``tier``):

* :class:`MitsubaConfig` — a path-traced configuration of the ``reference`` tier
  (:class:`exporters.mitsuba.MitsubaOptions`, exact or published check textures); its ladder renders the
  rungs in one Mitsuba session (the tier's one render would reload the scene per rung);
* :class:`DenoisedConfig` — the ``denoised`` tier: repeated box-filtered renders, each denoised (in one session);
* :class:`PreviewConfig` — the ``preview`` tier, cold and warm (its ``render``);
* :class:`ViewerConfig` — one frame of the ``viewer`` tier in headless Chromium (its ``render``).

Seeds: rung r's batch j is batch ``r·BATCHES + j`` of :func:`scene_ir.stats.batch_seed` with the job's
base seed (a denoised rung: batch ``r·repeats + j``), so no two batches of a configuration share a seed.
"""

from __future__ import annotations

import dataclasses
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from exporters.mitsuba import MitsubaOptions, MitsubaSession, choose_variant, to_mitsuba_dict
from exporters.mitsuba.channels import channel_plan
from exporters.mitsuba.options import GUIDE_TRAINING
from scene_ir.colour_room import colour_twin
from scene_ir.ir import Scene
from scene_ir.scenefile import dumps, loads

__all__ = [
    "BATCHES",
    "UPSAMPLE",
    "PUBLISHED",
    "Job",
    "MitsubaConfig",
    "DenoisedConfig",
    "PreviewConfig",
    "ViewerConfig",
    "GuidedConfig",
    "Config",
    "CONFIGS",
    "config_from_json",
    "published_dict",
    "run_job",
]

#: Independent batches per rung of a Mitsuba configuration.
BATCHES = 4
#: The published stimulus upsampled each check to 100×100 texels.
UPSAMPLE = 100
#: How the published configuration renders (textures aside): llvm_ad_rgb (its expected image is
#: scalar_rgb's), independent sampler, Gaussian filter, unlimited depth, Mitsuba's emitter weights.
PUBLISHED = MitsubaOptions(variant="llvm_ad_rgb", max_depth=-1, env_sampling_weight=1.0)
#: The reference's default (llvm_ad_mono, environment sampling weight 0) on the bench's footing.
DEFAULT = PUBLISHED.overridden(variant="llvm_ad_mono", env_sampling_weight=0.0)


def _quiet(msg: str) -> None:
    """Notices are not bench results."""


@dataclass(frozen=True)
class Job:
    """One configuration's work as its child process gets it (JSON through a file).

    ``scene``: the scene file's text; ``config``: the configuration's ``to_json()``; ``ladder``: spp per
    rung; ``seed``: base seed; ``threads``: render threads; ``dir``: the folder for the rungs' images.
    """

    scene: str
    config: dict[str, Any]
    ladder: list[int]
    seed: int
    threads: int
    dir: str

    def to_json(self) -> dict[str, Any]:
        """The job as JSON data."""
        return dataclasses.asdict(self)


def _published_bitmap(grid: Any) -> np.ndarray:
    """A check grid as the published 8-bit texture: each check 100×100 texels, one channel, (H, W, 1) uint8."""
    codes = np.round(np.asarray(grid) * 255.0).astype(np.uint8)
    return np.kron(codes, np.ones((UPSAMPLE, UPSAMPLE), dtype=np.uint8))[..., None]


def published_dict(scene: Scene, d: dict[str, Any]) -> dict[str, Any]:
    """A copy of a plain Mitsuba dict whose exact check grids are the published 100× 8-bit bilinear textures."""
    out = dict(d)
    for obj in scene.shapes:
        if not obj.material.is_uniform:  # a check grid (only rectangles carry one)
            reflectance = {
                "type": "bitmap",
                "bitmap": _published_bitmap(obj.material.grid),
                "filter_type": "bilinear",
                "raw": True,
                "wrap_mode": "clamp",
            }
            bsdf = d[obj.name]["bsdf"]
            if bsdf["type"] == "twosided":
                bsdf = {**bsdf, "bsdf": {**bsdf["bsdf"], "reflectance": reflectance}}
            else:
                bsdf = {**bsdf, "reflectance": reflectance}
            out[obj.name] = {**d[obj.name], "bsdf": bsdf}
    return out


def _session(
    scene: Scene, options: MitsubaOptions, threads: int, textures: str = "grid", spp: int = 1
) -> MitsubaSession:
    """A :class:`MitsubaSession` of ``scene`` with ``options`` on ``threads`` threads (``textures``: grid or
    published)."""
    d = to_mitsuba_dict(scene, options, spp=spp)
    if textures == "published":
        d = published_dict(scene, d)
    return MitsubaSession(d, options.overridden(threads=threads))


def _activate(options: MitsubaOptions) -> None:
    """This child process's one variant (and the bench's own integrator when asked for)."""
    choose_variant(options.variant or "auto", notice=_quiet)
    if options.integrator == "splitpath":
        from scene_ir_app.integrators import register

        register()


@dataclass(frozen=True)
class MitsubaConfig:
    """A path-traced configuration. ``textures``: 'grid' (exact, nearest) or 'published' (100× 8-bit, bilinear)."""

    kind: ClassVar[str] = "mitsuba"
    tier: ClassVar[str] = "reference"
    name: str
    options: MitsubaOptions = PUBLISHED
    textures: str = "grid"
    note: str = ""
    #: "" (the scene as given), or "rgb" / "spectral": the scene's colour twin (the same image in that variant,
    #: :func:`scene_ir.colour_room.colour_twin`), whose rungs hold the Y of the film's channels.
    colour: str = ""

    @property
    def biased(self) -> bool:
        """True when the converged image differs from the published one."""
        return self.options.rfilter != "gaussian" or self.options.max_depth != -1

    def to_json(self) -> dict[str, Any]:
        """Kind, name, textures, the options' settings and the note."""
        return {
            "kind": self.kind,
            "name": self.name,
            "textures": self.textures,
            **self.options.to_json(),
            "note": self.note,
            **({"colour": self.colour} if self.colour else {}),
        }

    def session(self, scene: Scene, threads: int, spp: int = 1) -> MitsubaSession:
        """The configuration's session of ``scene`` (its colour twin when ``colour`` is set)."""
        return _session(self.scene_of(scene), self.options, threads, self.textures, spp)

    def scene_of(self, scene: Scene) -> Scene:
        """What this configuration renders: ``scene``, or its colour twin."""
        return colour_twin(scene, self.colour) if self.colour else scene

    def _render(self, scene: Scene, session: MitsubaSession) -> Callable[[int, int], np.ndarray] | None:
        """What renders one batch's luminance: the session's own, or Y of a colour film's channels."""
        if not self.colour:
            return None
        plan = channel_plan(self.scene_of(scene), session.options.variant, self.options.channels)
        return lambda seed, spp: plan.convert(session.render_image(seed, spp))[..., 0]

    def run(self, scene: Scene, job: Job) -> dict[str, Any]:
        """The ladder: each rung ``BATCHES`` batches; with the load and first-render (JIT) times, s."""
        t0 = time.perf_counter()
        _activate(self.options)
        split = int(dict(self.options.integrator_props).get("split", 1))
        out: dict[str, Any] = {"rungs": []}
        with self.session(scene, job.threads) as session:
            out["load_s"] = time.perf_counter() - t0
            out["jit_s"] = session.warm_up()  # first render: kernel compile (or cache load) + 1 spp
            for rung, spp in enumerate(job.ladder):
                per = max(1, spp // BATCHES // split)  # splitting: the same number of path continuations
                b = session.batches(job.seed, per, BATCHES, first=rung * BATCHES, render=self._render(scene, session))
                actual = session.sample_count() if self.options.sampler != "independent" else per
                name = f"rung{rung}.npy"
                np.save(Path(job.dir) / name, b.stack())  # binary: keeps the harness out of the peak RSS
                row = {"spp": actual * split * BATCHES, "spp_asked": spp, "time_s": sum(b.times_s), "batches": name}
                out["rungs"].append(row)
        return out


@dataclass(frozen=True)
class DenoisedConfig:
    """``render --denoise``: each rung ``repeats`` independent denoised renders (their spread: bias ± SE)."""

    kind: ClassVar[str] = "denoised"
    tier: ClassVar[str] = "denoised"
    name: str
    options: MitsubaOptions = DEFAULT.overridden(rfilter="box")
    repeats: int = 4
    note: str = ""
    train: Any = ()
    biased: ClassVar[bool] = True

    def to_json(self) -> dict[str, Any]:
        """Kind, name, repeats, the options' settings, the guide's training arguments and the note."""
        return {
            "kind": self.kind,
            "name": self.name,
            "repeats": self.repeats,
            **self.options.to_json(),
            "train": dict(self.train),
            "note": self.note,
        }

    def run(self, scene: Scene, job: Job) -> dict[str, Any]:
        """Time per rung is one render's: path tracing + guides + denoising + filter match (a guided render's
        training, ``setup_s``, is a one-off before the ladder, reported beside it)."""
        from exporters.mitsuba import denoise_luminance, denoised_image

        _activate(self.options)
        out: dict[str, Any] = {"rungs": []}
        with _session(scene, self.options, job.threads) as session:
            if self.train:
                out.update(_train_guide(session, dict(self.train), job, self.repeats))
            tj = time.perf_counter()
            session.warm_up()
            z = np.zeros((8, 8, 3), np.float32)
            denoise_luminance(z[..., 0], z, z)
            out["jit_s"] = time.perf_counter() - tj

            def denoised(seed: int, spp: int) -> np.ndarray:
                return denoised_image(scene, session.render(seed, spp), session.options)[0]

            for rung, spp in enumerate(job.ladder):
                b = session.batches(job.seed, spp, self.repeats, first=rung * self.repeats, render=denoised)
                name = f"rung{rung}.npy"
                np.save(Path(job.dir) / name, b.stack())
                note = f"{self.repeats} repeats"
                row = {"spp": spp, "time_s": float(np.mean(b.times_s)), "batches": name, "each": True, "note": note}
                out["rungs"].append(row)
        return out


@dataclass(frozen=True)
class _Deterministic:
    """A tier that is not a Monte Carlo estimate (biased, one image): its name and a note."""

    kind: ClassVar[str] = "deterministic"
    name: str
    note: str = ""
    biased: ClassVar[bool] = True

    def to_json(self) -> dict[str, Any]:
        """Kind, name and note."""
        return {"kind": self.kind, "name": self.name, "note": self.note}


@dataclass(frozen=True)
class PreviewConfig(_Deterministic):
    """The pyrender preview (deterministic): cold (bake computed) and warm (bake from the cache)."""

    kind: ClassVar[str] = "preview"
    tier: ClassVar[str] = "preview"

    def run(self, scene: Scene, job: Job) -> dict[str, Any]:
        """In this process and as a whole CLI process (interpreter start, imports, bake or cache, draw, files)."""
        from exporters.preview import PreviewOptions
        from scene_ir_app.tiers import tier

        wd = Path(job.dir)
        options = PreviewOptions(cache_dir=wd / "cache")
        cold = tier(self.tier).render(scene, options)
        warm = tier(self.tier).render(scene, options)
        np.save(wd / "rung0.npy", warm.luminance[None].astype(np.float32))
        scene_file = wd / "scene.json"
        scene_file.write_text(dumps(scene))
        process = []
        for run in ("cold", "warm"):
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "scene_ir_app.cli", "preview", str(scene_file), "-o", str(wd / f"cli_{run}")]
                + ["--cache", str(wd / "cli_cache")],
                check=True,
                capture_output=True,
            )
            process.append(time.perf_counter() - t0)
        rungs = [
            {"spp": 0, "time_s": p.meta["wall_s"], "process_s": proc, "bake_s": p.meta["bake_s"], "note": note}
            | {"batches": "rung0.npy"}
            for note, p, proc in (("cold", cold, process[0]), ("warm", warm, process[1]))
        ]
        return {"rungs": rungs, "jit_s": 0.0}


@dataclass(frozen=True)
class ViewerConfig(_Deterministic):
    """The browser viewer: its frame read back in float; time is the median frame (the bake is a one-off)."""

    kind: ClassVar[str] = "viewer"
    tier: ClassVar[str] = "viewer"

    def run(self, scene: Scene, job: Job) -> dict[str, Any]:
        """Thirty frames in headless Chromium; frame 0 (shader compilation) is the JIT time."""
        from scene_ir_app.tiers import ViewerOptions, tier

        wd = Path(job.dir)
        result = tier(self.tier).render(scene, ViewerOptions(frames=30, cache_dir=wd / "cache"))
        m = result.meta
        np.save(wd / "rung0.npy", result.luminance[None].astype(np.float32))
        rung = {
            "spp": 0,
            "time_s": m["frame_ms_median"] / 1000.0,
            "process_s": None,
            "bake_s": m["bake_s"],
            "note": f"median of {m['frames_timed']} frames; page ready in {m['load_ms'] / 1000:.2f} s",
            "batches": "rung0.npy",
        }
        return {"rungs": [rung], "jit_s": m["first_frame_ms"] / 1000.0}


def _train_guide(session: MitsubaSession, train: dict[str, Any], job: Job, per_rung: int) -> dict[str, Any]:
    """Train a guide for ``session``'s ``guidedpath`` integrator and set it: ``setup_s`` (training time, its
    kernel compile included) and the guide's record. Its seeds must be none of the ladder's batch seeds."""
    from exporters.mitsuba.guided import set_trained_guide
    from scene_ir.stats import batch_seed

    seeds = (batch_seed(job.seed, b) for b in range(len(job.ladder) * per_rung))
    ts = time.perf_counter()
    table = set_trained_guide(session.mitsuba_scene, seeds, "bench guide", **train)
    return {"setup_s": time.perf_counter() - ts, "guide": {k: v for k, v in table.meta.items() if k != "seeds"}}


@dataclass(frozen=True)
class GuidedConfig(MitsubaConfig):
    """The guided path tracer (#20, ``exporters.mitsuba.guided``): a guide trained in this process first, its
    time (``setup_s``, kernel compile included) added to the time to the published error; then the ladder.

    ``train``: keyword arguments of :func:`exporters.mitsuba.guided.train_guide` as (name, value) pairs.
    """

    kind: ClassVar[str] = "guided"
    train: Any = ()

    def to_json(self) -> dict[str, Any]:
        """The Mitsuba configuration's record and the training arguments."""
        return {**super().to_json(), "train": dict(self.train)}

    def run(self, scene: Scene, job: Job) -> dict[str, Any]:
        """Train (timed: ``setup_s``), then the ladder as :meth:`MitsubaConfig.run`."""
        t0 = time.perf_counter()
        _activate(self.options)
        out: dict[str, Any] = {"rungs": []}
        with self.session(scene, job.threads) as session:
            out["load_s"] = time.perf_counter() - t0
            out.update(_train_guide(session, dict(self.train), job, BATCHES))
            out["jit_s"] = session.warm_up()
            for rung, spp in enumerate(job.ladder):
                per = max(1, spp // BATCHES)
                b = session.batches(job.seed, per, BATCHES, first=rung * BATCHES, render=self._render(scene, session))
                name = f"rung{rung}.npy"
                np.save(Path(job.dir) / name, b.stack())
                note = f"guide training {out['setup_s']:.1f} s (added to the time to the published error)"
                out["rungs"].append(
                    {"spp": per * BATCHES, "spp_asked": spp, "time_s": sum(b.times_s), "batches": name, "note": note}
                )
        return out


Config = MitsubaConfig | DenoisedConfig | PreviewConfig | ViewerConfig | GuidedConfig
_KINDS: dict[str, Any] = {c.kind: c for c in (MitsubaConfig, DenoisedConfig, PreviewConfig, ViewerConfig, GuidedConfig)}


def config_from_json(data: dict[str, Any]) -> Config:
    """The configuration a ``to_json()`` describes."""
    data = dict(data)
    cls = _KINDS[data.pop("kind")]
    if cls in (MitsubaConfig, DenoisedConfig, GuidedConfig):
        names = {f.name for f in dataclasses.fields(cls)} - {"options"}
        own = {k: data.pop(k) for k in list(data) if k in names}
        return cls(**own, options=MitsubaOptions.from_json(data))
    return cls(**data)


def run_job(job: Job) -> dict[str, Any]:
    """Render one configuration's whole ladder (in the child process); adds its peak memory, MB."""
    out = config_from_json(job.config).run(loads(job.scene), job)
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def _mono(name: str, note: str, **changes: Any) -> MitsubaConfig:
    """A configuration on the default's footing (llvm_ad_mono, environment weight 0) with ``changes``."""
    return MitsubaConfig(name, DEFAULT.overridden(**changes), note=note)


#: Training of the guided tiers (:func:`exporters.mitsuba.guided.train_guide` arguments): the fine guide of
#: ``render --guided`` (16 × 32 bins, 4 passes of 2^20 paths) and the first session's coarse one (8 × 16, 3 × 2^18).
FINE_GUIDE = tuple(GUIDE_TRAINING.items())
COARSE_GUIDE = (("passes", 3), ("paths", 2**18), ("voxels", 16), ("nz", 8), ("nphi", 16), ("floor", 0.1))

CONFIGS: list[Config] = [
    MitsubaConfig(
        "published",
        PUBLISHED.overridden(variant="scalar_rgb"),
        textures="published",
        note="scalar_rgb, 100x upsampled 8-bit PNG checks, bilinear, independent, gaussian",
    ),
    MitsubaConfig(
        "scalar_rgb",
        PUBLISHED.overridden(variant="scalar_rgb"),
        note="exact check grid (nearest), otherwise as published",
    ),
    MitsubaConfig("llvm_rgb", note="llvm_ad_rgb, independent"),
    MitsubaConfig("llvm_mono", PUBLISHED.overridden(variant="llvm_ad_mono"), note="llvm_ad_mono, independent"),
    MitsubaConfig("llvm_stratified", PUBLISHED.overridden(sampler="stratified")),
    MitsubaConfig("llvm_multijitter", PUBLISHED.overridden(sampler="multijitter")),
    MitsubaConfig("llvm_orthogonal", PUBLISHED.overridden(sampler="orthogonal")),
    MitsubaConfig("llvm_ldsampler", PUBLISHED.overridden(sampler="ldsampler")),
    MitsubaConfig(
        "llvm_ld_envw",
        PUBLISHED.overridden(sampler="ldsampler", env_sampling_weight=0.1),
        note="ldsampler, environment emitter sampling_weight 0.1 (mostly occluded inside the room)",
    ),
    _mono(
        "llvm_mono_env0",
        "the reference default: llvm_ad_mono, independent, environment sampling weight 0 (unbiased)",
    ),
    _mono(
        "llvm_mono_envw01",
        "independent sampler, environment sampling weight 0.1 (the old -5.9% row used the ldsampler)",
        env_sampling_weight=0.1,
    ),
    MitsubaConfig(
        "env0_rgb_colour",
        DEFAULT.overridden(variant="llvm_ad_rgb", channels="RGB"),
        note="the default in llvm_ad_rgb on the scene's RGB twin (the same image): the cost of RGB colour",
        colour="rgb",
    ),
    MitsubaConfig(
        "env0_spectral_xyz",
        DEFAULT.overridden(variant="llvm_ad_spectral", channels="XYZ"),
        note="the default in llvm_ad_spectral + specfilm XYZ on the scene's spectral twin: the cost of spectra",
        colour="spectral",
    ),
    _mono("env0_power", "default + lamps weighted by power (equal lamps: same as uniform)", light_weights="power"),
    _mono("env0_rr1", "default, Russian roulette from depth 1", rr_depth=1),
    _mono("env0_rr3", "default, Russian roulette from depth 3", rr_depth=3),
    _mono("env0_rr10", "default, Russian roulette from depth 10", rr_depth=10),
    _mono(
        "env0_prb",
        "default estimator written in Python on Dr.Jit (mi.ad prb integrator, primal): JIT speed check",
        integrator="prb",
    ),
    _mono(
        "env0_splitpath",
        "default estimator in our own Python/Dr.Jit integrator (scene_ir_app.integrators), split 1",
        integrator="splitpath",
        integrator_props=(("split", 1),),
    ),
    _mono(
        "env0_split4",
        "our integrator, 4 path continuations per first hit (spp counts camera rays x 4)",
        integrator="splitpath",
        integrator_props=(("split", 4),),
    ),
    *(
        GuidedConfig(name, DEFAULT.overridden(integrator="guidedpath", integrator_props=props), note=note, train=train)
        for name, props, train, note in (
            (
                "env0_guided",
                (("alpha", 0.7),),
                FINE_GUIDE,
                "guided (#20), alpha 0.7 at every diffuse vertex, fine guide",
            ),
            (
                "env0_guided1",
                (("alpha", 0.7), ("guide_depth", 1)),
                FINE_GUIDE,
                "guided (#20), alpha 0.7 at the first diffuse vertex only, fine guide",
            ),
            (
                "env0_guided_coarse",
                (("alpha", 0.5),),
                COARSE_GUIDE,
                "guided (#20), alpha 0.5 at every diffuse vertex, the first session's coarse guide",
            ),
        )
    ),
    DenoisedConfig(
        "denoised", note="render --denoise: box filter, OIDN with albedo/normal guides, filter match (biased)"
    ),
    DenoisedConfig(
        "denoised_guided",
        DEFAULT.overridden(rfilter="box", integrator="guidedpath", integrator_props=(("alpha", 0.7),)),
        note="the guided render (env0_guided's estimator and guide), denoised as render --denoise (biased)",
        train=FINE_GUIDE,
    ),
    MitsubaConfig(
        "llvm_box",
        PUBLISHED.overridden(rfilter="box"),
        note="box filter: another converged image (biased vs published)",
    ),
    MitsubaConfig("llvm_depth5", PUBLISHED.overridden(max_depth=5), note="max_depth 5: biased (light paths cut)"),
    PreviewConfig("preview", note="pyrender preview (deterministic)"),
    ViewerConfig("viewer", note="three.js viewer, headless Chromium on SwiftShader; time = one frame"),
]
