"""The comparison patch's response: one render, then the image at any albedo of that patch.

Observers adjust the albedo α of the comparison patch (role ``comparison_patch``, a
uniform diffuse rectangle) until it matches the standard. A path that reflects k
times off that patch carries the factor α₀^k of its albedo α₀ in the rendered
scene, and nothing else in its sampling depends on α (a diffuse BSDF is sampled
by the cosine, whatever its albedo; Russian roulette divides by its own
probability). So with C_k the light of the paths with k such reflections,

    I(α) = Σ_k C_k · (α/α₀)^k

is unbiased for every α. The ``comparisonpath`` integrator is Mitsuba's ``path``
estimator (next-event estimation and BSDF sampling combined by the power
heuristic, Russian roulette from ``rr_depth``) that also returns C0, C1, C2 and
C3 (k ≥ 3, lumped) as AOVs, in luminance; their sum is its image. The patch is
named by the ``patch`` property (the shape's id, its IR name). It runs in the JIT
variants (llvm_*, cuda_*) only.

It is registered lazily, by :func:`exporters.mitsuba.load` for a dict that names it.
"""

from __future__ import annotations

from typing import Any

# Module globals, not closures: @dr.syntax recompiles methods against their module's globals.
import drjit as dr
import mitsuba as mi

from .pathsteps import mis, nee_one, scatter

__all__ = ["INTEGRATOR", "CHANNELS", "register"]

#: The integrator's plugin name.
INTEGRATOR = "comparisonpath"
#: AOV names: light of the paths with k = 0, 1, 2 and ≥ 3 diffuse reflections off the comparison patch.
CHANNELS = ("C0", "C1", "C2", "C3")

_REGISTERED: dict[str, type] = {}


def lum(s: Any) -> Any:
    """Luminance of a spectrum of the active variant (mono: its one channel)."""
    return mi.luminance(s) if mi.is_rgb else s[0]


def add_binned(c: tuple, k: Any, value: Any) -> tuple:
    """``c`` (C0, C1, C2, C3) with ``value`` added to bin min(k, 3)."""
    return (
        c[0] + dr.select(k == 0, value, 0.0),
        c[1] + dr.select(k == 1, value, 0.0),
        c[2] + dr.select(k == 2, value, 0.0),
        c[3] + dr.select(k >= 3, value, 0.0),
    )


class ComparisonPathMethods:
    """The ``comparisonpath`` estimator's methods (copied into a subclass of the variant's ``mi.SamplingIntegrator``).

    Properties: ``max_depth`` (-1: unlimited), ``rr_depth`` (default 5) and ``patch`` (id of the comparison
    patch's shape, default ``comparison``).
    """

    def __init__(self, props: Any) -> None:
        mi.SamplingIntegrator.__init__(self, props)
        depth = props.get("max_depth", -1)
        self.max_depth = 0xFFFFFFFF if depth < 0 else int(depth)
        self.rr_depth = int(props.get("rr_depth", 5))
        self.patch = str(props.get("patch", "comparison"))

    def aov_names(self) -> list[str]:
        return list(CHANNELS)

    def _patch_ptr(self, scene: Any) -> Any:
        """The patch's shape as a pointer array (to compare with ``si.shape``)."""
        shapes = [s for s in scene.shapes() if s.id() == self.patch]
        if not shapes:
            raise ValueError(f"comparisonpath: the scene has no shape {self.patch!r}")
        return mi.ShapePtr(shapes[0])

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> Any:
        patch = self._patch_ptr(scene)
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        valid = mi.Bool(False)
        c = (mi.Float(0.0), mi.Float(0.0), mi.Float(0.0), mi.Float(0.0))
        beta = mi.Spectrum(1.0)
        eta = mi.Float(1.0)
        k = mi.UInt32(0)
        depth = mi.UInt32(0)
        si_prev = dr.zeros(mi.SurfaceInteraction3f)
        pdf_prev = mi.Float(1.0)
        delta_prev = mi.Bool(True)
        while active:
            si = scene.ray_intersect(ray, active)
            valid |= (depth == 0) & si.is_valid()
            ds = mi.DirectionSample3f(scene, si=si, ref=si_prev)
            w = dr.select(delta_prev, 1.0, mis(pdf_prev, scene.pdf_emitter_direction(si_prev, ds, ~delta_prev)))
            c = add_binned(c, k, dr.select(active, lum(beta * w * ds.emitter.eval(si, active)), 0.0))
            active &= si.is_valid() & (depth + 1 < self.max_depth)
            k += dr.select(active & (si.shape == patch), 1, 0)
            bsdf = si.bsdf(ray)
            c = add_binned(c, k, lum(beta * nee_one(scene, sampler, si, bsdf, active)))
            si_prev = si
            ray, beta, eta, pdf_prev, delta_prev, depth, active = scatter(
                sampler, si, bsdf, active, beta, eta, depth, self.rr_depth
            )
        total = c[0] + c[1] + c[2] + c[3]
        return mi.Spectrum(total), valid, [c[0], c[1], c[2], c[3]]


def comparisonpath_class() -> type:
    """The ``comparisonpath`` integrator class for the active variant."""
    methods = {k: v for k, v in vars(ComparisonPathMethods).items() if k not in ("__dict__", "__weakref__")}
    return type("ComparisonPath", (mi.SamplingIntegrator,), {**methods, "__qualname__": "ComparisonPath"})


def register() -> None:
    """Register ``comparisonpath`` with the active Mitsuba variant (once; later calls do nothing)."""
    variant = mi.variant()
    if variant not in _REGISTERED:
        cls = comparisonpath_class()
        mi.register_integrator(INTEGRATOR, lambda props: cls(props))
        _REGISTERED[variant] = cls
