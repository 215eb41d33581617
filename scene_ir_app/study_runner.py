"""A study's run on Dask: every condition submitted to one client (a local cluster or a scheduler), then
each study's manifest, summary and display images.

Execution is Dask's (``dask.distributed``): by default a local cluster of one worker process (Mitsuba
already uses every core, so one render at a time); ``scheduler="tcp://HOST:8786"`` submits to an existing
cluster whose workers have this package installed. A failing condition is retried, then reported failed
with its one-line error; a condition whose worker dies is re-run elsewhere by Dask.
"""

from __future__ import annotations

import logging
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scene_ir.errors import SceneError
from scene_ir_app.study_condition import StudyJob, run_condition
from scene_ir_app.study_design import Design, conditions
from scene_ir_app.study_display import shared_scale, write_display
from scene_ir_app.study_summary import write_manifest, write_side_by_side, write_summary

__all__ = [
    "StudyResult",
    "print_progress",
    "quiet_third_party_loggers",
    "run_studies",
    "run_study",
    "study_folders",
]

THIRD_PARTY_LOGGERS = ("distributed", "tornado", "bokeh")


def quiet_third_party_loggers() -> None:
    """Silence Dask's, Tornado's and Bokeh's loggers in this process (the study reports failures itself).

    For an application to call once, before :func:`run_study`: it changes
    process-wide logging state, so the library never calls it. It imports
    ``distributed`` first, because that import sets those loggers' levels.
    """
    try:
        import distributed  # noqa: F401
    except ImportError:  # pragma: no cover
        return
    for name in THIRD_PARTY_LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL)


@dataclass
class StudyResult:
    """What a study did.

    Attributes
    ----------
    rows : list of dict
        Every condition's record (the manifest's rows), in design order.
    wall_s : float
        The study's wall time (s).
    scheduler : str
        Where it ran: the scheduler's address, or ``'local'``.
    folder : str
        The study's folder under the output folder (``''``: the output folder itself; one study of several: its name).
    """

    rows: list[dict[str, Any]]
    wall_s: float
    scheduler: str
    folder: str = ""

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The records of the conditions that failed."""
        return [r for r in self.rows if r["status"] == "failed"]


def _client(scheduler: str | None) -> tuple[Any, Any]:
    """A Dask client: on ``scheduler``, or on a local cluster of one worker process bound to 127.0.0.1."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise SceneError("study", "dask.distributed is not installed; run: pip install 'dask[distributed]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise SceneError("--scheduler", f"cannot reach {scheduler} ({exc})") from None
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def _error_line(exc: BaseException) -> str:
    """The first line of a condition's error (prefixed with its type unless it is a :class:`SceneError`)."""
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    return first if isinstance(exc, SceneError) else f"{type(exc).__name__}: {first}"[:300]


def run_study(design: Design, out: str | Path, **options: Any) -> StudyResult:
    """Render every condition of ``design`` under ``out`` and write the manifest and the summary.

    Parameters
    ----------
    design : Design
        The design (:func:`load_design`).
    out : str or Path
        The study folder: ``conditions/<id>/``, ``manifest.*``, ``summary.*``.
    **options
        As for :func:`run_studies`: ``scheduler``, ``retries``, ``force``, ``cache``, ``display``, ``progress``.

    Returns
    -------
    StudyResult
        Every condition's record, the wall time and where it ran.
    """
    return run_studies([design], out, **options)[0]


def run_studies(
    designs: list[Design],
    out: str | Path,
    *,
    scheduler: str | None = None,
    retries: int = 2,
    force: bool = False,
    cache: str | Path | None = None,
    display: Any = None,
    progress: Any = None,
) -> list[StudyResult]:
    """Render every condition of every design on one Dask client; one design's outputs as :func:`run_study`'s.

    Several designs (e.g. the three experiments) share the workers: every condition is submitted at once,
    each study's files go to ``out/<study name>/``, their display images share one scale factor, and
    ``out/summary.csv`` / ``out/summary.png`` put the studies side by side (:func:`write_side_by_side`).

    Parameters
    ----------
    designs : list of Design
        The designs; with more than one, their names must differ.
    out : str or Path
        The output folder.
    scheduler : str, optional
        A Dask scheduler's address; None: a local cluster of one worker process.
    retries : int
        How many times a failing condition is tried again before it is reported failed.
    force : bool
        Render every condition, even those whose outputs exist for the same scene.
    cache : str or Path, optional
        The light-bake cache folder of the previews.
    display : scene_ir.display.Display, optional
        Also write each condition's display image (:func:`write_display`).
    progress : callable, optional
        Called as ``progress(row, done, total)`` when a condition finishes (see :func:`print_progress`).
    """
    out = Path(out)
    folders = study_folders(designs)
    t0 = time.perf_counter()
    client, cluster = _client(scheduler)
    try:
        rows = _run_conditions(client, designs, out, folders, retries, progress, force=force, cache=cache)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - t0
    results = [
        StudyResult([rows[(i, c["id"])] for c in conditions(d)], wall, scheduler or "local", folders[i])
        for i, d in enumerate(designs)
    ]
    _write_study_files(out, designs, results, display)
    return results


def _run_conditions(
    client: Any, designs: list[Design], out: Path, folders: list[str], retries: int, progress: Any, **job: Any
) -> dict[tuple[int, str], dict[str, Any]]:
    """Submit every condition of every design to ``client``; (study index, condition id) -> its manifest row.

    ``job``: :meth:`StudyJob.of`'s ``force`` and ``cache``.
    """
    from dask.distributed import as_completed

    futures = {}
    for i, design in enumerate(designs):
        for c in conditions(design):
            sjob = StudyJob.of(design, c, out / folders[i], **job)
            key = f"condition-{folders[i]}-{c['id']}".replace("--", "-")
            futures[client.submit(run_condition, sjob, key=key, retries=retries, pure=False)] = (i, c)
    rows: dict[tuple[int, str], dict[str, Any]] = {}
    for fut in as_completed(futures):
        i, c = futures[fut]
        rows[(i, c["id"])] = _row(c, fut, out / folders[i])
        if progress:
            progress(rows[(i, c["id"])], len(rows), len(futures))
    return rows


def _write_study_files(out: Path, designs: list[Design], results: list[StudyResult], display: Any) -> None:
    """Each study's display images (with ``display``), manifest and summary; several studies side by side."""
    scale = shared_scale(out, results, display) if display is not None and len(designs) > 1 else None
    for design, result in zip(designs, results, strict=True):
        if display is not None:
            write_display(out, result, display, scale)
        write_manifest(out / result.folder, design, result)
        write_summary(out / result.folder, design, result)
    if len(designs) > 1:
        write_side_by_side(out, designs, results)


def study_folders(designs: list[Design]) -> list[str]:
    """Each design's folder under the output: ``''`` for a single design, else its name (which must be unique)."""
    if len(designs) == 1:
        return [""]
    names = [d.name for d in designs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SceneError("study", f"two designs are both called {twice[0]!r}: their folders would collide")
    return names


def _row(c: dict[str, Any], fut: Any, out: Path) -> dict[str, Any]:
    """A condition's manifest row from its finished (or failed) future, with the attempts its log counts."""
    folder = out / "conditions" / c["id"]
    try:
        attempts = len((folder / "attempts.log").read_text().splitlines())
    except OSError:
        attempts = 0
    if fut.status == "finished":
        return {**fut.result(), "attempts": attempts, "folder": str(folder.relative_to(out))}
    return {
        "id": c["id"],
        "factors": c["factors"],
        "status": "failed",
        "error": _error_line(fut.exception()),
        "attempts": attempts,
        "folder": str(folder.relative_to(out)),
        "files": [],
        "patches": {},
    }


def print_progress(row: dict[str, Any], done: int, total: int) -> None:
    """Print one line per finished condition on stderr.

    Parameters
    ----------
    row : dict
        The condition's record.
    done, total : int
        Conditions finished so far, and in all.
    """
    extra = f": {row['error']}" if row["status"] == "failed" else ""
    t = f" in {row['wall_s']:.1f} s" if row.get("wall_s") is not None else ""
    print(f"study: {done}/{total} {row['id']} {row['status']}{t}{extra}", file=sys.stderr, flush=True)
