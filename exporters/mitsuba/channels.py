"""Which channels a reference render gives, the film that records them and the exact linear map between the two.

A render asks for one channel set (:data:`CHANNEL_SETS`): ``Y`` (luminance), ``XYZ`` (CIE 1931 2°), ``LMS``
(Stockman & Sharpe 2° cones) or ``RGB`` (linear Rec. 709); the default is ``Y`` for a grey scene and ``XYZ``
for a colour one. :class:`ChannelPlan` says, for the variant kind that renders (:mod:`.spectra`), what the film
records and how each film pixel becomes the channels (plain numpy, in float64):

* a **grey** scene in a mono or rgb variant records Y (Mitsuba's ``luminance`` film, as always); its XYZ, RGB
  or LMS are Y times the equal-energy white's tristimulus values, exactly: every value of a grey scene is a
  flat spectrum, so every pixel's spectrum is flat too;
* an **RGB** scene in an rgb variant records linear Rec. 709 RGB (``rgb`` film); XYZ and Y follow exactly by
  :func:`scene_ir.colour.rgb_to_xyz`;
* a **spectral** variant records Mitsuba's ``specfilm`` with one band per response function of
  :func:`scene_ir.colour.cmfs` (x̄ȳz̄, or l̄m̄s̄ and ȳ for luminance). Mitsuba's specfilm gives ∫ L(λ)·S(λ) dλ
  over 360–830 nm, unnormalised (measured: a flat spectrum of 1 gives ∫S, e.g. 106.86 for ȳ), so each band is
  divided by ∫ȳ (:func:`scene_ir.colour.y_integral`): a flat spectrum 1 has Y = 1 and X = ∫x̄/∫ȳ, the
  conventions of :mod:`scene_ir.colour`. RGB is XYZ through the inverse of the Rec. 709 matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scene_ir.colour import CHANNEL_SETS, check_channels, cmfs, default_channels, rgb_to_xyz, white, y_integral
from scene_ir.errors import SceneError

from .spectra import KINDS, needed_kind, regular, variant_kind

__all__ = ["CHANNEL_SETS", "default_channels", "check_channels", "ChannelPlan", "channel_plan"]

#: Response function of each band a specfilm can record: (cmfs name, column).
_BANDS = {"X": ("xyz", 0), "Y": ("xyz", 1), "Z": ("xyz", 2), "L": ("lms", 0), "M": ("lms", 1), "S": ("lms", 2)}
_REC709 = "linear-rec709"


@dataclass(frozen=True)
class ChannelPlan:
    """The channels of one render: ``kind`` (mono, rgb, spectral) renders a scene of colour ``model`` as ``channels``."""

    kind: str
    model: str
    channels: str

    def __post_init__(self) -> None:
        need = needed_kind(self.model, self.channels)
        if KINDS.index(self.kind) < KINDS.index(need):
            raise SceneError(
                "variant", f"a {self.kind} variant cannot render this scene as {self.channels}: use a {need} one"
            )

    @property
    def names(self) -> tuple[str, ...]:
        """The output channels' names, e.g. ("X", "Y", "Z")."""
        return CHANNEL_SETS[self.channels]

    @property
    def plain(self) -> bool:
        """True for a luminance render of a grey scene in a mono or rgb variant: exactly the render of old."""
        return self.channels == "Y" and self.film_bands == ("Y",) and self.kind != "spectral"

    @property
    def film_bands(self) -> tuple[str, ...]:
        """What the film records: ("Y",) luminance, ("R", "G", "B"), or a specfilm's bands."""
        if self.kind == "spectral":
            return {"Y": ("Y",), "LMS": ("L", "M", "S", "Y")}.get(self.channels, ("X", "Y", "Z"))
        return ("Y",) if self.model == "mono" else ("R", "G", "B")

    def film(self, width: int, height: int, rfilter: str) -> dict[str, Any]:
        """The sensor's film dict."""
        film: dict[str, Any] = {"width": int(width), "height": int(height)}
        if self.kind != "spectral":
            fmt = "luminance" if self.film_bands == ("Y",) else "rgb"
            return {
                "type": "hdrfilm",
                **film,
                "pixel_format": fmt,
                "component_format": "float32",
                "rfilter": {"type": rfilter},
            }
        bands = {f"band{i}_{b}": regular(cmfs(_BANDS[b][0])[:, _BANDS[b][1]]) for i, b in enumerate(self.film_bands)}
        return {"type": "specfilm", **film, "component_format": "float32", "rfilter": {"type": rfilter}, **bands}

    def convert(self, image: np.ndarray) -> np.ndarray:
        """A film image (H, W, F) as (H, W, 1 + C) float32: Y, then the C channels (only Y when ``channels`` is Y)."""
        f = np.asarray(image, dtype=np.float64)[..., : len(self.film_bands)]
        if self.kind == "spectral":
            f = f / y_integral()
        if self.film_bands == ("Y",):
            y = f[..., 0]
            out = y[..., None] * white(self.channels) if self.channels != "Y" else None
        elif self.film_bands == ("R", "G", "B"):
            xyz = f @ rgb_to_xyz(_REC709).T
            y, out = xyz[..., 1], {"RGB": f, "XYZ": xyz}.get(self.channels)
        elif self.channels == "LMS":
            y, out = f[..., 3], f[..., :3]
        else:
            y = f[..., 1]
            out = np.linalg.solve(rgb_to_xyz(_REC709), f[..., None])[..., 0] if self.channels == "RGB" else f
        if self.channels == "Y":
            return y.astype(np.float32)
        return np.concatenate([y[..., None], out], axis=-1).astype(np.float32)


def channel_plan(scene: Any, variant: str | None, channels: str | None) -> ChannelPlan:
    """The plan of rendering ``scene`` in ``variant`` (None or ``auto``: the kind the scene needs) as ``channels``
    (None: :func:`default_channels`). Pure: imports no renderer."""
    model = scene.colour_model
    chans = check_channels(channels or default_channels(model))
    kind = needed_kind(model, chans) if variant in (None, "auto") else variant_kind(variant)
    return ChannelPlan(kind, model, chans)
