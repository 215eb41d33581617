"""Typed records of what renders and exports report: approximations, region statistics, the ids legend.

Each record is a frozen dataclass built in one place and written to files only
through its ``to_json()``, which gives exactly the dict the files have always
held (sidecars, glTF ``extras``, USD ``customLayerData``, the import report).
``from_json`` reads that dict back.

Code filters and computes on attributes (``a.key``, ``r.mean``), never on
display text. A record also reads like its JSON dict (``r["mean"]``,
``**meta``, ``"se" in r``: :class:`JsonRecord` is a read-only
:class:`~collections.abc.Mapping` over ``to_json()``), so code that still
reads the dicts works unchanged; it cannot be passed to ``json.dumps`` as is.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["JsonRecord", "Approximation", "ApproximationRecord", "RegionStat", "LegendEntry", "records_json"]


class JsonRecord(Mapping[str, Any]):
    """A record that is written as ``to_json()`` and reads like that dict (read-only)."""

    __slots__ = ()

    def to_json(self) -> dict[str, Any]:
        """The record as it is written to files (JSON-ready)."""
        raise NotImplementedError

    def __getitem__(self, key: str) -> Any:
        return self.to_json()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_json())

    def __len__(self) -> int:
        return len(self.to_json())


@dataclass(frozen=True)
class Approximation(JsonRecord):
    """What a renderer, exporter or importer does differently from the IR, and how large the error is.

    Attributes
    ----------
    key
        Short stable identifier (e.g. ``"sphere-tessellation"``) to filter on; never written to files.
    item
        What is approximated (display text), e.g. ``"spheres"`` or ``"node 'floor'"``.
    approximation
        What is done instead (display text).
    error
        How large the error is (display text); None where ``approximation`` says it (the import report).
    """

    key: str
    item: str
    approximation: str
    error: str | None = None

    def to_json(self) -> dict[str, str]:
        """``{item, approximation, error}`` (``error`` left out when None)."""
        out = {"item": self.item, "approximation": self.approximation}
        if self.error is not None:
            out["error"] = self.error
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any], key: str = "") -> Approximation:
        """Read :meth:`to_json`'s dict back; files do not hold the key, so it is ``key`` (default empty)."""
        return cls(key, str(data["item"]), str(data["approximation"]), data.get("error"))

    def line(self) -> str:
        """One line for people: ``item: approximation (error)``."""
        return f"{self.item}: {self.approximation}" + (f" ({self.error})" if self.error is not None else "")


Entry = Callable[..., Sequence[Approximation]]


class ApproximationRecord:
    """One tier's approximations record: entries registered per IR kind, collected for a scene in one order.

    A tier makes one (``RECORD = ApproximationRecord("the preview")``) and registers what it approximates:
    ``@RECORD.entry()`` for what it always does (``fn(scene)``), ``@RECORD.entry(Plastic)`` for a kind
    (``fn(scene, objects)``, called only when the scene has objects or materials of that kind, with them),
    and ``@RECORD.entry(scene=lambda s: ...)`` for a scene-level condition. ``RECORD(scene)`` returns the
    entries in registration order; that list goes into the sidecar or the file's metadata.
    """

    def __init__(self, tier: str) -> None:
        self.tier = tier
        self._entries: list[tuple[tuple[type, ...] | None, Callable[[Any], bool] | None, Entry]] = []

    def entry(self, *kinds: type, scene: Callable[[Any], bool] | None = None) -> Callable[[Entry], Entry]:
        """Register ``fn``: always (no kinds), for objects of ``kinds``, or when ``scene(s)`` is true."""

        def add(fn: Entry) -> Entry:
            self._entries.append((kinds or None, scene, fn))
            return fn

        return add

    @staticmethod
    def _of_kinds(scene: Any, kinds: tuple[type, ...]) -> list[Any]:
        """Objects of the scene (shapes, lights and shapes' materials) whose type is one of ``kinds``."""
        return [o for o in scene.objects if type(o) in kinds or type(getattr(o, "material", None)) in kinds]

    def __call__(self, scene: Any, *args: Any) -> list[Approximation]:
        """The entries for ``scene``; ``args`` (e.g. the tier's bake) are passed on to every entry after the scene
        (and after the objects, for a kind's entry)."""
        out: list[Approximation] = []
        for kinds, when, fn in self._entries:
            if kinds is not None:
                objs = self._of_kinds(scene, kinds)
                if objs:
                    out.extend(fn(scene, objs, *args))
            elif when is None or when(scene):
                out.extend(fn(scene, *args))
        return out


@dataclass(frozen=True)
class RegionStat(JsonRecord):
    """Mean luminance ± standard error of one region (:func:`scene_ir.stats.region_stats`).

    Attributes
    ----------
    kind
        ``'object'`` (one object's pixels) or ``'group'`` (the union of a group: walls, spheres, patches, lights).
    role
        The object's role (None for a group).
    pixels
        How many pixels the region has.
    mean
        Mean luminance (Y) over those pixels; None for a region no pixel shows.
    se
        Standard error of ``mean`` from the spread of the batch means; None with fewer than two batches or no
        pixels.
    channels
        For an image with more channels than ``Y`` (:func:`scene_ir.stats.channel_region_stats`): channel name →
        (mean, se) over the region, in the image's channel order; None for a luminance image.
    chromaticity
        CIE 1931 (x, y) of the region's mean XYZ with their standard errors from the batches,
        ``{"x": (x, se), "y": (y, se)}``; None where the image has no XYZ (a luminance or LMS-only image).
    """

    kind: str
    role: str | None
    pixels: int
    mean: float | None = None
    se: float | None = None
    channels: Mapping[str, tuple[float | None, float | None]] | None = None
    chromaticity: Mapping[str, tuple[float | None, float | None]] | None = None

    def to_json(self) -> dict[str, Any]:
        """``{kind, role, pixels, mean, se}``, plus ``channels`` and ``chromaticity`` (``[mean, se]`` lists) where
        the image has colour (a luminance image's sidecar is as before)."""
        out = {"kind": self.kind, "role": self.role, "pixels": self.pixels, "mean": self.mean, "se": self.se}
        for key in ("channels", "chromaticity"):
            value = getattr(self, key)
            if value is not None:
                out[key] = {k: list(v) for k, v in value.items()}
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RegionStat:
        """Read :meth:`to_json`'s dict back (a sidecar's ``regions`` entry)."""
        extra = {
            key: {k: tuple(v) for k, v in data[key].items()} for key in ("channels", "chromaticity") if key in data
        }
        return cls(data["kind"], data.get("role"), int(data["pixels"]), data.get("mean"), data.get("se"), **extra)


@dataclass(frozen=True)
class LegendEntry(JsonRecord):
    """What one object id of an id map shows (:func:`scene_ir.stats.legend`); id 0 is the background.

    Attributes
    ----------
    name
        The object's name (``'background'`` for id 0).
    role
        The object's role, or None.
    type
        The object's IR type (``'rectangle'``, ``'sphere'``, …), None for the background.
    """

    name: str
    role: str | None
    type: str | None

    def to_json(self) -> dict[str, Any]:
        """``{name, role, type}``."""
        return {"name": self.name, "role": self.role, "type": self.type}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> LegendEntry:
        """Read :meth:`to_json`'s dict back (a sidecar's ``ids_legend`` entry)."""
        return cls(str(data["name"]), data.get("role"), data.get("type"))


def records_json(records: dict[str, Any] | list[Any]) -> Any:
    """``to_json()`` of every record of a list or of a name -> record dict (other values pass unchanged)."""
    if isinstance(records, dict):
        return {k: v.to_json() if isinstance(v, JsonRecord) else v for k, v in records.items()}
    return [v.to_json() if isinstance(v, JsonRecord) else v for v in records]
