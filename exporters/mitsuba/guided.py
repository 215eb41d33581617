"""Guided path tracing (#20): Mitsuba's ``path`` estimator whose diffuse vertices sample a guided mixture.

At a vertex whose BSDF is smooth and has no delta lobe (the room's walls and patches), the continuation
direction is drawn from the one-sample mixture

    p_mix(ω) = (1 − α) · p_bsdf(ω) + α · p_guide(cell, ω),

cosine (BSDF) sampling with probability 1 − α, the guide's piecewise-constant distribution of the vertex's
cell (:class:`exporters.mitsuba.guide.GuideTable`) with probability α. The throughput weight is
f·cos / p_mix, and p_mix is the BSDF-side density in both MIS weights: emitter hits against next-event
estimation, and next-event estimation against the mixture. With α < 1 the mixture keeps the BSDF's support,
so the estimate is unbiased for any guide; the guide only changes the variance. Other vertices (the spheres'
plastic coat, lamps) are sampled by their BSDF as in ``path``. Russian roulette is ``path``'s.

The guide is a file (``guide`` property: an ``.npz`` of :meth:`GuideTable.save`) made by :func:`train_guide`:
short passes of this estimator from the camera, each recording at every guided vertex the radiance that
arrived along the sampled direction (the path's later contributions divided by the throughput) times the
cosine, divided by the direction's density (Müller et al. 2017's record), summed per (cell, bin). Training
uses its own seeds (:data:`TRAIN_SEED_BASE`); the render's batches are independent of it and of each other.

Properties: ``guide`` (path; empty: uniform over the sphere on a 1-voxel grid), ``alpha`` (default 0.5),
``guide_depth`` (guide vertices of depth < this; -1: every vertex, the default), ``max_depth``, ``rr_depth``.
The integrator is registered lazily by :func:`exporters.mitsuba.load` for a dict that names it.
"""

from __future__ import annotations

import math
import time
from typing import Any

# Module globals, not closures: @dr.syntax recompiles methods against their module's globals.
import drjit as dr
import mitsuba as mi
import numpy as np

from scene_ir.errors import SceneError

from .guide import GuideTable
from .pathsteps import emission, lum, mis, register_integrator, roulette

__all__ = [
    "INTEGRATOR",
    "TRAIN_SEED_BASE",
    "DEFAULT_ALPHA",
    "register",
    "DrGuide",
    "train_guide",
    "train_seeds",
    "set_trained_guide",
]

#: The integrator's plugin name.
INTEGRATOR = "guidedpath"
#: Guide-sampling probability α at a guided vertex (the rest is cosine sampling).
DEFAULT_ALPHA = 0.5
#: Training passes use sampler seeds TRAIN_SEED_BASE + k: far from the small base seeds renders use
#: (batch seeds s·100003 + b for s < 40 000 lie below it), checked by :func:`train_seeds`' callers.
TRAIN_SEED_BASE = 0xF000_0000


def train_seeds(passes: int) -> list[int]:
    """The sampler seeds of ``passes`` training passes."""
    return [TRAIN_SEED_BASE + k for k in range(passes)]


class DrGuide:
    """A :class:`GuideTable` as Dr.Jit arrays: cell lookup, bin lookup, sampling (binary search over each
    cell's CDF) and the exact density, per sr."""

    def __init__(self, table: GuideTable) -> None:
        self.table = table
        self.n = int(table.bins)
        self.nz = int(table.nz)
        self.nphi = int(table.nphi)
        self.res = [int(r) for r in table.res]
        self.bmin = mi.ScalarPoint3f(*[float(v) for v in table.bmin])
        ext = np.maximum(np.asarray(table.bmax, float) - np.asarray(table.bmin, float), 1e-12)
        self.scale = mi.ScalarVector3f(*[float(r / e) for r, e in zip(self.res, ext, strict=True)])
        p = np.asarray(table.prob, np.float64)
        cdf = np.cumsum(p, axis=1)
        cdf /= cdf[:, -1:]
        cdf[:, -1] = 2.0  # above every u < 1: the search never runs past a cell's last bin
        self.prob = mi.Float(p.astype(np.float32).ravel())
        self.cdf = mi.Float(cdf.astype(np.float32).ravel())
        self.inv_bin_sr = float(1.0 / table.bin_solid_angle_sr)

    def cell(self, si: Any) -> Any:
        """Cell of each interaction: its voxel and the facet of its normal turned towards the incoming ray."""
        q = (si.p - self.bmin) * self.scale
        ix = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.x)), 0, self.res[0] - 1))
        iy = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.y)), 0, self.res[1] - 1))
        iz = mi.UInt32(dr.clip(mi.Int32(dr.floor(q.z)), 0, self.res[2] - 1))
        n = dr.select(si.wi.z < 0, -si.n, si.n)
        a = dr.abs(n)
        axis = dr.select((a.x >= a.y) & (a.x >= a.z), 0, dr.select(a.y >= a.z, 1, 2))
        comp = dr.select(axis == 0, n.x, dr.select(axis == 1, n.y, n.z))
        facet = mi.UInt32(axis) * 2 + dr.select(comp < 0, 1, 0)
        voxel = (ix * self.res[1] + iy) * self.res[2] + iz
        return voxel * 6 + facet

    def bin_of(self, d: Any) -> Any:
        """Bin of unit world directions (cylindrical equal-area map about +z)."""
        iz = mi.UInt32(dr.clip(mi.Int32(dr.floor((dr.clip(d.z, -1.0, 1.0) + 1.0) * 0.5 * self.nz)), 0, self.nz - 1))
        phi = dr.atan2(d.y, d.x)
        phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
        ip = mi.UInt32(dr.clip(mi.Int32(dr.floor(phi * (self.nphi / (2 * math.pi)))), 0, self.nphi - 1))
        return iz * self.nphi + ip

    def pdf(self, cell: Any, d: Any, active: Any = True) -> Any:
        """Density of world direction ``d`` in ``cell``, per sr (probability of its bin / the bin's solid angle)."""
        p = dr.gather(mi.Float, self.prob, cell * self.n + self.bin_of(d), active)
        return dr.select(active, p * self.inv_bin_sr, 0.0)

    def sample(self, cell: Any, u1: Any, u2: Any, active: Any = True) -> Any:
        """A world direction from ``cell``'s distribution: the bin by binary search over the CDF with ``u1``,
        the point within it uniformly in (cos θ, φ) with ``u2`` (uniform in solid angle)."""
        base = cell * self.n
        b = dr.binary_search(0, self.n - 1, lambda i: dr.gather(mi.Float, self.cdf, base + i, active) <= u1)
        iz = b // self.nphi
        ip = b - iz * self.nphi
        z = dr.clip((mi.Float(iz) + u2.x) * (2.0 / self.nz) - 1.0, -1.0, 1.0)
        phi = (mi.Float(ip) + u2.y) * (2 * math.pi / self.nphi)
        s = dr.safe_sqrt(1.0 - z * z)
        sp, cp = dr.sincos(phi)
        return mi.Vector3f(s * cp, s * sp, z)


def guided_vertex(bsdf: Any, active: Any) -> Any:
    """Lanes whose BSDF the guide may steer: smooth, with no delta lobe (diffuse walls and patches)."""
    flags = bsdf.flags()
    return active & mi.has_flag(flags, mi.BSDFFlags.Smooth) & ~mi.has_flag(flags, mi.BSDFFlags.Delta)


def nee_mixed(
    scene: Any, sampler: Any, si: Any, bsdf: Any, active: Any, guide: Any, cell: Any, g: Any, alpha: float
) -> Any:
    """One emitter sample at ``si``, MIS-weighted against the direction sampler actually used there: the
    mixture on guided lanes ``g``, the BSDF elsewhere."""
    ctx = mi.BSDFContext()
    active_em = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
    ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(), True, active_em)
    active_em &= ds.pdf != 0.0
    value, pdf = bsdf.eval_pdf(ctx, si, si.to_local(ds.d), active_em)
    pmix = dr.select(g, (1.0 - alpha) * pdf + alpha * guide.pdf(cell, ds.d, active_em & g), pdf)
    w = dr.select(ds.delta, 1.0, mis(ds.pdf, pmix))
    return dr.select(active_em, w * value * em_weight, 0.0)


def mixture_sample(sampler: Any, si: Any, bsdf: Any, active: Any, guide: Any, cell: Any, g: Any, alpha: float) -> tuple:
    """The continuation: ``(wo_world, weight, pdf, eta, delta)``; on guided lanes ``g`` from the mixture
    (weight f·cos / p_mix, pdf p_mix), elsewhere from the BSDF. Draws 1 + 1 + 2 numbers on every lane."""
    ctx = mi.BSDFContext()
    u_s = sampler.next_1d()
    u1, u2 = sampler.next_1d(), sampler.next_2d()
    bs, weight = bsdf.sample(ctx, si, u1, u2, active)
    use_g = g & (u_s < alpha)
    wo = dr.select(use_g, guide.sample(cell, u1, u2, use_g), si.to_world(bs.wo))
    value, bpdf = bsdf.eval_pdf(ctx, si, si.to_local(wo), g)
    pmix = (1.0 - alpha) * bpdf + alpha * guide.pdf(cell, wo, g)
    wg = dr.select(pmix > 0, value / pmix, 0.0)
    weight = dr.select(g, wg, weight)
    pdf = dr.select(g, pmix, bs.pdf)
    eta = dr.select(g, 1.0, bs.eta)
    delta = ~g & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
    return wo, weight, pdf, eta, delta


class GuidedPathMethods:
    """The ``guidedpath`` estimator's methods (copied into a subclass of the variant's ``mi.SamplingIntegrator``)."""

    def __init__(self, props: Any) -> None:
        mi.SamplingIntegrator.__init__(self, props)
        depth = props.get("max_depth", -1)
        self.max_depth = 0xFFFFFFFF if depth < 0 else int(depth)
        self.rr_depth = int(props.get("rr_depth", 5))
        self.alpha = float(props.get("alpha", DEFAULT_ALPHA))
        if not 0.0 <= self.alpha < 1.0:
            raise ValueError(f"guidedpath: alpha must lie in [0, 1), not {self.alpha}")
        gd = int(props.get("guide_depth", -1))
        self.guide_depth = 0xFFFFFFFF if gd < 0 else gd
        path = str(props.get("guide", ""))
        table = GuideTable.load(path) if path else GuideTable.uniform((0, 0, 0), (1, 1, 1), (1, 1, 1))
        self.guide = DrGuide(table)

    def set_guide(self, table: GuideTable) -> None:
        """Use ``table`` from now on (a trained or a test guide)."""
        self.guide = DrGuide(table)

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> Any:
        guide = self.guide
        alpha = self.alpha
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        valid = mi.Bool(False)
        L = mi.Spectrum(0.0)
        beta = mi.Spectrum(1.0)
        eta = mi.Float(1.0)
        depth = mi.UInt32(0)
        si_prev = dr.zeros(mi.SurfaceInteraction3f)
        pdf_prev = mi.Float(1.0)
        delta_prev = mi.Bool(True)
        while active:
            si = scene.ray_intersect(ray, active)
            valid |= (depth == 0) & si.is_valid()
            L += dr.select(active, emission(scene, None, False, si, si_prev, pdf_prev, delta_prev, active, beta), 0.0)
            active &= si.is_valid() & (depth + 1 < self.max_depth)
            bsdf = si.bsdf(ray)
            g = guided_vertex(bsdf, active) & (depth < self.guide_depth) & (alpha > 0)
            cell = guide.cell(si)
            L += beta * nee_mixed(scene, sampler, si, bsdf, active, guide, cell, g, alpha)
            si_prev = si
            wo, weight, pdf_prev, eta_s, delta_prev = mixture_sample(sampler, si, bsdf, active, guide, cell, g, alpha)
            beta *= weight
            eta *= eta_s
            ray = si.spawn_ray(wo)
            depth += 1
            beta, active = roulette(sampler, active, beta, eta, depth, self.rr_depth)
        return L, valid, []


def register() -> type:
    """Register this integrator with the active Mitsuba variant (once); returns its class."""
    return register_integrator(INTEGRATOR, GuidedPathMethods, "GuidedPath")


# --------------------------------------------------------------------------- training


@dr.syntax
def _trace_records(scene: Any, guide: DrGuide, alpha: float, seed: int, paths: int, depth: int) -> tuple:
    """``paths`` camera paths of at most ``depth`` vertices (no roulette), as flat arrays indexed
    lane·depth + vertex: each vertex's contribution (emission it shows, MIS-weighted, and its NEE, times the
    throughput), cell, bin of the sampled direction, and factor cos / (p · beta_next) (0: not guided)."""
    sensor = scene.sensors()[0]
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, paths)
    contrib = dr.zeros(mi.Float, paths * depth)
    cells = dr.zeros(mi.UInt32, paths * depth)
    bins = dr.zeros(mi.UInt32, paths * depth)
    factors = dr.zeros(mi.Float, paths * depth)
    lane = dr.arange(mi.UInt32, paths) * depth
    ray = sensor.sample_ray(0.0, 0.5, sampler.next_2d(), mi.Point2f(0.5))[0]
    ray = mi.Ray3f(ray)
    active = mi.Bool(True)
    beta = mi.Spectrum(1.0)
    si_prev = dr.zeros(mi.SurfaceInteraction3f)
    pdf_prev = mi.Float(1.0)
    delta_prev = mi.Bool(True)
    d = mi.UInt32(0)
    while active & (d < depth):
        si = scene.ray_intersect(ray, active)
        light = emission(scene, None, False, si, si_prev, pdf_prev, delta_prev, active, beta)
        c = dr.select(active & (d > 0), lum(light), 0.0)
        active &= si.is_valid()
        bsdf = si.bsdf(ray)
        g = guided_vertex(bsdf, active) & (alpha > 0)
        cell = guide.cell(si)
        c += lum(beta * nee_mixed(scene, sampler, si, bsdf, active, guide, cell, g, alpha))
        si_prev = si
        wo, weight, pdf_prev, _eta, delta_prev = mixture_sample(sampler, si, bsdf, active, guide, cell, g, alpha)
        beta_next = beta * weight
        cos = dr.abs(dr.dot(wo, si.n))
        ok = guided_vertex(bsdf, active) & (lum(beta_next) > 0) & (pdf_prev > 0)
        factor = dr.select(ok, cos / (pdf_prev * lum(beta_next)), 0.0)
        idx = lane + d
        dr.scatter(contrib, c, idx)
        dr.scatter(cells, cell, idx)
        dr.scatter(bins, guide.bin_of(wo), idx)
        dr.scatter(factors, factor, idx)
        beta = beta_next
        active &= lum(beta) != 0
        ray = si.spawn_ray(wo)
        d += 1
    return contrib, cells, bins, factors


def _training_pass(scene: Any, guide: DrGuide, alpha: float, seed: int, paths: int, depth: int) -> tuple:
    """One pass of :func:`_trace_records`: per guided vertex its (cell, bin, record), record = L_in · cos / p
    (the path's later contributions / the throughput after the vertex, × cos / p), as numpy arrays."""
    out = _trace_records(scene, guide, alpha, seed, paths, depth)
    contrib, cells, bins, factors = (np.asarray(x).reshape(paths, depth) for x in out)
    c = contrib.astype(np.float64)
    later = np.cumsum(c[:, ::-1], axis=1)[:, ::-1] - c  # sum over the vertices after each one
    keep = factors > 0
    return cells[keep].astype(np.int64), bins[keep].astype(np.int64), (later * factors)[keep]


def train_guide(
    scene: Any,
    *,
    passes: int = 4,
    paths: int = 2**18,
    depth: int = 8,
    voxels: int = 16,
    nz: int = 8,
    nphi: int = 16,
    alpha: float = DEFAULT_ALPHA,
    floor: float = 0.1,
    seeds: list[int] | None = None,
) -> GuideTable:
    """A guide for the loaded Mitsuba ``scene`` from ``passes`` training passes of ``paths`` camera paths.

    Pass 0 samples by the BSDF alone; pass k > 0 by the mixture with the guide built from passes 0 … k−1 (all
    their records are kept: each is an unbiased estimate of its bin's ∫ L·cos). Paths stop after ``depth``
    vertices (the guide need not be unbiased; the render is for any guide). The voxel grid has ``voxels``
    cells along the bounding box's longest side (fewer along the others, at least 1); ``nz`` × ``nphi``
    directional bins; ``floor`` of each cell's mass is uniform. ``seeds``: the passes' sampler seeds
    (default :func:`train_seeds`). Runs in the active variant (llvm_* or cuda_*).
    """
    t0 = time.perf_counter()
    seeds = seeds if seeds is not None else train_seeds(passes)
    bbox = scene.bbox()
    lo, hi = np.asarray(bbox.min, float), np.asarray(bbox.max, float)
    pad = 1e-4 * max(float(np.max(hi - lo)), 1e-6)
    lo, hi = lo - pad, hi + pad
    ext = hi - lo
    res = tuple(max(1, int(math.ceil(voxels * e / ext.max()))) for e in ext)
    table = GuideTable.uniform(lo, hi, res, nz, nphi)
    records: list[tuple] = []
    for k, seed in enumerate(seeds):
        a = 0.0 if k == 0 else alpha
        records.append(_training_pass(scene, DrGuide(table), a, int(seed), int(paths), int(depth)))
        cells, bins, vals = (np.concatenate(x) for x in zip(*records, strict=True))
        table = GuideTable.from_records(
            lo,
            hi,
            res,
            nz,
            nphi,
            cells,
            bins,
            vals,
            floor=floor,
            seeds=[int(s) for s in seeds[: k + 1]],
            paths_per_pass=int(paths),
            depth=int(depth),
            voxels=int(voxels),
            alpha_training=float(alpha),
        )
    return GuideTable(
        table.bmin, table.bmax, table.res, nz, nphi, table.prob, {**table.meta, "train_s": time.perf_counter() - t0}
    )


def set_trained_guide(scene: Any, batch_seeds: Any, where: str, **train: Any) -> GuideTable:
    """Train a guide for the loaded ``scene``'s ``guidedpath`` integrator (:func:`train_guide` with ``train``, on
    :func:`train_seeds`) and set it. Refused (:class:`SceneError` naming ``where``) when one of ``batch_seeds``,
    the render's, is a training seed: the batches must stay independent of the guide and of each other."""
    seeds = train_seeds(int(train.get("passes", 4)))
    clash = set(seeds) & set(batch_seeds)
    if clash:
        raise SceneError(where, f"batch seed {min(clash)} is one of the guide's training seeds: use another base seed")
    table = train_guide(scene, seeds=seeds, **train)
    scene.integrator().set_guide(table)
    return table
