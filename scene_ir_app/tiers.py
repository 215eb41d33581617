"""The renderers as tiers: one named object each, with one entry point ``render(scene, options) -> RenderResult``.

=============  ==============================================  ====================================
name           what renders                                    options
=============  ==============================================  ====================================
``reference``  Mitsuba 3 path tracing, with error bars         :class:`ReferenceOptions`
``denoised``   the reference, box-filtered and denoised        :class:`ReferenceOptions`
``preview``    pyrender + the core light bake                  :class:`PreviewOptions`
``viewer``     the three.js viewer in headless Chromium        :class:`ViewerOptions`
=============  ==============================================  ====================================

``render --target-se``, ``--guided`` and ``--comparison-response`` are options of ``reference``: each is
still the unbiased reference with error bars and the same bundle (the response adds its files beside it,
:attr:`RenderResult.response`). ``--denoise`` is a tier of its own: a biased estimate without standard
errors, whose bundle has no ``.se.exr`` or ``.batches.exr`` (:attr:`Tier.error_bars`).

``render``, ``preview``, ``view --snapshot``, the bench and studies pick tiers from :data:`TIERS` by name
(:func:`tier`); an unknown name is one line listing the known ones. Renderers are imported only when a
tier renders. A stereo pair is rendered per eye by :meth:`Tier.render_views` (the viewer reads both eyes
from one page).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from exporters.mitsuba.options import ReferenceOptions
from exporters.preview import PreviewOptions
from scene_ir.errors import SceneError
from scene_ir.ir import EYES, Scene
from scene_ir.result import RenderResult
from scene_ir.views import views

__all__ = [
    "Tier",
    "ReferenceTier",
    "DenoisedTier",
    "PreviewTier",
    "ViewerTier",
    "ReferenceOptions",
    "PreviewOptions",
    "ViewerOptions",
    "TIERS",
    "tier",
]


@dataclass(frozen=True)
class ViewerOptions:
    """The viewer tier's options.

    Attributes
    ----------
    frames
        Frames to time in the page (the first compiles the shaders).
    cache_dir
        Where light bakes are kept by scene content hash (None: bake every time).
    reference
        A reference render shown beside the viewer's (for a stereo pair, eye -> render), or None.
    port
        Port on 127.0.0.1 of the page's server (0: a free one).
    channels
        ``Y``, ``XYZ`` or ``RGB`` (:func:`scene_ir_app.view.snapshot_channels`; None: ``Y`` for grey, ``XYZ`` for
        colour).
    """

    frames: int = 20
    cache_dir: str | Path | None = None
    reference: RenderResult | dict[str, RenderResult] | None = None
    port: int = 0
    channels: str | None = None


class Tier:
    """A named renderer: :meth:`render` is its one entry point.

    Attributes
    ----------
    name
        Its name in :data:`TIERS` (and in a study design's ``outputs.tiers``).
    stem
        Its bundle's file stem in a study's condition folder (``ref``, ``prev``, …).
    error_bars
        Whether its bundle has the ``.se.exr`` and ``.batches.exr`` files.
    options_type
        The type of its options (a frozen dataclass).
    """

    name: ClassVar[str]
    stem: ClassVar[str]
    error_bars: ClassVar[bool] = False
    options_type: ClassVar[type]

    def render(self, scene: Scene, options: Any = None) -> RenderResult:
        """Render ``scene`` (a single camera) with ``options`` (None: the tier's defaults)."""
        raise NotImplementedError

    def render_views(self, scene: Scene, options: Any = None) -> dict[str | None, RenderResult]:
        """Every view of ``scene``: ``{None: result}`` for a single camera, one result per eye of a stereo pair."""
        return {eye: self.render(view, options) for eye, view in views(scene)}

    def options(self, options: Any) -> Any:
        """``options``, or the defaults for None; another type is a programming error (TypeError)."""
        if options is None:
            return self.options_type()
        if not isinstance(options, self.options_type):
            raise TypeError(f"tier {self.name} takes {self.options_type.__name__}, not {type(options).__name__}")
        return options

    def __repr__(self) -> str:
        return f"<tier {self.name}>"


class ReferenceTier(Tier):
    """Mitsuba 3 path tracing (:func:`exporters.mitsuba.render_reference`), or with ``comparison_response``
    :func:`exporters.mitsuba.render_response` (its response on the result)."""

    name = "reference"
    stem = "ref"
    error_bars = True
    options_type = ReferenceOptions

    def render(self, scene: Scene, options: ReferenceOptions | None = None) -> RenderResult:
        o = self.options(options)
        if o.comparison_response:
            from exporters.mitsuba.response import render_response

            result, response = render_response(scene, **o.keywords())
            return dataclasses.replace(result, response=response)
        from exporters.mitsuba import render_reference

        return render_reference(scene, **o.keywords())


class DenoisedTier(Tier):
    """``render --denoise`` (:func:`exporters.mitsuba.render_denoised`): biased, no standard errors."""

    name = "denoised"
    stem = "denoised"
    options_type = ReferenceOptions

    def render(self, scene: Scene, options: ReferenceOptions | None = None) -> RenderResult:
        o = self.options(options)
        if o.target is not None or o.comparison_response:
            raise SceneError("denoised", "renders a fixed spp: no target SE and no comparison response")
        from exporters.mitsuba import render_denoised

        kw = o.keywords()
        del kw["target"]
        return render_denoised(scene, **kw)


class PreviewTier(Tier):
    """The pyrender preview (:func:`exporters.preview.render_preview`): deterministic, one image."""

    name = "preview"
    stem = "prev"
    options_type = PreviewOptions

    def render(self, scene: Scene, options: PreviewOptions | None = None) -> RenderResult:
        o = self.options(options)
        from exporters.preview import render_preview

        return render_preview(scene, notice=o.notice, cache_dir=o.cache_dir, channels=o.channels)


class ViewerTier(Tier):
    """The three.js viewer's frame at the scene's camera, read back in float from headless Chromium
    (:func:`scene_ir_app.view.snapshot_served`)."""

    name = "viewer"
    stem = "view"
    options_type = ViewerOptions

    def render(self, scene: Scene, options: ViewerOptions | None = None) -> RenderResult:
        if scene.camera.stereo is not None:
            raise SceneError("viewer", f"{scene.label} is a stereo pair: render_views gives each eye")
        return self.render_views(scene, options)[None]

    def render_views(self, scene: Scene, options: ViewerOptions | None = None) -> dict[str | None, RenderResult]:
        """One page load: the single camera's frame, or both eyes' of a stereo pair."""
        from scene_ir_app import view

        o = self.options(options)
        view.snapshot_channels(scene, o.channels)  # a channel set the page cannot give: before any bake
        b, alt, meta = view.bakes(scene, o.cache_dir)
        server = view.serve(view.site_files(scene, b, o.reference, alt), o.port)
        rep = view.snapshot_served(server, frames=o.frames)
        if rep["error"]:
            raise SceneError("viewer", rep["error"])
        if scene.camera.stereo is None:
            return {None: view.snapshot_result(scene, b, rep, meta, reflected_bake=alt, channels=o.channels)}
        meta = {**meta, "frames_timed_mode": rep["info"].get("mode")}
        return {e: view.snapshot_result(scene, b, rep, meta, e, alt, o.channels) for e in EYES}


#: Every tier by name.
TIERS: dict[str, Tier] = {t.name: t for t in (ReferenceTier(), DenoisedTier(), PreviewTier(), ViewerTier())}


def tier(name: str, where: str = "tier") -> Tier:
    """The tier called ``name``; an unknown name is a one-line :class:`SceneError` at ``where`` listing the known."""
    try:
        return TIERS[name]
    except (KeyError, TypeError):
        raise SceneError(where, f"unknown tier {name!r} (known: {', '.join(TIERS)})") from None
