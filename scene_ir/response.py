"""The comparison patch's response, renderer-neutral: which patch, and the image at any of its albedos.

A render split by k, the number of diffuse reflections off the comparison patch
(:mod:`exporters.mitsuba.stimulus`), gives images C_k; the image with the
patch at albedo α is I(α) = Σ_k C_k · r^k with r = α/α₀, α₀ the patch's albedo
when rendered. The last channel holds k ≥ its index, lumped, and is scaled by
r^index (exact when those paths are negligible, as for a flat patch they are:
a path must leave and come back to it between two of its reflections).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import SceneError
from .ir import Diffuse, Scene

__all__ = ["comparison_patch", "check_albedo", "synthesize", "synthesize_batches"]


def comparison_patch(scene: Scene) -> tuple[str, float]:
    """Name and albedo α₀ of the scene's one comparison patch (a shape of uniform Diffuse material, α₀ > 0).

    Any shape will do: the split by reflections off the patch only needs its albedo to scale every
    reflection the same way, which a uniform Lambertian material does whatever its shape.
    """
    patches = [o for o in scene.objects if o.role == "comparison_patch"]
    if len(patches) != 1:
        raise SceneError("comparison response", f"needs one object of role comparison_patch (found {len(patches)})")
    p = patches[0]
    mat = getattr(p, "material", None)
    if not isinstance(mat, Diffuse) or not mat.is_uniform:
        raise SceneError(p.label, "the comparison patch must be a shape of uniform Diffuse material")
    albedo = float(mat.reflectance)
    if not albedo > 0:
        raise SceneError(p.label, f"the comparison patch's albedo must be > 0 to scale it (got {albedo:g})")
    return p.name, albedo


def check_albedo(albedo: float) -> float:
    """``albedo`` as a float, or a one-line :class:`SceneError` outside [0, 1]."""
    a = float(albedo)
    if not (math.isfinite(a) and 0.0 <= a <= 1.0):
        raise SceneError("--albedo", f"must be in [0, 1] (got {albedo})")
    return a


def synthesize(channels: np.ndarray, albedo: float, albedo0: float) -> np.ndarray:
    """I(α) = Σ_k C_k · (α/α₀)^k of channels (..., K, H, W) (C0 … C_{K−1}), float32 (..., H, W)."""
    c = np.asarray(channels, dtype=np.float32)
    r = np.float32(check_albedo(albedo) / albedo0)
    out = c[..., -1, :, :].copy()
    for k in range(c.shape[-3] - 2, -1, -1):  # Horner: C0 + r (C1 + r (C2 + ...))
        out *= r
        out += c[..., k, :, :]
    return out


def synthesize_batches(batches: np.ndarray, albedo: float, albedo0: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean and standard error of I(α) from (B, K, H, W) batches (B ≥ 2), float32 (H, W) each."""
    b = synthesize(batches, albedo, albedo0).astype(np.float64)
    if len(b) < 2:
        raise SceneError("comparison response", "needs at least 2 batches for standard errors")
    mean = b.mean(axis=0)
    se = b.std(axis=0, ddof=1) / math.sqrt(len(b))
    return mean.astype(np.float32), se.astype(np.float32)
