"""One result type for every renderer: reference, preview and viewer renders share it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .records import Approximation, LegendEntry, RegionStat

__all__ = ["RenderResult"]


@dataclass
class RenderResult:
    """A rendered luminance image with what is known of its noise.

    Attributes
    ----------
    luminance
        (H, W) float32 linear luminance Y (the scene's radiance units). Every render has it, grey or colour.
    ids
        (H, W) int32 object ids (0 = nothing, k = ``scene.objects[k-1]``), or None when unknown.
    regions
        name -> per-object and per-group mean luminance ± standard error and pixel count
        (:func:`scene_ir.stats.region_stats`).
    legend
        id (as a string) -> what that id shows (:func:`scene_ir.stats.legend`).
    meta
        Renderer, versions, settings, seeds and timings (s); spread into the sidecar. A renderer gives its
        typed record (e.g. ``exporters.mitsuba.ReferenceMeta``, a :class:`scene_ir.records.JsonRecord`);
        :func:`scene_ir.bundle.read_bundle` gives the sidecar's dict.
    stderr
        (H, W) per-pixel standard error of ``luminance``, or None for a deterministic image.
    batches
        (B, H, W) independent renders of equal sample count whose mean is ``luminance``, or None.
    approximations
        What the renderer does differently from the path-traced reference.
    name
        Where it came from (a file name), for messages.
    response
        The comparison patch's response rendered with it (``exporters.mitsuba.Response``: ``to_json()``,
        ``mean`` (K, H, W) and ``batches`` (B, K, H, W)), or None; :func:`scene_ir.bundle.response_files`
        writes it.
    channels
        The image's channel names, e.g. ``("Y",)`` (every grey render), ``("X", "Y", "Z")``, ``("R", "G", "B")``
        (linear Rec. 709) or ``("L", "M", "S")`` (Stockman & Sharpe 2°); :mod:`scene_ir.colour` defines them.
    colour
        (C, H, W) float32 mean of each of ``channels``; None for a ``("Y",)`` image (then ``luminance`` is it).
    colour_stderr
        (C, H, W) per-pixel standard error of ``colour``, or None.
    colour_batches
        (B, C, H, W) independent renders whose mean is ``colour``, or None.
    """

    luminance: np.ndarray
    ids: np.ndarray | None = None
    regions: dict[str, RegionStat] = field(default_factory=dict)
    legend: dict[str, LegendEntry] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)
    stderr: np.ndarray | None = None
    batches: np.ndarray | None = None
    approximations: list[Approximation] = field(default_factory=list)
    name: str = "image"
    response: Any = None
    channels: tuple[str, ...] = ("Y",)
    colour: np.ndarray | None = None
    colour_stderr: np.ndarray | None = None
    colour_batches: np.ndarray | None = None

    def channel(self, name: str) -> np.ndarray:
        """(H, W) mean of one channel (``Y`` is always there: :attr:`luminance`)."""
        if name == "Y" and (self.colour is None or "Y" not in self.channels):
            return self.luminance
        if self.colour is None or name not in self.channels:
            raise KeyError(f"{self.name} has no channel {name!r} (has {', '.join(self.channels)})")
        return self.colour[self.channels.index(name)]

    def region(self, mask: np.ndarray) -> tuple[float, float, str]:
        """(mean, standard error, how the error was estimated) of the luminance over ``mask``.

        From the batches when there are two or more (exact for any mask), else
        from the per-pixel standard errors assuming independent pixels, else 0
        ('none': a deterministic image such as a rasterized preview).
        """
        n = int(mask.sum())
        mean = float(self.luminance[mask].astype(np.float64).mean())
        if self.batches is not None and len(self.batches) > 1:
            per = self.batches[:, mask].astype(np.float64).mean(axis=1)
            return mean, float(per.std(ddof=1) / math.sqrt(len(per))), "batches"
        if self.stderr is not None and np.isfinite(self.stderr[mask]).all():
            return mean, float(math.sqrt(float((self.stderr[mask].astype(np.float64) ** 2).sum())) / n), "pixels"
        return mean, 0.0, "none"
