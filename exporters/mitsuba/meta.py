"""The sidecar metadata of Mitsuba renders: what was rendered, how, with which seeds, and how long it took.

:class:`ReferenceMeta` is built once, by :func:`exporters.mitsuba.render_reference`;
:class:`DenoisedMeta` by :func:`exporters.mitsuba.render_denoised`. Their
``to_json()`` is what the sidecar holds beside the scene hashes (key for key,
in that order).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from scene_ir.records import JsonRecord, RegionStat, records_json

from .options import MitsubaOptions, TargetSE

__all__ = ["ReferenceMeta", "DenoisedMeta", "frame_json"]


def frame_json(frame: tuple[tuple[float, float, float], float] | None) -> dict[str, Any] | None:
    """A re-framing (:func:`scene_ir.frame.render_frame`) as the sidecar's ``frame``: ``{offset, scale}`` or None."""
    return None if frame is None else {"offset": list(frame[0]), "scale": frame[1]}


@dataclass(frozen=True)
class ReferenceMeta(JsonRecord):
    """A reference render's settings, seeds and timings (the sidecar's ``renderer`` … ``wall_s``).

    Attributes
    ----------
    versions
        ``mitsuba_version`` and ``drjit_version``.
    options
        The resolved options rendered with (their ``to_json()`` fields are the sidecar's settings).
    spp, spp_requested, batches, spp_per_batch
        Samples per pixel rendered (batches × per batch) and asked for.
    seed, seeds, seed_scheme
        The base seed, every batch's seed and how they were made.
    frame
        The re-framing the scene was rendered in, or None.
    target
        The ``--target-se`` request, or None.
    achieved_patch_rel_se, target_rounds_spp_per_batch
        With a target: the patches' relative SE reached and the spp each round added per batch; else None.
    width, height
        Image size, pixels.
    load_s, batch_s, wall_s
        Scene load time, every batch's render time, and the whole call's time (s; a guide's training included).
    guide
        A guided render's guide (``render --guided``): its training settings, seeds, size and ``train_s``; else None.
    colour_approximations
        A colour render's approximations (:func:`exporters.mitsuba.spectra.approximations`; empty: exact); None
        for a grey luminance render (then the sidecar has no such key). Its channels are ``options.channels``.
    """

    versions: dict[str, str]
    options: MitsubaOptions
    spp: int
    spp_requested: int
    batches: int
    spp_per_batch: int
    seed: int
    seeds: list[int]
    seed_scheme: str
    width: int
    height: int
    load_s: float
    batch_s: list[float]
    wall_s: float
    frame: tuple[tuple[float, float, float], float] | None = None
    target: TargetSE | None = None
    achieved_patch_rel_se: float | None = None
    target_rounds_spp_per_batch: list[int] | None = None
    guide: dict[str, Any] | None = None
    colour_approximations: list[str] | None = None
    renderer: str = "mitsuba"

    @property
    def render_s(self) -> float:
        """Time spent rendering batches (s)."""
        return sum(self.batch_s)

    def to_json(self) -> dict[str, Any]:
        """The sidecar's fields, in the sidecar's order."""
        return {
            "renderer": self.renderer,
            **self.versions,
            **self.options.to_json(),
            "spp": self.spp,
            "spp_requested": self.spp_requested,
            "batches": self.batches,
            "spp_per_batch": self.spp_per_batch,
            "seed": self.seed,
            "seeds": self.seeds,
            "seed_scheme": self.seed_scheme,
            "frame": frame_json(self.frame),
            **(self.target.to_json() if self.target else {"target_se": None}),
            "achieved_patch_rel_se": self.achieved_patch_rel_se,
            "target_rounds_spp_per_batch": self.target_rounds_spp_per_batch,
            **({"guide": self.guide} if self.guide is not None else {}),
            **({"colour_approximations": self.colour_approximations} if self.colour_approximations is not None else {}),
            "width": self.width,
            "height": self.height,
            "load_s": self.load_s,
            "batch_s": self.batch_s,
            "first_batch_s": self.batch_s[0],
            "render_s": self.render_s,
            "wall_s": self.wall_s,
        }


@dataclass(frozen=True)
class DenoisedMeta(JsonRecord):
    """A denoised render: the raw (box-filtered) reference's metadata, the denoiser's settings and times.

    Attributes
    ----------
    raw
        The raw render's metadata (its ``wall_s`` is replaced by this record's).
    raw_regions
        The raw render's regions, with their standard errors.
    guide_spp, filter_match_sigma_px
        Samples per pixel of the albedo and normal guides; σ of the Gaussian that matches the reference's filter.
    times
        The steps' times (s): ``guides_s``, ``denoise_s``.
    wall_s
        The whole call's time, raw render included (s).
    """

    raw: ReferenceMeta
    raw_regions: dict[str, RegionStat]
    guide_spp: int
    filter_match_sigma_px: float
    wall_s: float
    times: dict[str, float] = field(default_factory=dict)
    denoiser: str = "Intel Open Image Denoise (pyoidn), RT filter, hdr, quality high, albedo + normal guides"

    def to_json(self) -> dict[str, Any]:
        """The raw render's fields (``wall_s`` in its place, updated), then the denoiser's."""
        return {
            **self.raw.to_json(),
            "denoised": True,
            "denoiser": self.denoiser,
            "guide_spp": self.guide_spp,
            "filter_match_sigma_px": self.filter_match_sigma_px,
            "standard_errors": "not applicable: the denoised image is biased and its pixels are not independent; "
            "raw_regions gives the undenoised render's means ± SE",
            "raw_regions": records_json(self.raw_regions),
            **self.times,
            "wall_s": self.wall_s,
        }
