"""How Mitsuba renders: one typed record of the render options and one of the ``--target-se`` stopping rule.

The reference renderer, the bench and studies all describe a Mitsuba render
with :class:`MitsubaOptions`; the sidecar's settings are its
:meth:`MitsubaOptions.to_json`, so what was asked and what is recorded cannot
drift apart. :class:`ReferenceOptions` is one whole reference render's request
(samples, seed, batches, those options, a target SE, the comparison response):
the options of the ``reference`` and ``denoised`` tiers (``scene_ir_app.tiers``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "ENV_SAMPLING_WEIGHT",
    "RR_DEPTH",
    "LIGHT_WEIGHTS",
    "PILOT_SPP",
    "MAX_SPP",
    "MIN_TARGET_BATCHES",
    "GUIDED_INTEGRATOR",
    "GUIDE_ALPHA",
    "GUIDE_TRAINING",
    "guide_training",
    "MitsubaOptions",
    "TargetSE",
    "ReferenceOptions",
]

#: Emitter-sampling weight of the uniform environment in the reference. 0: light samples go to the sphere
#: lights only, and the environment is reached by BSDF-sampled rays, which Mitsuba then weights 1 (MIS),
#: so the estimate stays unbiased. Measured on the default room at 128², 4 × 1024 spp per weight:
#: standard patch −0.23% (z −0.62), comparison +0.76% (z 1.75) against weight 1, and 1.21-1.25x the
#: efficiency (1 / (mean per-pixel variance × time)). For a uniform environment over diffuse surfaces
#: cosine-weighted BSDF sampling is already its ideal sampler. Scenes without a lamp keep weight 1.
ENV_SAMPLING_WEIGHT = 0.0
#: Russian-roulette start depth of the path tracer (Mitsuba's default; docs/bench measures others).
RR_DEPTH = 5
#: Lamp emitter-sampling weights: 'uniform' (Mitsuba's default) or 'power' (docs/bench).
LIGHT_WEIGHTS = "uniform"
#: Samples per batch slot in the first round of ``--target-se``.
PILOT_SPP = 4
#: Default bound of ``--target-se`` on the total samples per pixel (2^20).
MAX_SPP = 2**20
#: ``--target-se`` grows at least this many equal batches (fewer make the SE that drives it too noisy).
MIN_TARGET_BATCHES = 4

#: ``render --guided`` (#20): the guided path tracer (:mod:`exporters.mitsuba.guided`), its α at every diffuse
#: vertex, and its guide's training (:func:`exporters.mitsuba.guided.train_guide` arguments; ``paths`` is the
#: most per pass, see :func:`guide_training`). At 128² these measured best of those tried: the per-pixel
#: variance 1.44× below ``path`` at equal spp (docs/bench/guided.md).
GUIDED_INTEGRATOR = "guidedpath"
GUIDE_ALPHA = 0.7
GUIDE_TRAINING: dict[str, int | float] = {
    "passes": 4,
    "paths": 2**20,
    "voxels": 16,
    "nz": 16,
    "nphi": 32,
    "floor": 0.05,
}
#: Fewest training paths per pass (a small render's guide is coarse, and still unbiased).
MIN_GUIDE_PATHS = 2**15

IntegratorProp = tuple[str, int | float | bool]


def guide_training(pixels: int, spp: int | None) -> dict[str, int | float]:
    """:data:`GUIDE_TRAINING` for a render of ``pixels`` pixels at ``spp`` samples each: each pass traces a
    sixteenth of the render's samples, so the 4 passes cost about a quarter of the render, within
    [:data:`MIN_GUIDE_PATHS`, ``GUIDE_TRAINING["paths"]``]. ``spp`` None (a ``--target-se`` render, whose
    samples are not known before it ends) counts as 64 spp: the most from 128² up."""
    most = int(GUIDE_TRAINING["paths"])
    paths = min(most, max(MIN_GUIDE_PATHS, pixels * (64 if spp is None else spp) // 16))
    return {**GUIDE_TRAINING, "paths": paths}


@dataclass(frozen=True)
class MitsubaOptions:
    """Everything about a Mitsuba render that is not the scene, the samples or the seeds.

    Attributes
    ----------
    variant
        ``auto``, one of :data:`exporters.mitsuba.VARIANTS`, or None for the
        active variant (``auto`` when none is). A render records the resolved name.
    threads
        Render threads (None: every core). A render records the number used.
    integrator
        ``path`` (Mitsuba's C++ path tracer), ``prb`` (the same estimator in
        Python on Dr.Jit, primal only) or a registered plugin such as the
        bench's ``splitpath``.
    max_depth
        Longest path, in vertices (-1: unlimited; None: the scene's render hint).
    sampler
        Mitsuba sampler plugin (the published stimulus used ``independent``).
    rfilter
        Film reconstruction filter: ``gaussian`` (Mitsuba's default, used by the
        published stimulus) or ``box`` (per-pixel estimates independent).
    env_sampling_weight
        Emitter-sampling weight of the uniform environment (:data:`ENV_SAMPLING_WEIGHT`;
        1 is Mitsuba's default and the published one; a scene without a lamp always gets 1).
    rr_depth
        Path depth at which Russian roulette starts (unbiased at any value).
    light_weights
        ``uniform`` (every lamp equally likely) or ``power`` (each lamp's
        emitter-sampling weight is its radiant power, W up to the scene's scale;
        unbiased either way).
    integrator_props
        Further integrator properties as ``(name, value)`` pairs, e.g.
        ``(("split", 4),)`` for ``splitpath``.
    channels
        ``Y``, ``XYZ``, ``LMS`` or ``RGB`` (:mod:`exporters.mitsuba.channels`); None: ``Y`` for a grey scene,
        ``XYZ`` for a colour one. A render records the resolved set (the sidecar's ``channels``, left out for
        ``Y``, so that a grey render's sidecar is what it always was).
    """

    variant: str | None = "auto"
    threads: int | None = None
    integrator: str = "path"
    max_depth: int | None = None
    sampler: str = "independent"
    rfilter: str = "gaussian"
    env_sampling_weight: float = ENV_SAMPLING_WEIGHT
    rr_depth: int = RR_DEPTH
    light_weights: str = LIGHT_WEIGHTS
    integrator_props: tuple[IntegratorProp, ...] = ()
    channels: str | None = None

    def overridden(self, **changes: Any) -> MitsubaOptions:
        """A copy with ``changes`` (field name -> value); a value of None leaves that field as it is."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_json(self) -> dict[str, Any]:
        """The sidecar's settings, in this order: variant … light_weights (then integrator_props when set, and
        ``channel_set`` when the channels are not None or ``Y``)."""
        skip = ("integrator_props", "channels")
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        if self.integrator_props:
            out["integrator_props"] = dict(self.integrator_props)
        if self.channels not in (None, "Y"):
            out["channel_set"] = self.channels  # not "channels": a colour sidecar's list of channel names
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> MitsubaOptions:
        """The inverse of :meth:`to_json`."""
        props = tuple(sorted(data.get("integrator_props", {}).items()))
        given = data.get("channel_set")
        data = {k: v for k, v in data.items() if k not in ("channel_set", "channels")}
        return cls(**{**data, "integrator_props": props, "channels": given})


@dataclass(frozen=True)
class TargetSE:
    """``--target-se``: render until every patch region's mean luminance has at most this relative SE.

    Attributes
    ----------
    target
        Relative standard error to reach (dimensionless, e.g. 0.002).
    max_spp
        Bound on the total samples per pixel; reaching it first is an error.
    max_time_s
        Bound on the rendering time, s (None: none); checked between rounds.
    pilot_spp
        Samples per batch in the first round.
    """

    target: float
    max_spp: int = MAX_SPP
    max_time_s: float | None = None
    pilot_spp: int = PILOT_SPP

    def to_json(self) -> dict[str, Any]:
        """The sidecar's record of the request.

        The bounds only ever stop a render, and the pilot is the first entry
        of the sidecar's ``target_rounds_spp_per_batch``.
        """
        return {"target_se": self.target}


@dataclass(frozen=True)
class ReferenceOptions:
    """One reference render as asked for: :func:`exporters.mitsuba.render_reference`'s arguments as a record.

    Attributes
    ----------
    spp, seed
        Samples per pixel and base seed (None: the scene's render hints).
    batches
        Independent batches for the error bars.
    mitsuba
        How Mitsuba renders (:class:`MitsubaOptions`; ``--guided`` is its ``integrator``).
    target
        ``--target-se`` (:class:`TargetSE`), or None for a fixed ``spp``.
    comparison_response
        Also render the comparison patch's response (:func:`exporters.mitsuba.render_response`, its own
        path tracer): the result's ``response``.
    progress
        A progress bar on stderr.
    notice
        Hears one-line notices (None: the ``exporters.mitsuba`` logger).
    """

    spp: int | None = None
    seed: int | None = None
    batches: int = 16
    mitsuba: MitsubaOptions = field(default_factory=MitsubaOptions)
    target: TargetSE | None = None
    comparison_response: bool = False
    progress: bool = False
    notice: Callable[[str], None] | None = None

    def keywords(self) -> dict[str, Any]:
        """:func:`exporters.mitsuba.render_reference`'s keywords (all but ``comparison_response``)."""
        return {
            "spp": self.spp,
            "seed": self.seed,
            "batches": self.batches,
            "options": self.mitsuba,
            "target": self.target,
            "progress": self.progress,
            "notice": self.notice,
        }
