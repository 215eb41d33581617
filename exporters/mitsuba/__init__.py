"""Mitsuba 3: IR -> scene dict / XML file, and the physically based reference render.

* :func:`to_mitsuba_dict` (:mod:`.scene`) is a pure function of the IR and a
  :class:`MitsubaOptions`: plain data, no renderer imported; :func:`load`
  turns it into a Mitsuba scene in the active variant.
* :func:`write_xml` (:mod:`.xmlfile`) writes the same scene as an XML file
  with each check grid as a small float32 EXR beside it.
* :class:`MitsubaSession` (:mod:`.session`) loads a scene once and renders it
  with explicit seeds; every render of this package and of the bench goes
  through it.
* :func:`render_reference` (:mod:`.reference`) renders linear luminance in
  independent batches and returns the image, a per-pixel standard error and
  per-region statistics; :func:`render_denoised` (:mod:`.denoise`) is the
  biased denoised tier; their results' ``meta`` is a :class:`ReferenceMeta` or :class:`DenoisedMeta`
  (:mod:`.meta`), the sidecar's fields. :func:`render_response` (:mod:`.response`) is the reference
  split by reflections off the comparison patch (``render --comparison-response``).
* :func:`choose_variant` (:mod:`.variant`) activates a variant for the whole
  process: the application calls it once. Library functions render in the
  variant their options name and put the previous one back.
"""

from __future__ import annotations

from .denoise import (
    FILTER_MATCH_SIGMA_PX,
    GUIDE_SPP,
    denoise_luminance,
    denoised_image,
    render_denoised,
    render_guides,
)
from .limits import FLOAT32_CONE_PRECISION, RAY_OFFSET_PER_UNIT, TINY_LIGHT_NOTICE, ray_offset
from .meta import DenoisedMeta, ReferenceMeta
from .options import (
    ENV_SAMPLING_WEIGHT,
    LIGHT_WEIGHTS,
    MAX_SPP,
    PILOT_SPP,
    RR_DEPTH,
    MitsubaOptions,
    TargetSE,
)
from .reference import SEED_SCHEME, render_reference
from .response import Response, render_response
from .scene import NEAR_CLIP, lamp_power, load, to_live, to_mitsuba_dict
from .scene import _shape_entry as _shape_entry  # private, for tests
from .session import MitsubaSession
from .variant import (
    MIN_LLVM,
    VARIANTS,
    choose_variant,
    cuda_usable,
    import_mitsuba,
    llvm_library,
    resolve_variant,
    variant_scope,
)
from .xmlfile import write, write_xml

__all__ = [
    "VARIANTS",
    "MIN_LLVM",
    "choose_variant",
    "resolve_variant",
    "variant_scope",
    "llvm_library",
    "cuda_usable",
    "import_mitsuba",
    "MitsubaOptions",
    "TargetSE",
    "MitsubaSession",
    "to_mitsuba_dict",
    "to_live",
    "write_xml",
    "write",
    "load",
    "render_reference",
    "render_response",
    "Response",
    "ReferenceMeta",
    "DenoisedMeta",
    "render_denoised",
    "denoised_image",
    "render_guides",
    "denoise_luminance",
    "ray_offset",
    "lamp_power",
    "ENV_SAMPLING_WEIGHT",
    "RR_DEPTH",
    "LIGHT_WEIGHTS",
    "PILOT_SPP",
    "MAX_SPP",
    "NEAR_CLIP",
    "GUIDE_SPP",
    "FILTER_MATCH_SIGMA_PX",
    "SEED_SCHEME",
    "RAY_OFFSET_PER_UNIT",
    "FLOAT32_CONE_PRECISION",
    "TINY_LIGHT_NOTICE",
]

_import_mitsuba = import_mitsuba  # the old private name (tests use it)
