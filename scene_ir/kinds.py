"""One registry per (tier, kind): how every tier dispatches on the IR's shape, material and light kinds.

A tier (the Mitsuba reference, the bake, the preview, glTF, USD, ...) declares one dispatcher per job with
:func:`dispatch` and registers one function per IR class, in the style of Kubric's backends::

    mitsuba_shape = dispatch("the Mitsuba reference")

    @mitsuba_shape.register
    def _(obj: Rectangle, texture: str | None) -> dict: ...

Calling ``mitsuba_shape(obj, ...)`` runs the function registered for ``type(obj)``; a kind nobody registered
is refused in one line by :func:`scene_ir.irbase.not_supported`, naming the object, its kind and the tier,
never guessed. Materials are dispatched with ``dispatch(tier, owner=1)``: the material comes first and the
shape that carries it second, so the refusal names the shape (``rectangle 'floor': Plastic is not supported
by the preview``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from .irbase import not_supported

__all__ = ["dispatch"]


def dispatch(tier: str, *, owner: int | None = None) -> Callable[..., Any]:
    """A ``functools.singledispatch`` function for one tier whose default refuses the kind.

    Parameters
    ----------
    tier
        The tier's name as messages show it ("the preview", "glTF").
    owner
        Index of the positional argument that owns the dispatched value (its label goes into the
        refusal), e.g. 1 when a material is dispatched with its shape as the second argument.
    """

    def refuse(obj: Any, *args: Any, **kwargs: Any) -> Any:
        if owner is not None and len(args) >= owner:
            raise not_supported(args[owner - 1], tier, kind=obj)
        raise not_supported(obj, tier)

    fn = functools.singledispatch(refuse)
    fn.tier = tier  # type: ignore[attr-defined]
    return fn
