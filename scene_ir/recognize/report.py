"""The import report: one line per source node or prim (what it became, or why it was refused) and the
approximations made, printed by ``scene-ir import`` and written beside the scene as JSON.

The approximations are the core's :class:`scene_ir.records.Approximation` (``item``: the node or prim, no
``error``: the words give the size of the change), as :class:`ImportApproximation`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from ..errors import SceneError
from ..records import Approximation

__all__ = ["Approximation", "ImportApproximation", "ImportRefused", "ImportReport", "ReportLine", "IMPORT_KEY"]

#: The key of an import approximation unless the recognizer names a narrower one.
IMPORT_KEY = "import"

Status = Literal["ok", "merged", "refused", "ignored", "info"]


@dataclass(frozen=True)
class ReportLine:
    """``source`` (e.g. ``node 'floor'``) became ``result``; ``status`` says how."""

    source: str
    result: str
    status: Status = "ok"

    def text(self) -> str:
        mark = {"ok": "", "merged": "", "refused": "refused: ", "ignored": "ignored: ", "info": ""}[self.status]
        return f"{self.source}: {mark}{self.result}"

    def to_json(self) -> dict[str, str]:
        return {"source": self.source, "result": self.result, "status": self.status}


@dataclass(frozen=True)
class ImportApproximation(Approximation):
    """What the import changed about a source node or prim (``item``), in words that give the size of the change.

    ``to_json()`` is ``{item, approximation}`` (no ``error``).
    """

    @property
    def source(self) -> str:
        """The node or prim (``item``), e.g. ``node 'floor'``."""
        return self.item

    def text(self) -> str:
        """The line ``scene-ir import`` prints."""
        return f"approximation: {self.item}: {self.approximation}"


@dataclass
class ImportReport:
    """Accumulates lines, approximations and refusals while a file is recognised."""

    source: str
    lines: list[ReportLine] = field(default_factory=list)
    approximations: list[ImportApproximation] = field(default_factory=list)

    def add(self, source: str, result: str, status: Status = "ok") -> None:
        self.lines.append(ReportLine(source, result, status))

    def refuse(self, source: str, reason: str) -> None:
        self.add(source, reason, "refused")

    def approx(self, source: str, what: str, key: str = IMPORT_KEY) -> None:
        """Record that ``source`` was approximated: ``what`` says how and how much."""
        self.approximations.append(ImportApproximation(key, source, what))

    @property
    def refusals(self) -> list[ReportLine]:
        return [ln for ln in self.lines if ln.status == "refused"]

    def text_lines(self) -> list[str]:
        return [ln.text() for ln in self.lines] + [a.text() for a in self.approximations]

    def to_json(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "objects": [ln.to_json() for ln in self.lines if ln.status != "refused"],
            "refusals": [ln.to_json() for ln in self.refusals],
            "approximations": [a.to_json() for a in self.approximations],
        }

    def raise_refusals(self) -> None:
        """One :class:`ImportRefused` line naming the first refusal (and how many more there are), if any."""
        bad = self.refusals
        if not bad:
            return
        more = ""
        if len(bad) > 1:
            names = ", ".join(b.source for b in bad[1:4]) + (", …" if len(bad) > 4 else "")
            more = f" [and {len(bad) - 1} more: {names}]"
        raise ImportRefused(self.source, f"{bad[0].source}: {bad[0].result}{more}", self)


class ImportRefused(SceneError):
    """A file the importer will not read as it is; carries the report."""

    def __init__(self, where: str, what: str, report: ImportReport) -> None:
        super().__init__(where, what)
        self.report = report
