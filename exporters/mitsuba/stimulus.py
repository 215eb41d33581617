"""``stimuluspath``: Mitsuba's ``path`` estimator with the two things a stimulus needs that ``path`` lacks.

Both are optional; with neither it is ``path`` (next-event estimation and BSDF sampling combined by the
power heuristic, Russian roulette from ``rr_depth``), in Python on Dr.Jit (:mod:`.pathsteps`).

**The comparison patch at any albedo** (property ``patch``: the id of the comparison patch's shape).
Observers adjust the albedo α of the comparison patch (a shape of uniform diffuse material) until it matches the
standard. A path that reflects k times off that patch carries the factor α₀^k of its albedo α₀ in the
rendered scene, and nothing else in its sampling depends on α (a diffuse BSDF is sampled by the cosine,
whatever its albedo; Russian roulette divides by its own probability). So with C_k the light of the
paths with k such reflections, I(α) = Σ_k C_k · (α/α₀)^k is unbiased for every α. The integrator then
returns C0, C1, C2 and C3 (k ≥ 3, lumped) as AOVs, in luminance; their sum is its image.

**Reflected lighting** (properties ``reflected``: a nested scene, and ``reflectors``: comma-separated shape
ids). A path whose first surface seen from the eye is one of the reflectors continues in ``reflected``
(the same shapes under other lights: :func:`scene_ir.views.reflected_scene`): its next-event estimation,
its later intersections, the emitters it hits and their MIS densities are all the reflected scene's.
Every other path is ``path``'s, drawing the same random numbers. Each path is one scene's exact estimate,
so the image is the exact (unbiased) render of the IR's reflected-lighting model.

**Colour** (property ``colour``, set by :func:`exporters.mitsuba.to_mitsuba_dict` for a colour render): the
path's own spectrum (RGB, or its wavelength samples) is returned instead of its luminance. The comparison
patch's response is luminance only, so ``patch`` and ``colour`` are refused together.

It runs in the JIT variants (llvm_*, cuda_*) only, and is registered lazily by
:func:`exporters.mitsuba.load` for a dict that names it.
"""

from __future__ import annotations

from typing import Any

# Module globals, not closures: @dr.syntax recompiles methods against their module's globals.
import drjit as dr
import mitsuba as mi

from .pathsteps import emission, hit, lum, nee_one, register_integrator, scatter

__all__ = ["INTEGRATOR", "CHANNELS", "register"]

#: The integrator's plugin name.
INTEGRATOR = "stimuluspath"
#: AOV names: light of the paths with k = 0, 1, 2 and ≥ 3 diffuse reflections off the comparison patch.
CHANNELS = ("C0", "C1", "C2", "C3")


def add_binned(c: tuple, k: Any, value: Any) -> tuple:
    """``c`` (C0, C1, C2, C3) with ``value`` added to bin min(k, 3)."""
    return (
        c[0] + dr.select(k == 0, value, 0.0),
        c[1] + dr.select(k == 1, value, 0.0),
        c[2] + dr.select(k == 2, value, 0.0),
        c[3] + dr.select(k >= 3, value, 0.0),
    )


def zeros(colour: bool) -> tuple:
    """The empty bins: spectra for a colour render, luminance (floats) otherwise."""
    return tuple(mi.Spectrum(0.0) if colour else mi.Float(0.0) for _ in CHANNELS)


def tone(s: Any, colour: bool) -> Any:
    """What a bin adds of a path's spectrum ``s``: ``s`` itself for a colour render, else its luminance."""
    return s if colour else lum(s)


def shape_ptrs(scene: Any, names: list[str]) -> list[Any]:
    """The shapes of ``scene`` with these ids, as pointer arrays (to compare with ``si.shape``)."""
    found = {s.id(): s for s in scene.shapes()}
    missing = [n for n in names if n not in found]
    if missing:
        raise ValueError(f"{INTEGRATOR}: the scene has no shape {missing[0]!r}")
    return [mi.ShapePtr(found[n]) for n in names]


def is_one_of(shape: Any, ptrs: list[Any]) -> Any:
    """Lanes whose ``shape`` is one of ``ptrs``."""
    out = mi.Bool(False)
    for p in ptrs:
        out |= shape == p
    return out


class StimulusPathMethods:
    """The ``stimuluspath`` estimator's methods (copied into a subclass of the variant's ``mi.SamplingIntegrator``).

    Properties: ``max_depth`` (-1: unlimited), ``rr_depth`` (default 5), ``patch`` (id of the comparison
    patch's shape; empty: no AOVs), ``reflected`` (a nested scene) and ``reflectors`` (comma-separated
    shape ids; both or neither).
    """

    def __init__(self, props: Any) -> None:
        mi.SamplingIntegrator.__init__(self, props)
        depth = props.get("max_depth", -1)
        self.max_depth = 0xFFFFFFFF if depth < 0 else int(depth)
        self.rr_depth = int(props.get("rr_depth", 5))
        self.patch = str(props.get("patch", ""))
        self.reflected = props.get("reflected", None)
        self.reflectors = [n for n in str(props.get("reflectors", "")).split(",") if n]
        self.colour = bool(props.get("colour", False))
        if self.colour and self.patch:
            raise ValueError(
                f"{INTEGRATOR}: the comparison patch's response is luminance only: no 'patch' with 'colour'"
            )
        if (self.reflected is None) != (not self.reflectors):
            raise ValueError(f"{INTEGRATOR}: give both 'reflected' and 'reflectors', or neither")

    def aov_names(self) -> list[str]:
        return list(CHANNELS) if self.patch else []

    def _patch_ptrs(self, scene: Any) -> list[Any]:
        """The comparison patch in each scene a path can be in (none without ``patch``)."""
        if not self.patch:
            return []
        scenes = [scene] if self.reflected is None else [scene, self.reflected]
        return [shape_ptrs(s, [self.patch])[0] for s in scenes]

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> Any:
        alt = self.reflected
        patch = self._patch_ptrs(scene)
        reflectors = shape_ptrs(scene, self.reflectors)
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        valid = mi.Bool(False)
        in_alt = mi.Bool(False)  # the path continues in the reflected scene
        colour = self.colour
        c = zeros(colour)
        beta = mi.Spectrum(1.0)
        eta = mi.Float(1.0)
        k = mi.UInt32(0)
        depth = mi.UInt32(0)
        si_prev = dr.zeros(mi.SurfaceInteraction3f)
        pdf_prev = mi.Float(1.0)
        delta_prev = mi.Bool(True)
        while active:
            si = hit(scene, alt, in_alt, ray, active)
            valid |= (depth == 0) & si.is_valid()
            light = emission(scene, alt, in_alt, si, si_prev, pdf_prev, delta_prev, active)
            c = add_binned(c, k, dr.select(active, tone(beta * light, colour), 0.0))
            in_alt |= (depth == 0) & si.is_valid() & is_one_of(si.shape, reflectors)
            active &= si.is_valid() & (depth + 1 < self.max_depth)
            k += dr.select(active & is_one_of(si.shape, patch), 1, 0)
            bsdf = si.bsdf(ray)
            c = add_binned(c, k, tone(beta * nee_one(scene, sampler, si, bsdf, active, alt, in_alt), colour))
            si_prev = si
            ray, beta, eta, pdf_prev, delta_prev, depth, active = scatter(
                sampler, si, bsdf, active, beta, eta, depth, self.rr_depth
            )
        return mi.Spectrum(c[0] + c[1] + c[2] + c[3]), valid, self._aovs(c)

    def _aovs(self, c: tuple) -> list[Any]:
        """The AOV values: C0 … C3 with a ``patch``, none without."""
        return list(c) if self.patch else []


def register() -> type:
    """Register this integrator with the active Mitsuba variant (once); returns its class."""
    return register_integrator(INTEGRATOR, StimulusPathMethods, "StimulusPath")
