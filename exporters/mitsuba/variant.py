"""Which Mitsuba variant renders: finding one (pure), activating one for the process (the application), and
using one for the length of a render (the library).

* :func:`resolve_variant` answers what a request (``auto`` or a name) means on this machine and changes nothing.
* :func:`choose_variant` is the one call that changes process-wide state (``DRJIT_LIBLLVM_PATH``, the active
  variant). The application calls it once (``scene-ir render``, each bench child); library code never does.
* :func:`variant_scope` is what library code uses: the requested variant for the length of a ``with`` block,
  then the one that was active before (Mitsuba cannot go back to *no* variant: when none was active, the
  requested one stays).
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from scene_ir.errors import SceneError

from .spectra import KINDS, variant_kind

__all__ = [
    "VARIANTS",
    "MIN_LLVM",
    "import_mitsuba",
    "llvm_library",
    "cuda_usable",
    "resolve_variant",
    "choose_variant",
    "variant_scope",
]

#: Variants this exporter supports (grey scenes: rgb and mono give the same luminance; RGB scenes need rgb or
#: spectral; spectra need spectral: :mod:`.spectra`).
VARIANTS = (
    "scalar_rgb",
    "llvm_ad_rgb",
    "llvm_ad_mono",
    "cuda_ad_rgb",
    "cuda_ad_mono",
    "scalar_spectral",
    "llvm_ad_spectral",
    "cuda_ad_spectral",
)
#: What a scene with each kind of values renders in when there is no libLLVM.
_SCALAR = {"mono": "scalar_rgb", "rgb": "scalar_rgb", "spectral": "scalar_spectral"}
#: Oldest libLLVM major version Dr.Jit's llvm backend renders with (older ones abort the process).
MIN_LLVM = 16
_LLVM_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib", "/usr/local/lib", "/usr/lib64")


def import_mitsuba() -> tuple[Any, Any]:
    """``(mitsuba, drjit)``, or a one-line :class:`SceneError` saying what to install."""
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SceneError("mitsuba", f"not installed ({exc}); run: pip install mitsuba") from None
    return mi, dr


def llvm_library() -> str | None:
    """Path of a libLLVM ≥ 16 that Dr.Jit's llvm backend can use, or None.

    ``DRJIT_LIBLLVM_PATH`` wins when it is set. Older libLLVM (Debian 12's
    14/15) make llvm renders abort the process (``Cannot select ... fminimum``),
    so they are not offered.
    """
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env:
        return env if os.path.exists(env) else None
    best: tuple[int, str] | None = None
    for d in _LLVM_DIRS:
        for path in glob.glob(os.path.join(d, "libLLVM*.so*")):
            m = re.search(r"libLLVM(?:-|\.so\.)(\d+)", os.path.basename(path))
            if m and int(m.group(1)) >= MIN_LLVM and (best is None or int(m.group(1)) > best[0]):
                best = (int(m.group(1)), path)
    return best[1] if best else None


def cuda_usable() -> bool:
    """True when Dr.Jit finds a CUDA device and this Mitsuba build has the cuda_ad_mono variant."""
    mi, dr = import_mitsuba()
    try:
        return "cuda_ad_mono" in mi.variants() and bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # an old or broken driver: no GPU
        return False


def resolve_variant(
    requested: str | None = "auto", notice: Callable[[str], None] | None = None, kind: str = "mono"
) -> str:
    """The variant a request means here, checked, without activating it.

    ``kind`` is what the scene needs (:func:`exporters.mitsuba.spectra.needed_kind`: ``mono`` for a grey
    scene, ``rgb``, ``spectral``). ``auto`` takes ``cuda_ad_<kind>`` when a CUDA device is usable
    (:func:`cuda_usable`), else ``llvm_ad_<kind>`` when a libLLVM ≥ 16 is present (for grey scenes 2.9–3.6×
    faster than the published scalar configuration at equal error on 2 cores,
    same expected image; see docs/bench), else ``scalar_rgb`` (``scalar_spectral``) with a one-line
    ``notice``. ``None`` means the active variant (``auto`` when none is). A variant that cannot hold the
    scene (mono for RGB, rgb for spectra) is a one-line error.
    Asking for an llvm variant without the library is an error, not a crash.
    """
    mi, _ = import_mitsuba()
    if requested is None:
        requested = mi.variant() or "auto"
    if requested != "auto" and requested not in VARIANTS:
        raise SceneError("variant", f"unknown variant {requested!r}; choose auto or one of {', '.join(VARIANTS)}")
    if requested != "auto" and KINDS.index(variant_kind(requested)) < KINDS.index(kind):
        raise SceneError(
            "variant",
            f"{requested} cannot hold this scene: it needs a {kind} variant (use auto, or e.g. llvm_ad_{kind})",
        )
    lib = llvm_library()
    if requested == "auto" and cuda_usable():
        requested = f"cuda_ad_{kind}"  # a usable CUDA device: the GPU variant of the kind the scene needs
    if requested == "auto":
        # llvm_ad_mono for a grey IR: mono gives the rgb variant's luminance
        # bit for bit, and measured fastest of the unbiased configurations (docs/bench).
        requested = f"llvm_ad_{kind}" if lib else _SCALAR[kind]
        if not lib and notice:
            notice(f"notice: no libLLVM >= 16 found; rendering with {requested} (slower). apt-get install libllvm19")
    if requested.startswith("llvm") and not lib:
        raise SceneError("variant", f"{requested} needs libLLVM >= {MIN_LLVM} (apt-get install libllvm19)")
    if requested not in mi.variants():
        raise SceneError("variant", f"{requested} is not in this Mitsuba build ({', '.join(mi.variants())})")
    return requested


def _set_variant(mi: Any, variant: str) -> None:
    try:
        mi.set_variant(variant)
    except Exception as exc:  # e.g. cuda without a GPU
        raise SceneError("variant", f"{variant} cannot be used here: {exc}") from None


def choose_variant(requested: str = "auto", notice: Callable[[str], None] | None = None, kind: str = "mono") -> str:
    """Pick (:func:`resolve_variant`, for a scene that needs ``kind``) and activate a Mitsuba variant for the whole
    process; returns its name.

    For applications, once per process: for an llvm variant it also sets
    ``DRJIT_LIBLLVM_PATH`` (when unset) to the library :func:`llvm_library` found.
    """
    variant = resolve_variant(requested, notice, kind)
    if variant.startswith("llvm"):
        lib = llvm_library()
        if lib:
            os.environ.setdefault("DRJIT_LIBLLVM_PATH", lib)
    mi, _ = import_mitsuba()
    _set_variant(mi, variant)
    return variant


@contextmanager
def variant_scope(variant: str) -> Iterator[Any]:
    """``with variant_scope(v) as mi:`` renders in ``v``; on leaving, the variant active before is back.

    ``v`` is a resolved name (:func:`resolve_variant`). When it is already
    active nothing changes; when no variant was active, ``v`` stays active
    (Mitsuba has no way back to none).
    """
    mi, _ = import_mitsuba()
    before = mi.variant()
    if before != variant:
        _set_variant(mi, variant)
    try:
        yield mi
    finally:
        if before is not None and before != variant:
            mi.set_variant(before)
