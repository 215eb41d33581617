"""The one error type the IR raises for bad scene content."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class SceneError(Exception):
    """Invalid scene content: one problem or several.

    ``str(err)`` is one line ``<where>: <what>`` per problem, for example
    ``rectangle 'floor': u and v are not perpendicular (u·v = 0.3)``.
    ``what`` may hold several problems of one place, one per line (or as a
    sequence of lines): each line of ``str(err)`` then starts with ``where``,
    and :attr:`lines` lists them. A scene file with several invalid values
    gives one error that lists every one of them.

    It deliberately does not derive from :class:`ValueError`: pydantic wraps
    ``ValueError`` raised inside validators into its own multi-line error,
    whereas this exception passes through unchanged, so the message that
    reaches the user is the one written here.
    """

    def __init__(self, where: str, what: str | Sequence[str]) -> None:
        problems = what.split("\n") if isinstance(what, str) else [p for w in what for p in w.split("\n")]
        self.where = where
        self.what = "\n".join(problems)
        #: each problem's ``<what>``, in order
        self.problems: tuple[str, ...] = tuple(problems)
        super().__init__("\n".join(self.lines))

    @property
    def lines(self) -> tuple[str, ...]:
        """One ``<where>: <what>`` line per problem."""
        return tuple(f"{self.where}: {p}" for p in self.problems)

    def __reduce__(self) -> tuple[type[SceneError], tuple[str, str]]:
        # pickles (Dask workers) rebuild it from where and what, not from str()
        return (type(self), (self.where, self.what))


def read_text(path: str | Path, max_bytes: int | None = None) -> str:
    """A small UTF-8 text file's content, or :class:`SceneError` naming the file (missing, unreadable, too big)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if max_bytes is not None and size > max_bytes:
            raise SceneError(str(p), f"file is {size} bytes; files here are limited to {max_bytes}")
        raw = p.read_bytes()
    except OSError as exc:
        raise SceneError(str(p), exc.strerror or str(exc)) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(str(p), "not a UTF-8 text file") from None
