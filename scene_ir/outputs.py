"""Writing output files so that a failure leaves nothing half-written.

Every file of one command is first written to a hidden temporary file in
its destination folder; only when all of them are complete are they renamed
into place. If anything fails, the temporaries are removed.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import SceneError

__all__ = ["OutputSet", "atomic_outputs", "atomic_write_text", "check_writable"]


def check_writable(path: Path) -> None:
    """Raise :class:`SceneError` now if ``path`` cannot be created (before a long render)."""
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise SceneError(str(path), f"cannot write: {parent} is not a folder")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise SceneError(str(path), f"cannot write: {probe} is not writable")
    if path.is_dir():
        raise SceneError(str(path), "cannot write: a folder has that name")


def _read_umask() -> int:
    """The process's umask, read without changing it where the kernel says it (Linux ``/proc``); elsewhere
    read once by setting and restoring it, at import time (before any thread of ours runs)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Read once: flipping the umask to read it is racy under threads (a study's workers write files).
_UMASK = _read_umask()


def _umask() -> int:
    return _UMASK


class OutputSet:
    """Collects files to be written; see :func:`atomic_outputs`."""

    def __init__(self) -> None:
        self._pending: list[tuple[Path, Path]] = []
        self._made_dirs: list[Path] = []

    def path(self, final: Path | str) -> Path:
        """A temporary path to write; it becomes ``final`` on success."""
        final = Path(final)
        check_writable(final)
        missing = []
        d = final.parent
        while not d.exists():
            missing.append(d)
            d = d.parent
        final.parent.mkdir(parents=True, exist_ok=True)
        self._made_dirs.extend(reversed(missing))
        fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        self._pending.append((Path(tmp), final))
        return Path(tmp)

    def write(self, final: Path | str, writer: Callable[[Path], None]) -> Path:
        """Call ``writer(tmp_path)`` now; the file is moved to ``final`` on commit."""
        tmp = self.path(final)
        writer(tmp)
        return Path(final)

    def _commit(self) -> None:
        for tmp, final in self._pending:
            os.replace(tmp, final)
        self._pending.clear()

    def _abort(self) -> None:
        for tmp, _ in self._pending:
            tmp.unlink(missing_ok=True)
        self._pending.clear()
        for d in reversed(self._made_dirs):
            try:
                d.rmdir()
            except OSError:
                pass


@contextmanager
def atomic_outputs() -> Iterator[OutputSet]:
    """Context manager: all files written through it appear together, or none."""
    outs = OutputSet()
    try:
        yield outs
    except BaseException:
        outs._abort()
        raise
    try:
        outs._commit()
    except OSError as exc:
        outs._abort()
        raise SceneError("output", f"cannot write: {exc}") from None


def atomic_write_text(path: Path, text: str) -> None:
    """Write one text file atomically."""
    with atomic_outputs() as outs:
        outs.write(path, lambda p: p.write_text(text, encoding="utf-8"))
