"""A research integrator for the bench (#13): unidirectional path tracing, written in Python on Dr.Jit.

``splitpath`` is Mitsuba's ``path`` estimator (next-event estimation plus BSDF
sampling, combined by the power heuristic; Russian roulette from ``rr_depth``)
with one addition: at the first surface a camera ray hits, the rest of the
path is traced ``split`` times independently and averaged. Each continuation is
an unbiased estimate of the light leaving that point, so the average is too;
the camera ray, the first intersection and its emission are paid for once.

With ``all_lights``, next-event estimation samples every lamp (area, point and
directional lights) at every vertex, each with its own shadow ray, instead of
choosing one; environments are then reached by BSDF sampling only, with MIS
weight 1.

It is registered with :func:`register` (``mi.register_integrator``, once per
variant) and used only by the bench (``MitsubaOptions(integrator="splitpath")``). With ``split`` = 1 it
is the plain estimator, which shows what writing an integrator in Python
costs once Dr.Jit has compiled it.
"""

from __future__ import annotations

from typing import Any

# Module globals, not closures: @dr.syntax recompiles methods against their module's globals.
import drjit as dr
import mitsuba as mi

from exporters.mitsuba.pathsteps import mis, nee_one, register_integrator, scatter

__all__ = ["register"]

#: Variant -> its SplitPath class, filled by :func:`register` (one registration per variant).


class SplitPathMethods:
    """The ``splitpath`` estimator's methods; :func:`register` copies them into a subclass of a variant's
    ``mi.SamplingIntegrator`` (nanobind types take a single base).

    Properties: ``max_depth`` (-1: unlimited), ``rr_depth`` (default 5), ``split`` (continuations per first hit,
    default 1) and ``all_lights`` (sample every lamp at every vertex, default false).
    """

    def __init__(self, props: Any) -> None:
        mi.SamplingIntegrator.__init__(self, props)  # the active variant's: the one this class was made for
        depth = props.get("max_depth", -1)
        self.max_depth = 0xFFFFFFFF if depth < 0 else int(depth)
        self.rr_depth = int(props.get("rr_depth", 5))
        self.split = int(props.get("split", 1))
        self.all_lights = bool(props.get("all_lights", False))

    def _nee(self, scene: Any, sampler: Any, si: Any, bsdf: Any, active: Any) -> Any:
        """One emitter sample at ``si`` (or one per lamp), MIS-weighted against BSDF sampling."""
        if self.all_lights:
            return self._nee_all(scene, sampler, si, bsdf, active)
        return nee_one(scene, sampler, si, bsdf, active)

    def _lamps(self, scene: Any) -> list:
        """Every emitter but the environment: area, point and directional lights (the last is infinite
        too, but a delta direction that BSDF sampling never hits, so it must be sampled here)."""
        return [e for e in scene.emitters() if not e.is_environment()]

    def _nee_all(self, scene: Any, sampler: Any, si: Any, bsdf: Any, active: Any) -> Any:
        """One sample of every lamp (no selection), each with its own shadow ray; environments are left
        to BSDF sampling (their emitter pdf is then 0 in :meth:`_emitter_pdf`)."""
        ctx = mi.BSDFContext()
        active_em = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        out = mi.Spectrum(0.0)
        for e in self._lamps(scene):
            ds, w = e.sample_direction(si, sampler.next_2d(), active_em)
            ok = active_em & (ds.pdf != 0.0)
            ok &= ~scene.ray_test(si.spawn_ray_to(ds.p), ok)
            value, pdf = bsdf.eval_pdf(ctx, si, si.to_local(ds.d), ok)
            m = dr.select(ds.delta, 1.0, mis(ds.pdf, pdf))  # BSDF sampling never finds a delta light
            out += dr.select(ok, m * value * w, 0.0)
        return out

    def _emitter_pdf(self, scene: Any, si_prev: Any, ds: Any, active: Any) -> Any:
        """Density with which next-event estimation would have chosen the direction ``ds``."""
        if not self.all_lights:
            return scene.pdf_emitter_direction(si_prev, ds, active)
        flags = ds.emitter.flags()
        env = mi.has_flag(flags, mi.EmitterFlags.Infinite) & ~mi.has_flag(flags, mi.EmitterFlags.Delta)
        return dr.select(env, 0.0, ds.emitter.pdf_direction(si_prev, ds, active & ~env))

    @dr.syntax
    def _continue(self, scene: Any, sampler: Any, si0: Any, active: Any) -> Any:
        """Light leaving ``si0`` towards the camera, emission excluded: one path continuation."""
        ctx = mi.BSDFContext()
        bsdf0 = si0.bsdf()
        L = self._nee(scene, sampler, si0, bsdf0, active)
        bs, weight = bsdf0.sample(ctx, si0, sampler.next_1d(), sampler.next_2d(), active)
        beta = mi.Spectrum(weight)
        eta = mi.Float(bs.eta)
        ray = si0.spawn_ray(si0.to_world(bs.wo))
        si_prev = si0
        pdf_prev = mi.Float(bs.pdf)
        delta_prev = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
        depth = mi.UInt32(1)
        active = mi.Bool(active) & (dr.max(mi.unpolarized_spectrum(beta)) != 0) & (depth < self.max_depth)
        while active:
            si = scene.ray_intersect(ray, active)
            ds = mi.DirectionSample3f(scene, si=si, ref=si_prev)
            w = mis(pdf_prev, self._emitter_pdf(scene, si_prev, ds, ~delta_prev))
            L += dr.select(active, beta * w * ds.emitter.eval(si, active), 0.0)
            active &= si.is_valid() & (depth + 1 < self.max_depth)
            bsdf = si.bsdf(ray)
            L += beta * self._nee(scene, sampler, si, bsdf, active)
            si_prev = si
            ray, beta, eta, pdf_prev, delta_prev, depth, active = scatter(
                sampler, si, bsdf, active, beta, eta, depth, self.rr_depth
            )
        return L

    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> Any:
        active = mi.Bool(active)
        si = scene.ray_intersect(ray, active)
        L = dr.select(active, si.emitter(scene).eval(si, active), 0.0)  # what the camera sees directly
        go = active & si.is_valid() & (self.max_depth > 1)
        for _ in range(self.split):
            L += self._continue(scene, sampler, si, go) / self.split
        return L, si.is_valid(), []


def register() -> type:
    """Register ``splitpath`` with the active Mitsuba variant (once); returns its class."""
    return register_integrator("splitpath", SplitPathMethods, "SplitPath")
