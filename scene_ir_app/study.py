"""Studies: every condition of a design rendered reproducibly and resumably, on Dask (local or a cluster).

A design file (TOML) names a builder, the factors (full factorial) and the
fixed keyword arguments, and what to render. Each condition gets a stable id
(a hash of its factor values) and a folder ``conditions/<id>/`` holding
``scene.json``, one bundle per tier the design names (``ref.*`` for the
reference, ``prev.*`` for the preview; :mod:`scene_ir_app.tiers`), the
exports, and ``condition.json``, written last: a condition whose
``condition.json`` names the same scene hash and whose files all exist is
done and is skipped by a rerun.

Execution is Dask's (``dask.distributed``): by default a local cluster of one
worker process (Mitsuba already uses every core, so one render at a time);
``scheduler="tcp://HOST:8786"`` submits to an existing cluster whose workers
have this package installed. A failing condition is retried, then reported
failed with its one-line error; a condition whose worker dies is re-run
elsewhere by Dask. Outputs are written atomically, so nothing is ever half
written and a re-run never duplicates a finished condition.

The pieces, one job each (all re-exported here):

* :mod:`scene_ir_app.study_design` — the design file and its conditions;
* :mod:`scene_ir_app.study_condition` — one condition on its worker: build, render each tier, export;
* :mod:`scene_ir_app.study_runner` — the Dask run of every condition, then the files below;
* :mod:`scene_ir_app.study_display` — the display images;
* :mod:`scene_ir_app.study_summary` — the manifest and the summary (CSV and plots).

Nothing here changes process-wide state: an application calls
:func:`quiet_third_party_loggers` itself.
"""

from __future__ import annotations

from scene_ir_app.study_condition import StudyJob, run_condition
from scene_ir_app.study_design import (
    BUILDERS,
    Design,
    builder_function,
    condition_id,
    conditions,
    load_design,
    parse_design,
)
from scene_ir_app.study_display import display_images, write_display
from scene_ir_app.study_runner import (
    StudyResult,
    print_progress,
    quiet_third_party_loggers,
    run_studies,
    run_study,
    study_folders,
)
from scene_ir_app.study_summary import write_manifest, write_side_by_side, write_summary

__all__ = [
    "BUILDERS",
    "Design",
    "StudyJob",
    "StudyResult",
    "builder_function",
    "condition_id",
    "conditions",
    "display_images",
    "load_design",
    "parse_design",
    "print_progress",
    "quiet_third_party_loggers",
    "run_condition",
    "run_studies",
    "run_study",
    "study_folders",
    "write_display",
    "write_manifest",
    "write_side_by_side",
    "write_summary",
]
