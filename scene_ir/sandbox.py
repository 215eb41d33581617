"""Importers read nothing outside the imported file's folder, and third-party chatter never reaches the user.

:func:`inside_folder` resolves a reference found inside a file (a glTF buffer
or image URI, a USD sublayer, reference or payload) and refuses it when it is
remote (``http:`` and any other scheme), absolute, or escapes the file's
folder (``..``, percent-encoded or not, or a symbolic link pointing out).
:func:`silenced_stderr` keeps C libraries' warnings (USD's diagnostics) off
the terminal while a file is opened, so that a failing command prints exactly
one ``error:`` line.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from urllib.parse import unquote

from .errors import SceneError

__all__ = ["inside_folder", "silenced_stderr"]

_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")


def inside_folder(ref: str, folder: Path, where: str, *, root: Path | None = None, decode: bool = True) -> Path:
    """The path ``ref`` names relative to ``folder``, or :class:`SceneError` if it leaves ``root``.

    ``root`` (default ``folder``) is the imported file's folder; ``folder`` is
    where the referring file lies (a nested layer's). ``decode``
    percent-decodes ``ref`` first (glTF URIs are URI references; USD asset
    paths are not).
    """
    text = unquote(ref) if decode else ref
    if _SCHEME.match(text):
        raise SceneError(where, f"refers to {ref!r}: remote or non-file references are not read")
    if text.startswith(("/", "\\")) or Path(text).is_absolute():
        raise SceneError(where, f"refers to {ref!r}: absolute paths are not read (only files beside it)")
    base = (root or folder).resolve()
    target = (folder.resolve() / text).resolve()
    if target != base and base not in target.parents:
        raise SceneError(where, f"refers to {ref!r}, outside its folder: not read")
    return target


@contextmanager
def silenced_stderr() -> Iterator[None]:
    """Redirect file descriptor 2 (C and C++ libraries write there directly) to a scratch file for a while."""
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)
