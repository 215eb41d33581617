"""The base of every IR class: frozen validated models, one-line errors, caches, small vector helpers.

Split out of :mod:`scene_ir.ir` (which re-exports everything here that is
public), so that the lights (:mod:`scene_ir.lights`) and the camera
(:mod:`scene_ir.camera`) can live in modules of their own. The conventions
of the IR (scene units, linear values, degrees) are in :mod:`scene_ir.ir`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Annotated, Any, ClassVar, Literal, Self, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from pydantic_core import PydanticCustomError

from .errors import SceneError

__all__ = [
    "COLOUR_VERSION",
    "FORMAT_NAME",
    "FORMAT_VERSIONS",
    "FORMAT_VERSION",
    "ROLES",
    "IRModel",
    "Name",
    "Role",
    "Vec3",
    "cached",
    "format_validation_error",
    "moved_point",
    "not_supported",
    "replace",
    "scaled",
    "validation_lines",
]

FORMAT_NAME = "scene-ir"
FORMAT_VERSION = 1
#: The version of a scene file with any colour (RGB or spectral) value; grey scenes stay version 1.
COLOUR_VERSION = 2
FORMAT_VERSIONS = (FORMAT_VERSION, COLOUR_VERSION)

#: Roles an object may carry; regions in reports are grouped by them.
ROLES = ("wall", "standard_patch", "comparison_patch", "sphere", "light")
Role = Literal["wall", "standard_patch", "comparison_patch", "sphere", "light"]

Vec3 = tuple[float, float, float]
Name = Annotated[str, Field(min_length=1, max_length=128, pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$")]

#: The ``type`` tags of every IR class (pydantic puts the discriminated union's tag in error locations);
#: each IR class with a ``type`` field adds its own when it is defined (:meth:`IRModel.__pydantic_init_subclass__`).
_TYPE_TAGS: set[str] = set()


def format_validation_error(exc: ValidationError, data: Any) -> str:
    """Every error of a pydantic ``ValidationError``, one line each (joined by newlines).

    ``data`` is the input that was validated; it is walked along each error's
    location to name the objects on the way, so a line reads
    ``shapes[2] rectangle 'floor': center[0]: Input should be a valid number
    (got 'x')``. An IR validator that found several problems in one object
    (one per line of its message, see :meth:`IRModel._problems`) gives one
    line per problem, each with the object's path. :class:`SceneError` given
    this text lists the same lines.
    """
    return "\n".join(validation_lines(exc, data))


def validation_lines(exc: ValidationError, data: Any) -> list[str]:
    """The lines of :func:`format_validation_error`: one per problem, in pydantic's order (the file's)."""
    lines: list[str] = []
    for err in exc.errors(include_url=False):
        where = _located(err["loc"], data)
        for msg in str(err["msg"]).split("\n"):
            if err["type"] not in (
                "missing",
                "scene_value",
                "union_tag_invalid",
                "model_type",
                "model_attributes_type",
            ):
                text = repr(err.get("input"))
                msg += f" (got {text[:57] + '...' if len(text) > 60 else text})"
            lines.append(": ".join(where + [msg]))
    return lines


def _located(loc: tuple[int | str, ...], data: Any) -> list[str]:
    """An error location as the parts of its message, naming the named objects on the way."""
    parts: list[str] = []
    node = data
    path = ""
    for part in loc:
        if isinstance(part, str) and part in _TYPE_TAGS and isinstance(node, dict) and part not in node:
            continue  # discriminated-union tag that pydantic inserts in the location
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, (list, tuple)) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        else:
            node = None
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
        if isinstance(node, dict) and isinstance(node.get("name"), str):
            parts.append(f"{path} {node.get('type', 'object')} '{node['name']}'")
            path = ""
    if path:
        parts.append(path)
    return parts


def not_supported(obj: object, tier: str | None = None, kind: object = None) -> SceneError:
    """The error a tier raises for a kind it does not handle (never guess: a new kind must be added).

    Returns (does not raise) one line naming the object, its kind and the tier:
    ``SceneError(<obj's label>, "<kind> is not supported by <tier>")``. ``kind`` is the part of ``obj``
    that is not supported (e.g. its material; default ``obj`` itself), named by its class; without a
    tier the message ends "is not supported here".
    """
    what = type(obj if kind is None else kind).__name__
    where = f"by {tier}" if tier else "here"
    return SceneError(getattr(obj, "label", type(obj).__name__), f"{what} is not supported {where}")


def moved_point(p: tuple[float, ...], offset: Any, scale: float) -> Vec3:
    """The point ``p`` under p → (p − offset)·scale, as a tuple of floats (float64 arithmetic)."""
    return tuple(float(x) for x in (np.asarray(p, dtype=np.float64) - np.asarray(offset, dtype=np.float64)) * scale)  # type: ignore[return-value]


def scaled(v: tuple[float, ...], scale: float) -> Vec3:
    """The vector ``v`` (a length-carrying direction, e.g. a half-edge) times ``scale``."""
    return tuple(float(x) * scale for x in v)  # type: ignore[return-value]


# --------------------------------------------------------------------------- caches on frozen models

_CACHE_PREFIX = "_cached_"
T = TypeVar("T")


class _Cached:
    """A cached value in an IR object's ``__dict__``. It compares by identity, so it never decides ``==``."""

    __slots__ = ("value",)

    def __init__(self, value: Any) -> None:
        self.value = value


def cached(fn: Callable[[Any], T]) -> property:
    """A read-only property computed once per IR object (like ``functools.cached_property``, made safe for pydantic).

    The value is stored in the instance ``__dict__`` under ``_cached_<name>``,
    boxed in an object that compares by identity. pydantic's ``==`` first
    compares the two objects' whole ``__dict__``: a bare numpy array there
    would make it raise, a box only makes that fast check fail, and pydantic
    then compares the fields alone. ``model_dump``, JSON, hashing and ``dict(obj)`` (which skips
    names starting with ``_``) never see it; :meth:`IRModel.model_copy` drops
    the boxes of a copy whose fields change. Cached arrays should be made
    read-only, since every caller shares them.
    """
    key = _CACHE_PREFIX + fn.__name__

    def get(self: Any) -> T:
        box = self.__dict__.get(key)
        if box is None:
            box = _Cached(fn(self))
            self.__dict__[key] = box  # frozen models: written once, before anyone reads it
        return box.value

    get.__name__, get.__doc__ = fn.__name__, fn.__doc__
    return property(get)


# --------------------------------------------------------------------------- the model base


class IRModel(BaseModel):
    """Base of every IR value: frozen, no unknown keys, one-line errors."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=False)
    _kind: ClassVar[str] = "object"

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        tag = cls.model_fields.get("type")
        if tag is not None and isinstance(tag.default, str):
            _TYPE_TAGS.add(tag.default)

    #: True for objects a ray can hit (shapes, sphere lights); their geometry is in :mod:`scene_ir.surfaces`.
    has_surface: ClassVar[bool] = False

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            name = data.get("name")
            label = f"{self._kind} '{name}'" if isinstance(name, str) else self._kind
            raise SceneError(label, format_validation_error(exc, data)) from None

    # Tell pydantic this __init__ only converts errors: nested objects are
    # then validated by pydantic-core directly (strict mode and error
    # locations preserved) instead of through this method.
    __init__.__pydantic_base_init__ = True  # type: ignore[attr-defined]

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """pydantic's ``model_copy``; a copy with changed fields forgets the values :func:`cached` kept."""
        copied = super().model_copy(update=update, deep=deep)
        if update:
            for key in [k for k in copied.__dict__ if k.startswith(_CACHE_PREFIX)]:
                del copied.__dict__[key]
        return copied

    @property
    def label(self) -> str:
        """How messages refer to this object, e.g. ``rectangle 'floor'``."""
        name = getattr(self, "name", None)
        return f"{self._kind} '{name}'" if name else self._kind

    @staticmethod
    def _fail(*what: str) -> PydanticCustomError:
        # Raised inside validators: pydantic adds the location, and
        # format_validation_error names the object it belongs to. Several
        # problems of one object are one error, one problem per line.
        return PydanticCustomError("scene_value", "{what}", {"what": "\n".join(what)})

    @classmethod
    def _problems(cls, problems: list[str]) -> None:
        """Raise every problem a validator collected (one error, a line each); nothing if there is none."""
        if problems:
            raise cls._fail(*problems)

    @staticmethod
    def _not_finite(field: str, value: Any) -> list[str]:
        """The problems of a float or a tuple of floats that is not finite: ``<field>[i] is not finite (x)``."""
        values = value if isinstance(value, tuple) else (value,)
        return [
            f"{field}{f'[{i}]' if isinstance(value, tuple) else ''} is not finite ({x})"
            for i, x in enumerate(values)
            if not math.isfinite(x)
        ]

    def _finite(self, field: str, value: Any) -> None:
        self._problems(self._not_finite(field, value))


class _Named(IRModel):
    name: Name
    role: Role | None = Field(None, description="what the object is in the experiment; used to group regions")


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: Vec3) -> float:
    return math.sqrt(_dot(a, a))


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def replace(obj: IRModel, **changes: Any) -> IRModel:
    """A copy of ``obj`` with ``changes`` applied, validated again."""
    data = {name: getattr(obj, name) for name in type(obj).model_fields}
    data.update(changes)
    return type(obj)(**data)
