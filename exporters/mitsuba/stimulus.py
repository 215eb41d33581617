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
path's own spectrum (RGB, or its wavelength samples) is returned instead of its luminance. With a ``patch`` the
AOVs then follow property ``split`` (:func:`split_names`): ``Y`` C0 … C3 in luminance (the film records Y),
``RGB`` each bin's R, G, B (an rgb variant multiplies channel-wise, so I_c(ρ) = Σ_k C_{k,c} (ρ_c/ρ0_c)^k holds
per channel), or ``bands`` (spectral): for N box bands over 360–830 nm (property ``bands``) and the film's
response functions S_f (property ``srfs``, e.g. ``X,Y,Z``), AOV (k, j, f) estimates ∫ box_j(λ) S_f(λ) C_k(λ) dλ
as the mean over the path's wavelength samples of box_j·S_f·c_k / p(λ), p the density the sensor sampled λ
from (the specfilm's summed response, :meth:`pdf_spectrum`): unbiased, and its sum over j is what the specfilm
records for band f (it divides the ray weight ∫S by S(λ), the same 1/p).

It runs in the JIT variants (llvm_*, cuda_*) only, and is registered lazily by
:func:`exporters.mitsuba.load` for a dict that names it.
"""

from __future__ import annotations

from typing import Any

# Module globals, not closures: @dr.syntax recompiles methods against their module's globals.
import drjit as dr
import mitsuba as mi

from .bins import BAND_NM, CHANNELS, SPLITS, split_names
from .pathsteps import emission, hit, lum, nee_one, register_integrator, scatter

__all__ = ["INTEGRATOR", "BAND_NM", "CHANNELS", "SPLITS", "split_names", "register"]

#: The integrator's plugin name.
INTEGRATOR = "stimuluspath"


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
        self.split = str(props.get("split", "Y"))
        self.bands = int(props.get("bands", 0))
        self.srf_names = tuple(n for n in str(props.get("srfs", "")).split(",") if n)
        if self.split not in SPLITS or (self.split != "Y" and not self.colour):
            raise ValueError(f"{INTEGRATOR}: 'split' must be one of {SPLITS} ('RGB' and 'bands' with 'colour')")
        if self.split == "bands" and (self.bands < 1 or not self.srf_names):
            raise ValueError(f"{INTEGRATOR}: 'split' bands needs 'bands' >= 1 and 'srfs'")
        self.srfs = [_srf(n) for n in self.srf_names] if self.split == "bands" else []
        if (self.reflected is None) != (not self.reflectors):
            raise ValueError(f"{INTEGRATOR}: give both 'reflected' and 'reflectors', or neither")

    def aov_names(self) -> list[str]:
        return split_names(self.split, self.bands, self.srf_names) if self.patch else []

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
        wavelengths = ray.wavelengths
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
        return mi.Spectrum(c[0] + c[1] + c[2] + c[3]), valid, self._aovs(c, scene, wavelengths)

    def _aovs(self, c: tuple, scene: Any = None, wavelengths: Any = None) -> list[Any]:
        """The AOV values with a ``patch`` (none without): C0 … C3, split as ``split`` says."""
        if not self.patch:
            return []
        if self.split == "Y":
            return [lum(x) for x in c] if self.colour else list(c)
        if self.split == "RGB":
            return [x[i] for x in c for i in range(3)]
        return self._band_aovs(c, scene, wavelengths)

    def _band_aovs(self, c: tuple, scene: Any, wavelengths: Any) -> list[Any]:
        """AOV (k, j, f): the mean over wavelength samples i of box_j(λ_i)·S_f(λ_i)·c_k[i] / p(λ_i)."""
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wavelengths = wavelengths
        pdf = scene.sensors()[0].film().sensor_response_function().pdf_spectrum(si)
        inv = dr.select(pdf > 0, dr.rcp(pdf), 0.0) * (1.0 / dr.size_v(mi.Spectrum))
        n = dr.size_v(mi.Spectrum)
        lo, hi = BAND_NM
        width = (hi - lo) / self.bands
        band = [dr.clip(mi.Int32(dr.floor((wavelengths[i] - lo) / width)), 0, self.bands - 1) for i in range(n)]
        weights = [srf.eval(si) * inv for srf in self.srfs]  # S_f(λ_i) / (n p(λ_i)), per sample
        out = []
        for x in c:
            for j in range(self.bands):
                inside = [b == j for b in band]
                for w in weights:
                    terms = [dr.select(inside[i], w[i] * x[i], 0.0) for i in range(n)]
                    out.append(sum(terms[1:], terms[0]))
        return out


def _srf(name: str) -> Any:
    """The response function ``name`` (X, Y, Z, L, M, S) as a Mitsuba ``regular`` spectrum (the specfilm's own)."""
    from scene_ir.colour import cmfs

    from .channels import _BANDS
    from .spectra import regular

    table, col = _BANDS[name]
    return mi.load_dict(regular(cmfs(table)[:, col]))


def register() -> type:
    """Register this integrator with the active Mitsuba variant (once); returns its class."""
    return register_integrator(INTEGRATOR, StimulusPathMethods, "StimulusPath")
