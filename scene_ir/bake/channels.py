"""The channels a bake solves in: one (grey), linear Rec. 709 R, G, B, or spectral bands (:mod:`.bands`).

Every per-vertex array of a grey bake is (N,), as it has always been; a colour bake's arrays carry the
channels last, (N, C). Values enter as:

* **grey** (``mono``): the number itself (colour-science is never imported);
* **rgb**: a grey light v is the equal-energy white, v · M⁻¹·XYZ(E) with M the Rec. 709 matrix; a grey
  reflectance v is (v, v, v); RGB values in any space are converted with ``in_space("linear-rec709")``;
* **spectral**: the band means of the value's spectrum (:func:`scene_ir.colour.spectrum_on_grid`; a grey
  value is flat). An RGB value in a spectral scene has no spectrum and is refused in one line.

:meth:`BakeChannels.to_channels` turns the bake's channels into output channels (Y, XYZ, RGB, LMS).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..colour import CHANNEL_SETS, check_channels, colour_values, default_channels, is_grey, spectrum_on_grid, white
from ..errors import SceneError
from .bands import SPECTRAL_BANDS, band_means, band_weights

__all__ = ["CHANNEL_SETS", "MONO", "BakeChannels", "bake_channels", "output_channels", "white"]

_REC709 = "linear-rec709"


@dataclass(frozen=True)
class BakeChannels:
    """What one bake's channels are: ``model`` mono (one channel), rgb (R, G, B) or spectral (``n`` bands)."""

    model: str = "mono"
    n: int = 1

    @property
    def grey(self) -> bool:
        return self.model == "mono"

    def key(self) -> dict[str, Any] | None:
        """What a cache key adds for these channels (None for grey: grey keys are as they were)."""
        return None if self.grey else {"model": self.model, "channels": self.n}

    def shape(self, n: int) -> tuple[int, ...]:
        """The shape of n per-vertex values: (n,) grey, (n, C) colour."""
        return (n,) if self.grey else (n, self.n)

    def col(self, a: Any) -> Any:
        """``a`` (N,) made to broadcast against (N, C) channel arrays (grey: ``a`` itself)."""
        return a if self.grey else np.asarray(a)[..., None]

    def emission(self, value: Any) -> Any:
        """A light value (radiance, intensity, irradiance) in the bake's channels (grey: the number)."""
        return value if self.grey else _emission(self, value)

    def reflectance(self, value: Any) -> Any:
        """An albedo in the bake's channels (grey: the number)."""
        return value if self.grey else _reflectance(self, value)

    def to_channels(self, values: np.ndarray, channels: str) -> tuple[np.ndarray | None, np.ndarray]:
        """(colour (C, M) or None for ``Y``, Y (M,)) in float64 of bake values (M,) grey or (M, C).

        Refuses ``LMS`` of an RGB bake in one line (cone responses need spectra).
        """
        v = np.asarray(values, dtype=np.float64)
        if self.grey:
            return (None if channels == "Y" else white(channels)[:, None] * v[None]), v
        from ..colour import rgb_to_xyz

        if self.model == "rgb":
            if channels == "LMS":
                raise SceneError("channels", "LMS needs spectra: an RGB scene has none (use XYZ or RGB)")
            xyz = v @ rgb_to_xyz(_REC709).T
            out = {"RGB": v, "XYZ": xyz, "Y": None}[channels]
        else:
            xyz = v @ band_weights("xyz", self.n)
            out = {"XYZ": xyz, "Y": None}.get(channels)
            if channels == "LMS":
                out = v @ band_weights("lms", self.n)
            elif channels == "RGB":
                out = np.linalg.solve(rgb_to_xyz(_REC709), xyz.T).T
        return (None if out is None else np.ascontiguousarray(out.T)), xyz[:, 1]

    def image(self, values: np.ndarray, channels: str, shape: tuple[int, int]) -> tuple[np.ndarray, Any]:
        """(luminance (H, W), colour (C, H, W) or None) float32 of shaded values (H·W,) or (H·W, C) as ``channels``.

        An RGB image's luminance is :func:`scene_ir.bundle.rgb_luminance` of its float32 R, G, B (exactly what
        :func:`scene_ir.bundle.read_bundle` computes from the file).
        """
        from ..bundle import rgb_luminance

        colour, y = self.to_channels(values, channels)
        if colour is None:
            return y.reshape(shape).astype(np.float32), None
        colour = colour.reshape(len(colour), *shape).astype(np.float32)
        lum = rgb_luminance(colour) if channels == "RGB" else y.reshape(shape).astype(np.float32)
        return lum, colour


#: The grey bake's channels: one, the numbers themselves.
MONO = BakeChannels()


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@functools.lru_cache(maxsize=1024)
def _emission(ch: BakeChannels, value: Any) -> np.ndarray:
    if ch.model == "rgb":
        return _frozen(float(value) * white("RGB") if is_grey(value) else value.in_space(_REC709))
    return _frozen(band_means(spectrum_on_grid(value), ch.n))


@functools.lru_cache(maxsize=1024)
def _reflectance(ch: BakeChannels, value: Any) -> np.ndarray:
    if is_grey(value):
        return _frozen(np.full(ch.n, float(value)))
    if ch.model == "rgb":
        return _frozen(value.in_space(_REC709))
    return _frozen(band_means(spectrum_on_grid(value), ch.n))


def output_channels(scene: Any, channels: str | None, tier: str) -> str:
    """The channel set ``tier`` renders: ``channels``, or ``Y`` for a grey scene and ``XYZ`` for a colour one.

    Raises
    ------
    SceneError
        In one line, for an unknown set, for ``LMS`` of an RGB scene (cone responses need spectra, which an RGB
        scene does not have) and for an RGB value in a spectral scene (:func:`bake_channels`).
    """
    chans = check_channels(channels or default_channels(scene.colour_model))
    if chans == "LMS" and scene.colour_model == "rgb":
        raise SceneError("channels", f"{tier} cannot give LMS of an RGB scene: cone responses need spectra (use XYZ)")
    bake_channels(scene)
    return chans


def bake_channels(scene: Any) -> BakeChannels:
    """The channels ``scene`` bakes in: :data:`MONO` for a grey scene, RGB, or :data:`SPECTRAL_BANDS` bands.

    Raises
    ------
    SceneError
        For an RGB value in a spectral scene (one line naming it): the bake needs its spectrum.
    """
    model = scene.colour_model
    if model == "mono":
        return MONO
    if model == "rgb":
        return BakeChannels("rgb", 3)
    for label, path, value in colour_values(scene):
        if value.model == "rgb":
            raise SceneError(
                label or "scene",
                f"{path} is RGB in a spectral scene; the light bake needs a spectrum for every value of a spectral "
                "scene (give it as a spectrum)",
            )
    return BakeChannels("spectral", SPECTRAL_BANDS)
