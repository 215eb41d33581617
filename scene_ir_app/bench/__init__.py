"""Speed against error: Mitsuba configurations, the preview and the browser viewer, measured side by side.

Every configuration renders the same scene at a ladder of sample counts, each
rung as ``BATCHES`` independent renders (their spread gives the standard
errors). Errors are measured against the converged image of the *published*
configuration (100× upsampled 8-bit check textures with bilinear filtering,
independent sampler, Gaussian reconstruction filter, unlimited depth), which
is rendered once at high spp and cached; its own noise is estimated from its
batches and subtracted from every MSE.

Each configuration runs in a child process, so that its peak memory (max RSS)
and its first-render (JIT) time are its own.

* :mod:`.configs` — the configuration types (one per tier, each with ``run``) and :data:`CONFIGS`;
* :mod:`.run` — the reference, the child processes and the rows (:func:`run_bench`);
* :mod:`.report` — the CSV, JSON, markdown and plot.
"""

from __future__ import annotations

from .configs import (
    BATCHES,
    CONFIGS,
    PUBLISHED,
    Config,
    DenoisedConfig,
    MitsubaConfig,
    PreviewConfig,
    ViewerConfig,
    published_dict,
)
from .report import markdown
from .run import run_bench

__all__ = [
    "Config",
    "MitsubaConfig",
    "DenoisedConfig",
    "PreviewConfig",
    "ViewerConfig",
    "CONFIGS",
    "PUBLISHED",
    "run_bench",
    "published_dict",
    "markdown",
    "BATCHES",
]
