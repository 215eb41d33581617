"""The one error type the IR raises for bad scene content."""

from __future__ import annotations

from pathlib import Path


class SceneError(Exception):
    """Invalid scene content.

    ``str(err)`` is a single line ``<where>: <what>``, for example
    ``rectangle 'floor': u and v are not perpendicular (u·v = 0.3)``.

    It deliberately does not derive from :class:`ValueError`: pydantic wraps
    ``ValueError`` raised inside validators into its own multi-line error,
    whereas this exception passes through unchanged, so the message that
    reaches the user is the one written here.
    """

    def __init__(self, where: str, what: str) -> None:
        self.where = where
        self.what = what
        super().__init__(f"{where}: {what}")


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
