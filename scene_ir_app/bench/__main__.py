"""The bench's child process: ``python -m scene_ir_app.bench job.json out.json`` renders one configuration."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from scene_ir.outputs import atomic_write_text

from .configs import Job, run_job

if __name__ == "__main__":
    job_path, out_path = sys.argv[1], sys.argv[2]
    job = Job(**json.loads(Path(job_path).read_text()))
    atomic_write_text(Path(out_path), json.dumps(run_job(job)))
