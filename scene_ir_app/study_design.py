"""A study's design: the TOML file as a pydantic model, and the conditions of its full factorial.

The model mirrors the file, so every error names the key as written there
(``factors.spheres[0]``, ``outputs.reference.spp``): ``[study]`` (name,
builder), ``[factors]`` (a list of levels per builder keyword argument),
``[fixed]`` (keyword arguments shared by every condition) and ``[outputs]``
(tiers, reference, preview, exports). ``outputs.tiers`` names the tiers to
render (:data:`scene_ir_app.tiers.TIERS`, e.g. ``["reference", "preview"]``);
without it, the reference when ``outputs.reference`` is given and the preview
when ``outputs.preview`` is true. The types of the factor levels and fixed
values are those of the builder's defaults (ints are accepted for floats);
:func:`parse_design` checks them with a model derived from the builder's
signature. Unknown keys are errors everywhere.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import itertools
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal, Self, get_args

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidatorFunctionWrapHandler,
    WrapValidator,
    create_model,
    field_validator,
    model_validator,
    with_config,
)
from pydantic_core import PydanticCustomError
from typing_extensions import TypedDict  # pydantic needs this one, not typing's, before Python 3.12

from scene_ir.errors import SceneError, read_text
from scene_ir.ir import format_validation_error
from scene_ir.scenefile import canonical_hash
from scene_ir_app.tiers import TIERS

__all__ = [
    "BUILDERS",
    "EXPORTS",
    "Design",
    "Outputs",
    "Reference",
    "StudyTable",
    "builder_function",
    "condition_id",
    "conditions",
    "load_design",
    "parse_design",
]

#: Builders a design may name: name -> "module:function". Their keyword arguments are the factors.
BUILDERS = {
    "snyder2005": "scene_ir.snyder2005:snyder2005",
    "doerschner2004": "scene_ir.doerschner2004:doerschner2004",
    "boyaci2004": "scene_ir.boyaci2004:boyaci2004",
}
#: Scene formats a design may export.
EXPORTS = ("glb", "gltf", "usda", "usdc", "usdz", "xml")

_CONFIG = ConfigDict(frozen=True, extra="forbid", strict=True)
_Positive = Annotated[int, Field(gt=0)]
_PositiveFloat = Annotated[float, Field(gt=0)]  # ints are accepted (as floats); NaN is not positive


def _fail(what: str) -> PydanticCustomError:
    # pydantic adds the location; format_validation_error prints the message as it is
    return PydanticCustomError("scene_value", "{what}", {"what": what})


def _distinct(levels: list[Any]) -> list[Any]:
    """The levels of one factor, each listed once."""
    if len(set(map(repr, levels))) != len(levels):
        raise _fail("the same level is listed twice")
    return levels


def _levels(kind: Any) -> Any:
    """The type of one factor's levels: a non-empty list of distinct ``kind`` values."""
    return Annotated[list[kind], Field(min_length=1), AfterValidator(_distinct)]


def _as_written(value: Any, handler: ValidatorFunctionWrapHandler) -> dict[str, Any]:
    """A table validated as a TypedDict, its keys in the order of the file (pydantic's is the declaration's)."""
    checked = handler(value)
    return {k: checked[k] for k in value}


class _Table(BaseModel):
    model_config = _CONFIG


class StudyTable(_Table):
    """``[study]``: the study's name and the builder whose keyword arguments are the factors."""

    name: Annotated[str, Field(min_length=1)]
    builder: Literal[tuple(BUILDERS)]  # type: ignore[valid-type]


class Reference(_Table):
    """``outputs.reference``: a fixed ``spp``, or a ``target_se`` with its caps (see ``scene-ir render``).

    ``comparison_response``: also write the comparison patch's response (``render --comparison-response``),
    from which ``scene-ir comparison`` makes the stimulus at any comparison albedo.
    """

    spp: _Positive | None = None
    target_se: _PositiveFloat | None = None
    batches: _Positive = 16
    max_spp: _Positive | None = None
    max_time_s: _PositiveFloat | None = None
    comparison_response: bool = False

    @model_validator(mode="after")
    def _spp_or_target(self) -> Self:
        if self.spp is None and self.target_se is None:
            raise _fail("must be a table with spp or target_se, e.g. { spp = 1024 }")
        return self


def _known_tier(name: str) -> str:
    """A tier name of :data:`scene_ir_app.tiers.TIERS`."""
    if name not in TIERS:
        raise _fail(f"unknown tier {name!r} (known: {', '.join(TIERS)})")
    return name


class Outputs(_Table):
    """``[outputs]``: the tiers to render, the reference's request (None: none), the preview, the scene exports.

    ``tiers`` (None: the reference when ``reference`` is given, then the preview when ``preview`` is true)
    names the tiers; ``reference`` is the request of the ``reference`` and ``denoised`` tiers.
    """

    tiers: tuple[Annotated[str, AfterValidator(_known_tier)], ...] | None = Field(default=None, strict=False)
    reference: Reference | None = None
    preview: bool = False
    exports: Annotated[tuple[Literal[EXPORTS], ...], Field(strict=False)] = ()  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _tiers_fit(self) -> Self:
        if self.tiers is None:
            return self
        if "preview" in self.model_fields_set:
            raise _fail("preview: give tiers or preview, not both (list 'preview' in tiers)")
        if len(set(self.tiers)) != len(self.tiers):
            raise _fail("tiers: the same tier is listed twice")
        needs = [t for t in self.tiers if t in ("reference", "denoised")]
        if needs and self.reference is None:
            raise _fail(f"reference: missing: the {needs[0]} tier needs a table with spp or target_se")
        ref = self.reference
        if "denoised" in self.tiers and ref is not None and (ref.target_se is not None or ref.comparison_response):
            raise _fail("reference: the denoised tier renders a fixed spp: no target_se or comparison_response")
        return self

    @property
    def tier_names(self) -> tuple[str, ...]:
        """The tiers to render, by name, in order."""
        if self.tiers is not None:
            return self.tiers
        return (("reference",) if self.reference is not None else ()) + (("preview",) if self.preview else ())


class Design(_Table):
    """A study design, validated: build one with :func:`parse_design` or :func:`load_design`.

    ``factors``: name -> levels (full factorial, in file order); ``fixed``:
    name -> value. Validated directly, the levels and values are checked
    against no builder; :func:`parse_design` types them by the builder's
    defaults.
    """

    study: StudyTable
    factors: dict[str, _levels(Any)]  # type: ignore[valid-type]
    fixed: dict[str, Any] = Field(default_factory=dict)
    outputs: Outputs = Field(default_factory=lambda: Outputs(reference=Reference(spp=256)))

    @field_validator("factors")
    @classmethod
    def _some_factor(cls, factors: dict[str, list[Any]]) -> dict[str, list[Any]]:
        if not factors:
            raise _fail("missing: a design needs at least one factor")
        return factors

    @model_validator(mode="after")
    def _fixed_or_factor(self) -> Self:
        both = [name for name in self.fixed if name in self.factors]
        if both:
            raise _fail(f"fixed.{both[0]}: is also a factor")
        return self

    @property
    def name(self) -> str:
        """The study's name."""
        return self.study.name

    @property
    def builder(self) -> str:
        """The builder's name (a key of :data:`BUILDERS`)."""
        return self.study.builder

    def record(self) -> dict[str, Any]:
        """The design as ``manifest.json`` records it.

        Returns
        -------
        dict
            ``name``, ``builder``, ``factors``, ``fixed``, ``tiers`` (only
            when the design names them), ``reference`` (the keys given, or
            None), ``preview`` and ``exports`` (a list).
        """
        ref = self.outputs.reference
        tiers = {} if self.outputs.tiers is None else {"tiers": list(self.outputs.tiers)}
        return {
            "name": self.name,
            "builder": self.builder,
            "factors": self.factors,
            "fixed": self.fixed,
            **tiers,
            "reference": None if ref is None else ref.model_dump(exclude_unset=True),
            "preview": self.outputs.preview,
            "exports": list(self.outputs.exports),
        }


def builder_function(name: str) -> Callable[..., Any]:
    """The builder a design names.

    Parameters
    ----------
    name : str
        A key of :data:`BUILDERS`.

    Returns
    -------
    callable
        The function, imported from its module.
    """
    module, func = BUILDERS[name].split(":")
    return getattr(importlib.import_module(module), func)


def _value_type(default: Any) -> Any:
    """The type a level or fixed value must have: the builder default's (ints are accepted for floats)."""
    if isinstance(default, bool):
        return bool
    if isinstance(default, int):
        return int
    if isinstance(default, float):
        return Annotated[float, Field(allow_inf_nan=False)]
    return Any


def _unknown(what: str) -> Any:
    """The type of a key a table does not know: every value fails, with ``what`` as the message."""

    def fail(value: Any) -> Any:
        raise _fail(what)

    return Annotated[Any, AfterValidator(fail)]


@functools.cache
def _typed_design(builder: str) -> type[Design]:
    """:class:`Design` with ``factors`` and ``fixed`` typed by ``builder``'s keyword arguments."""
    types = {n: _value_type(p.default) for n, p in inspect.signature(builder_function(builder)).parameters.items()}
    takes = f"{builder} takes {', '.join(types)}"
    config = with_config(ConfigDict(strict=True))
    factors = TypedDict(  # type: ignore[misc]
        f"{builder}_factors",
        {n: _levels(t) for n, t in types.items()},
        total=False,
        extra_items=_unknown(f"unknown factor: {takes}"),
    )
    fixed = TypedDict(  # type: ignore[misc]
        f"{builder}_arguments", types, total=False, extra_items=_unknown(f"unknown argument: {takes}")
    )
    factors, fixed = config(factors), config(fixed)
    return create_model(
        f"Design_{builder}",
        __base__=Design,
        factors=(Annotated[factors, WrapValidator(_as_written)], ...),
        fixed=(Annotated[fixed, WrapValidator(_as_written)], Field(default_factory=dict)),
    )


def _table_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The table (model class) at ``loc`` of a design, or None where there is none."""
    model: type[BaseModel] = Design
    for part in loc:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        kinds = (field.annotation, *get_args(field.annotation)) if field is not None else ()
        tables = [k for k in kinds if isinstance(k, type) and issubclass(k, BaseModel)]
        if not tables:
            return None
        model = tables[0]
    return model


def _error_line(exc: ValidationError) -> str:
    """One line for a design's errors.

    An unknown key comes first (a misspelt table also leaves one missing),
    with the keys its table knows. The location is the key path as the file
    writes it: no data is passed to :func:`format_validation_error`, which
    would name the ``[study]`` table after its ``name`` as it names scene
    objects.
    """
    unknown = [e for e in exc.errors(include_url=False) if e["type"] == "extra_forbidden"]
    if unknown:
        loc, table = unknown[0]["loc"], _table_at(unknown[0]["loc"][:-1])
        known = f" (known: {', '.join(table.model_fields)})" if table is not None else ""
        what = _fail(f"unknown {'table' if len(loc) == 1 else 'key'}{known}")
        exc = ValidationError.from_exception_data(exc.title, [{"type": what, "loc": loc, "input": unknown[0]["input"]}])
    return format_validation_error(exc, None)


def parse_design(data: dict[str, Any], where: str = "design") -> Design:
    """Validate a design table.

    Parameters
    ----------
    data : dict
        The design as TOML reads it (see the module docstring).
    where : str
        What error messages name first (the file).

    Returns
    -------
    Design
        The design, its factor levels and fixed values of the builder's types.

    Raises
    ------
    SceneError
        One line ``<where>: <key>: <what>`` naming the first bad key.
    """
    study = data.get("study") if isinstance(data, dict) else None
    builder = study.get("builder") if isinstance(study, dict) else None
    model = _typed_design(builder) if isinstance(builder, str) and builder in BUILDERS else Design
    try:
        checked = model.model_validate(data)
    except ValidationError as exc:
        raise SceneError(where, _error_line(exc)) from None
    return Design.model_construct(_fields_set=checked.model_fields_set, **dict(checked))


def load_design(path: str | Path) -> Design:
    """Read and validate a design file.

    Parameters
    ----------
    path : str or Path
        The design (TOML).

    Returns
    -------
    Design
        See :func:`parse_design`.

    Raises
    ------
    SceneError
        The file is unreadable, not TOML, or not a valid design (one line naming the key).
    """
    try:
        data = tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(str(path), f"not valid TOML ({exc})") from None
    return parse_design(data, str(path))


def condition_id(factors: dict[str, Any]) -> str:
    """Stable id of a condition.

    Parameters
    ----------
    factors : dict
        The condition's factor values.

    Returns
    -------
    str
        The first 12 hex digits of :func:`scene_ir.scenefile.canonical_hash` of ``factors``.
    """
    return canonical_hash(factors)[:12]


def conditions(design: Design) -> list[dict[str, Any]]:
    """Every condition of the full factorial, in file order.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    list of dict
        ``{"id": condition_id(factors), "factors": factors}`` per condition.
    """
    names = list(design.factors)
    out = []
    for levels in itertools.product(*(design.factors[n] for n in names)):
        factors = dict(zip(names, levels, strict=True))
        out.append({"id": condition_id(factors), "factors": factors})
    return out
