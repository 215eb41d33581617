"""The GPU benchmark script runs unchanged on a machine without a GPU and says so."""

import json
import subprocess
import sys

import pytest

from tests.helpers import ROOT

pytestmark = pytest.mark.slow  # a benchmark run in a subprocess


def test_gpu_bench_runs_and_reports_the_machine(tmp_path):
    out = tmp_path / "gb.json"
    r = subprocess.run(
        [sys.executable, "-m", "scene_ir_app.gpu_bench", "-o", str(out), "--size", "16", "--ladder", "16"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["machine"]["cores"] >= 1 and "cpu" in d["machine"]
    assert d["results"] and all("rungs" in x for x in d["results"]), d["results"]
    rung = d["results"][0]["rungs"][0]
    assert rung["spp"] == 16 and rung["s_per_spp"] > 0 and rung["standard"]["mean"] > 0
    if not d["cuda_usable"]:
        assert "no usable CUDA device" in d["note"] and "no usable CUDA device" in r.stderr
        assert all(x["variant"] != "cuda_ad_mono" for x in d["results"])
