"""The steps of Mitsuba's ``path`` estimator, written once for our Python/Dr.Jit integrators.

``comparisonpath`` (:mod:`.comparison`) and the bench's ``splitpath`` (``scene_ir_app.integrators``) are that
estimator with one addition each; they share its power heuristic, its one-emitter next-event estimation and
its scattering step (BSDF sample, throughput, Russian roulette). The functions are plain Dr.Jit code, called
from inside the integrators' ``@dr.syntax`` loops; they draw the sampler's numbers in the order ``path`` does.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

__all__ = ["mis", "nee_one", "scatter"]


def mis(a: Any, b: Any) -> Any:
    """Power-heuristic weight of a sample of density ``a`` against a strategy of density ``b``."""
    a2, b2 = dr.square(a), dr.square(b)
    w = a2 / (a2 + b2)
    return dr.select(dr.isfinite(w), w, 0)


def nee_one(scene: Any, sampler: Any, si: Any, bsdf: Any, active: Any) -> Any:
    """One emitter sample at ``si`` (Mitsuba's emitter selection), MIS-weighted against BSDF sampling."""
    ctx = mi.BSDFContext()
    active_em = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
    ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(), True, active_em)
    active_em &= ds.pdf != 0.0
    value, pdf = bsdf.eval_pdf(ctx, si, si.to_local(ds.d), active_em)
    w = dr.select(ds.delta, 1.0, mis(ds.pdf, pdf))
    return dr.select(active_em, w * value * em_weight, 0.0)


def scatter(sampler: Any, si: Any, bsdf: Any, active: Any, beta: Any, eta: Any, depth: Any, rr_depth: int) -> tuple:
    """Continue a path at ``si``: sample the BSDF, update the throughput ``beta`` and the relative index
    ``eta``, and play Russian roulette from depth ``rr_depth`` on.

    Returns ``(ray, beta, eta, pdf, delta, depth, active)``: the next ray, the new throughput and index, the
    sampled direction's density and whether it was a delta lobe (for the next vertex's MIS), the new depth,
    and which lanes go on.
    """
    bs, weight = bsdf.sample(mi.BSDFContext(), si, sampler.next_1d(), sampler.next_2d(), active)
    beta = beta * weight
    eta = eta * bs.eta
    ray = si.spawn_ray(si.to_world(bs.wo))
    delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
    depth = depth + 1
    b_max = dr.max(mi.unpolarized_spectrum(beta))
    active = active & (b_max != 0)
    rr_prob = dr.minimum(b_max * eta**2, 0.95)
    rr = depth >= rr_depth
    beta[rr] *= dr.rcp(rr_prob)
    active = active & (~rr | (sampler.next_1d() < rr_prob))
    return ray, beta, eta, bs.pdf, delta, depth, active
