"""One loaded Mitsuba scene: the single place that calls ``mi.render``.

The reference (fixed spp and ``--target-se``), the denoised tier, the albedo
and normal guides and the bench all render through :class:`MitsubaSession`::

    with MitsubaSession.of_scene(scene, options, spp=4) as s:
        jit_s = s.warm_up()                       # optional: the first render compiles the kernels
        b = s.batches(seed, spp_per_batch=4, count=16)   # seeds: scene_ir.stats.batch_seed

The session renders in its options' variant and thread count and puts back
the ones that were active when it ends (:func:`exporters.mitsuba.variant_scope`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.stats import Batches, render_batches

from .channels import channel_plan
from .options import MitsubaOptions
from .scene import integrator_for, load, to_mitsuba_dict
from .variant import import_mitsuba, resolve_variant, variant_scope

__all__ = ["MitsubaSession"]


class MitsubaSession:
    """A Mitsuba scene loaded once, rendered many times with explicit seeds.

    Parameters
    ----------
    scene_dict
        Plain scene dict (:func:`exporters.mitsuba.to_mitsuba_dict`, possibly
        changed by the caller, e.g. the bench's published textures).
    options
        Its :class:`MitsubaOptions`; only ``variant`` and ``threads`` act here
        (the rest is in the dict). ``options`` after entering is the resolved copy
        (variant name, thread count) that a sidecar records.
    notice
        Hears the one-line notice of an ``auto`` variant falling back to scalar_rgb.
    """

    def __init__(
        self,
        scene_dict: dict[str, Any],
        options: MitsubaOptions | None = None,
        notice: Callable[[str], None] | None = None,
    ) -> None:
        self._dict = scene_dict
        opts = options or MitsubaOptions()
        self.options = opts.overridden(
            variant=resolve_variant(opts.variant, notice), threads=opts.threads or os.cpu_count() or 1
        )
        self._stack: ExitStack | None = None
        self._scene: Any = None
        self._mi: Any = None
        #: Seconds ``load`` took (dict to live objects, ``mitsuba.load_dict``).
        self.load_s = 0.0

    @classmethod
    def of_scene(
        cls,
        scene: Scene,
        options: MitsubaOptions | None = None,
        *,
        spp: int | None = None,
        notice: Callable[[str], None] | None = None,
    ) -> MitsubaSession:
        """A session of ``scene``'s dict (:func:`exporters.mitsuba.to_mitsuba_dict` with ``options`` and ``spp``).

        ``options.max_depth`` None becomes the scene's hint in the resolved options, ``path`` becomes
        ``stimuluspath`` for a scene with reflected lighting (:func:`exporters.mitsuba.scene.integrator_for`), and
        the variant and channels are resolved for what the scene needs (:func:`exporters.mitsuba.channels.channel_plan`)
        before the dict is made for that variant's kind.
        """
        opts = integrator_for(scene, options or MitsubaOptions())
        if opts.max_depth is None:
            opts = opts.overridden(max_depth=scene.render.max_depth)
        need = channel_plan(scene, "auto", opts.channels)
        opts = opts.overridden(variant=resolve_variant(opts.variant, notice, need.kind), channels=need.channels)
        return cls(to_mitsuba_dict(scene, opts, spp=spp), opts, notice)

    def __enter__(self) -> MitsubaSession:
        stack = ExitStack()
        try:
            self._mi = stack.enter_context(variant_scope(str(self.options.variant)))
            _, dr = import_mitsuba()
            before = dr.thread_count()
            dr.set_thread_count(int(self.options.threads or 1))
            stack.callback(dr.set_thread_count, before)
            t0 = time.perf_counter()
            self._scene = load(self._dict)
            self.load_s = time.perf_counter() - t0
        except BaseException:
            stack.close()
            raise
        self._stack = stack
        return self

    def __exit__(self, *exc: object) -> None:
        self._scene = None
        if self._stack is not None:
            self._stack.close()
            self._stack = None

    def _loaded(self) -> Any:
        if self._scene is None:
            raise SceneError("mitsuba", "the session is not open: use it in a with block")
        return self._scene

    @property
    def mitsuba_scene(self) -> Any:
        """The loaded ``mi.Scene`` (inside the with block), e.g. to train a path guide on it."""
        return self._loaded()

    @property
    def versions(self) -> dict[str, str]:
        """``mitsuba_version`` and ``drjit_version``."""
        mi, dr = import_mitsuba()
        return {"mitsuba_version": mi.__version__, "drjit_version": dr.__version__}

    def render_image(self, seed: int, spp: int) -> np.ndarray:
        """Every film channel of one render, (H, W, C) float32 (evaluated)."""
        return np.asarray(self._mi.render(self._loaded(), seed=seed, spp=spp), dtype=np.float32)

    def render(self, seed: int, spp: int) -> np.ndarray:
        """Linear luminance of one render with ``spp`` samples per pixel and sampler seed ``seed``, (H, W) float32."""
        return self.render_image(seed, spp)[..., 0]

    def warm_up(self, spp: int = 1) -> float:
        """Render once and throw the image away; returns its time, s (kernel compile or cache load, and ``spp``)."""
        t0 = time.perf_counter()
        self.render_image(0, spp)
        return time.perf_counter() - t0

    def sample_count(self) -> int:
        """Samples per pixel the sensor's sampler took in the last render (stratified samplers round ``spp``)."""
        return int(self._loaded().sensors()[0].sampler().sample_count())

    def batches(
        self,
        seed: int,
        spp_per_batch: int,
        count: int,
        *,
        first: int = 0,
        on_batch: Callable[[Batches], None] | None = None,
        render: Callable[[int, int], np.ndarray] | None = None,
    ) -> Batches:
        """Batches ``first`` … ``first + count − 1`` of base seed ``seed`` (:func:`scene_ir.stats.render_batches`).

        ``render`` replaces :meth:`render` for each batch (e.g. render, then denoise).
        """
        return render_batches(render or self.render, seed, spp_per_batch, count, first=first, on_batch=on_batch)
