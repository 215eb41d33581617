"""The steps of Mitsuba's ``path`` estimator, written once for our Python/Dr.Jit integrators.

``stimuluspath`` (:mod:`.stimulus`) and the bench's ``splitpath`` (``scene_ir_app.integrators``) are that
estimator with additions, and ``guidedpath`` (:mod:`.guided`) is it with a guided mixture at diffuse vertices;
they share its power heuristic, its emitter-hit step, luminance, its one-emitter next-event estimation and
its scattering step (BSDF sample, throughput, Russian roulette). The functions are plain Dr.Jit code, called
from inside the integrators' ``@dr.syntax`` loops; they draw the sampler's numbers in the order ``path`` does.

:func:`hit`, :func:`emission` and :func:`nee_one` take an optional second scene ``alt`` and the lanes
``in_alt`` whose path is in it (``stimuluspath``'s reflected lighting): those lanes intersect, sample
emitters and weigh emitter hits in ``alt``, the others in ``scene``; the random numbers drawn are the same.
With ``alt`` None they are the one-scene steps.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

__all__ = ["lum", "mis", "hit", "emission", "nee_one", "scatter", "roulette", "register_integrator"]

#: (plugin name, variant) -> the class registered for it.
_REGISTERED: dict[tuple[str, str], type] = {}


def register_integrator(plugin: str, methods: type, class_name: str) -> type:
    """Register ``plugin`` with the active Mitsuba variant (once per variant; later calls do nothing).

    Its class is a subclass of that variant's ``mi.SamplingIntegrator`` with the methods of ``methods`` (which
    live in their module's globals: ``@dr.syntax`` recompiles them against those). Returns the class.
    """
    key = (plugin, mi.variant())
    if key not in _REGISTERED:
        body = {k: v for k, v in vars(methods).items() if k not in ("__dict__", "__weakref__")}
        cls = type(class_name, (mi.SamplingIntegrator,), {**body, "__qualname__": class_name})
        mi.register_integrator(plugin, lambda props: cls(props))
        _REGISTERED[key] = cls
    return _REGISTERED[key]


def lum(s: Any) -> Any:
    """Luminance of a spectrum of the active variant (mono: its one channel; spectral: the mean of its wavelength
    samples, a proxy that only ``guidedpath``'s guide training uses)."""
    if mi.is_spectral:
        n = dr.size_v(mi.Spectrum)
        return sum((s[i] for i in range(1, n)), s[0]) * (1.0 / n)
    return mi.luminance(s) if mi.is_rgb else s[0]


def mis(a: Any, b: Any) -> Any:
    """Power-heuristic weight of a sample of density ``a`` against a strategy of density ``b``."""
    a2, b2 = dr.square(a), dr.square(b)
    w = a2 / (a2 + b2)
    return dr.select(dr.isfinite(w), w, 0)


def hit(scene: Any, alt: Any, in_alt: Any, ray: Any, active: Any) -> Any:
    """The first surface along ``ray``: in ``alt`` for the lanes ``in_alt``, else in ``scene``."""
    if alt is None:
        return scene.ray_intersect(ray, active)
    return dr.select(in_alt, alt.ray_intersect(ray, active & in_alt), scene.ray_intersect(ray, active & ~in_alt))


def emission(
    scene: Any,
    alt: Any,
    in_alt: Any,
    si: Any,
    si_prev: Any,
    pdf_prev: Any,
    delta_prev: Any,
    active: Any,
    beta: Any = None,
) -> Any:
    """Radiance emitted at ``si`` towards the previous vertex (the environment where the ray escaped), MIS-weighted
    against the next-event estimate made at ``si_prev``: BSDF density ``pdf_prev``, or weight 1 after a delta lobe.

    With a throughput ``beta`` it returns ``beta · w · Le`` multiplied in that order (``guidedpath``'s rounding),
    without it ``w · Le`` (``stimuluspath`` multiplies by its throughput after)."""

    def one(sc: Any, mask: Any) -> Any:
        ds = mi.DirectionSample3f(sc, si=si, ref=si_prev)
        w = dr.select(delta_prev, 1.0, mis(pdf_prev, sc.pdf_emitter_direction(si_prev, ds, mask & ~delta_prev)))
        return (w if beta is None else beta * w) * ds.emitter.eval(si, mask)

    if alt is None:
        return one(scene, active)
    return dr.select(in_alt, one(alt, active & in_alt), one(scene, active & ~in_alt))


def nee_one(scene: Any, sampler: Any, si: Any, bsdf: Any, active: Any, alt: Any = None, in_alt: Any = False) -> Any:
    """One emitter sample at ``si`` (Mitsuba's emitter selection), MIS-weighted against BSDF sampling."""
    ctx = mi.BSDFContext()
    active_em = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
    sample = sampler.next_2d()
    if alt is None:
        ds, em_weight = scene.sample_emitter_direction(si, sample, True, active_em)
    else:
        ds, em_weight = scene.sample_emitter_direction(si, sample, True, active_em & ~in_alt)
        ds_alt, w_alt = alt.sample_emitter_direction(si, sample, True, active_em & in_alt)
        ds, em_weight = dr.select(in_alt, ds_alt, ds), dr.select(in_alt, w_alt, em_weight)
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
    beta, active = roulette(sampler, active, beta, eta, depth, rr_depth)
    return ray, beta, eta, bs.pdf, delta, depth, active


def roulette(sampler: Any, active: Any, beta: Any, eta: Any, depth: Any, rr_depth: int) -> tuple:
    """``path``'s Russian roulette after the throughput update, from depth ``rr_depth`` on: ``(beta, active)``."""
    b_max = dr.max(mi.unpolarized_spectrum(beta))
    active = active & (b_max != 0)
    rr_prob = dr.minimum(b_max * eta**2, 0.95)
    rr = depth >= rr_depth
    beta[rr] *= dr.rcp(rr_prob)
    active = active & (~rr | (sampler.next_1d() < rr_prob))
    return beta, active
