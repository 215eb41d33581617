"""The one error type the IR raises for bad scene content."""

from __future__ import annotations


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
