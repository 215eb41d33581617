"""The spectral bake's bands: equal-width bands over 360–830 nm, band means, and their measured colour error.

A spectral scene bakes in :data:`SPECTRAL_BANDS` bands that split :data:`scene_ir.colour.GRID_NM` (471 samples,
1 nm apart) into runs of equal length (``numpy.array_split``: 6 or 7 nm each). Every spectrum (light or
reflectance) enters the bake as its mean over each band; a band's radiance becomes X, Y, Z (or L, M, S) through
the band's colour-matching integrals ``Σ_band cmf / Σ ȳ`` (:func:`band_weights`), so a flat spectrum of value v
has Y = v exactly.

The band count is measured, not guessed (:func:`band_error`): for the 24 ColorChecker spectra (colour-science's
``BabelColor Average``) under a 3000 K blackbody and under D65, the exact XYZ of one bounce (ρ·L) and of two
bounces (ρ₁·ρ₂·L, all 576 pairs), integrated on the 1 nm grid, against the band approximation. 72 is the smallest
count whose worst (x, y) error is below 0.001 and worst relative Y error below 0.3% (docs/colour.md has the
table). Imports colour-science through :mod:`scene_ir.colour` only when called.
"""

from __future__ import annotations

import functools

import numpy as np

from ..colour import GRID_NM, cmfs, y_integral

__all__ = [
    "SPECTRAL_BANDS",
    "band_error",
    "band_matrix",
    "band_means",
    "band_weights",
    "colorchecker",
    "measured_error",
    "worst_error",
]

#: Bands of a spectral bake (the smallest count meeting the goals of :func:`band_error`).
SPECTRAL_BANDS = 72


@functools.cache
def band_matrix(n: int = SPECTRAL_BANDS) -> np.ndarray:
    """(n, len(GRID_NM)) read-only indicator of which grid samples each band holds (equal runs, in order)."""
    out = np.zeros((n, len(GRID_NM)))
    for b, idx in enumerate(np.array_split(np.arange(len(GRID_NM)), n)):
        out[b, idx] = 1.0
    out.setflags(write=False)
    return out


def band_means(values: np.ndarray, n: int = SPECTRAL_BANDS) -> np.ndarray:
    """Means over each band of spectra on :data:`GRID_NM` (last axis: wavelength) → (..., n)."""
    b = band_matrix(n)
    return np.asarray(values, dtype=np.float64) @ b.T / b.sum(axis=1)


@functools.cache
def band_weights(name: str = "xyz", n: int = SPECTRAL_BANDS) -> np.ndarray:
    """(n, 3) read-only: each band's integral of the ``name`` colour-matching functions over Σ ȳ (1 nm steps).

    Band values v (..., n) give tristimulus values ``v @ band_weights(name, n)``, in the conventions of
    :func:`scene_ir.colour.integrate`.
    """
    out = band_matrix(n) @ cmfs(name) / y_integral()
    out.setflags(write=False)
    return out


def _xy(xyz: np.ndarray) -> np.ndarray:
    return xyz[..., :2] / xyz.sum(axis=-1, keepdims=True)


def band_error(n: int, light: np.ndarray, reflectances: np.ndarray) -> dict[str, tuple[float, float]]:
    """Worst (x, y) error and worst relative Y error of ``n`` bands against the 1 nm integral.

    Parameters
    ----------
    n
        Band count.
    light
        (len(GRID_NM),) the light's spectrum on the grid (any scale).
    reflectances
        (K, len(GRID_NM)) reflectance spectra on the grid.

    Returns
    -------
    dict
        ``{"one": (dxy, dY), "two": (dxy, dY)}``: one bounce (ρ·L, K spectra) and two bounces (ρᵢ·ρⱼ·L, K² pairs);
        dxy is the largest |Δx| or |Δy|, dY the largest |Y_bands / Y_exact − 1|.
    """
    xbar = cmfs("xyz") / y_integral()
    w = band_weights("xyz", n)
    lb, rb = band_means(light, n), band_means(reflectances, n)
    k = len(reflectances)
    cases = {
        "one": (reflectances * light, rb * lb),
        "two": (
            (reflectances[:, None] * reflectances[None] * light).reshape(k * k, -1),
            (rb[:, None] * rb[None] * lb).reshape(k * k, -1),
        ),
    }
    out = {}
    for name, (exact, bands) in cases.items():
        xe, xa = exact @ xbar, bands @ w
        out[name] = (float(np.abs(_xy(xe) - _xy(xa)).max()), float(np.abs(xa[:, 1] / xe[:, 1] - 1.0).max()))
    return out


def colorchecker() -> np.ndarray:
    """(24, len(GRID_NM)) the ColorChecker reflectances (``BabelColor Average``) on the grid, as the IR reads them
    (:func:`scene_ir.colour_room.checker_spectrum`: linear between samples, constant beyond the ends)."""
    from ..colour import _colour
    from ..colour_room import checker_spectrum

    names = list(_colour().SDS_COLOURCHECKERS["BabelColor Average"])
    return np.array([np.interp(GRID_NM, *np.asarray(checker_spectrum(k), dtype=np.float64).T) for k in names])


@functools.cache
def measured_error(n: int) -> dict[tuple[str, str], tuple[float, float]]:
    """:func:`band_error` of ``n`` bands for the ColorChecker under a 3000 K blackbody and D65:
    ``{(light, "one" | "two"): (dxy, dY)}``."""
    from ..colour import Blackbody, Illuminant

    refl = colorchecker()
    out = {}
    for name, light in (("3000 K", Blackbody(blackbody=3000.0)), ("D65", Illuminant(illuminant="D65"))):
        for bounces, err in band_error(n, light.on_grid(), refl).items():
            out[(name, bounces)] = err
    return out


def worst_error(n: int) -> tuple[float, float]:
    """The worst (x, y) error and the worst relative Y error of :func:`measured_error`."""
    errs = measured_error(n).values()
    return max(e[0] for e in errs), max(e[1] for e in errs)
