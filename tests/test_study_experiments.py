"""The experiments as studies: several designs side by side, the comparison response per condition, dry runs.

Renders are 32² with few samples: the tests are about bookkeeping, not light.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from scene_ir.images import read_exr, read_exr_channels
from scene_ir_app.study import load_design
from tests.helpers import ROOT, run_cli

DESIGN = """
[study]
name = "{name}"
builder = "snyder2005"

[factors]
standard_depth = [-3.5, -8.5]

[fixed]
width = 32
height = 32
{fixed}

[outputs]
reference = {{ spp = 16, batches = 4{reference} }}
"""


def design(tmp_path: Path, name: str, fixed: str = "", reference: str = "") -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(DESIGN.format(name=name, fixed=fixed, reference=reference))
    return p


@pytest.mark.dask
def test_three_designs_run_together_side_by_side(tmp_path):
    files = [
        design(tmp_path, "exp1", "spheres = false"),
        design(tmp_path, "exp2", "spheres = true", ", comparison_response = true"),
        design(tmp_path, "exp3", "spheres = true\nconflict = true"),
    ]
    out = tmp_path / "out"
    r = run_cli("study", *files, "-o", out)
    assert r.returncode == 0, r.stderr
    assert "(the studies side by side)" in r.stdout
    for name in ("exp1", "exp2", "exp3"):
        rows = json.loads((out / name / "manifest.json").read_text())["conditions"]
        assert len(rows) == 2 and {row["status"] for row in rows} == {"done"}
        assert (out / name / "summary.png").is_file()
    with (out / "summary.csv").open() as f:
        table = list(csv.DictReader(f))
    assert [row["study"] for row in table] == ["exp1", "exp1", "exp2", "exp2", "exp3", "exp3"]
    assert all(float(row["standard_mean"]) > 0 and float(row["standard_se"]) > 0 for row in table)
    assert (out / "summary.png").stat().st_size > 10_000
    # exp2 asked for the comparison response: its channels sum to the reference, batch by batch
    row = json.loads((out / "exp2" / "manifest.json").read_text())["conditions"][0]
    folder = out / "exp2" / row["folder"]
    assert {"ref.response.exr", "ref.response.batches.exr"} <= set(row["files"])
    side = json.loads((folder / "ref.json").read_text())
    assert side["comparison_response"]["patch"] == "comparison"
    channels = read_exr_channels(folder / "ref.response.exr")
    assert sorted(channels) == ["C0", "C1", "C2", "C3"]
    np.testing.assert_allclose(sum(channels.values()), read_exr(folder / "ref.exr"), rtol=1e-4, atol=1e-6)
    # the conflict changes the spheres only: the standard patch of exp3 is exp2's within the noise
    a = {row["id"]: row for row in table if row["study"] == "exp2"}
    b = {row["id"]: row for row in table if row["study"] == "exp3"}
    assert a.keys() == b.keys()  # the same factor values give the same condition ids
    for cid in a:
        d = float(b[cid]["standard_mean"]) - float(a[cid]["standard_mean"])
        assert abs(d) < 5 * np.hypot(float(a[cid]["standard_se"]), float(b[cid]["standard_se"]))


def test_two_designs_of_one_name_are_refused(tmp_path):
    f = design(tmp_path, "same")
    r = run_cli("study", f, f, "-o", tmp_path / "out", "--dry-run")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "two designs are both called 'same'" in r.stderr
    assert not (tmp_path / "out").exists()


def test_dry_run_lists_the_conditions_and_writes_nothing(tmp_path):
    f = design(tmp_path, "dry", "spheres = true", ", target_se = 0.05")
    out = tmp_path / "out"
    r = run_cli("study", f, "-o", out, "--dry-run")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 4, lines  # two conditions, the total, how it was estimated
    for depth, line in zip(("-3.5", "-8.5"), lines, strict=False):
        assert line.startswith("dry ") and f"standard_depth={depth}" in line and " spp, ~" in line
    assert lines[2].startswith("total: 2 conditions, 2 views") and "nothing was written" in lines[3]
    assert not out.exists()


def test_shipped_designs_are_valid():
    names = [f"snyder2005_exp{i}" for i in (1, 2, 3)]
    designs = [load_design(ROOT / "examples" / f"{n}.toml") for n in names]
    for d in designs:
        assert d.factors["standard_depth"] and -8.5 in d.factors["standard_depth"]
        ref = d.outputs.reference
        assert ref.target_se == 0.002 and ref.comparison_response
        assert d.fixed["interocular"] > 0 and d.fixed["screen_distance"] > 0
        assert (d.fixed.get("width"), d.fixed.get("height")) in ((None, None), (512, 512))
    assert designs[0].fixed["spheres"] is False
    assert designs[1].fixed["spheres"] is True and not designs[1].fixed.get("conflict", False)
    assert designs[2].fixed["spheres"] is True and designs[2].fixed["conflict"] is True


@pytest.mark.dask
def test_stereo_study_renders_each_eye(tmp_path):
    f = design(
        tmp_path, "pair", "spheres = false\ninterocular = 0.3\nscreen_distance = 6.0", ", comparison_response = true"
    )
    out = tmp_path / "out"
    r = run_cli("study", f, "-o", out, "--display", ROOT / "examples" / "display_10bit.json")
    assert r.returncode == 0, r.stderr
    rows = json.loads((out / "manifest.json").read_text())["conditions"]
    for row in rows:
        files = set(row["files"])
        for eye in ("left", "right"):
            assert {f"ref.{eye}.exr", f"ref.{eye}.se.exr", f"ref.{eye}.batches.exr", f"ref.{eye}.response.exr"} <= files
            side = json.loads((out / row["folder"] / f"ref.{eye}.json").read_text())
            assert side["eye"] == eye and side["stereo"]["interocular"] == 0.3
            assert (out / row["folder"] / f"display.{eye}.png").is_file()
        eyes = row["patches"]["eyes"]
        both = row["patches"]["standard"]["mean"]
        assert both == pytest.approx((eyes["left"]["standard"]["mean"] + eyes["right"]["standard"]["mean"]) / 2)
        assert row["patches"]["standard"]["se"] > 0
    assert "ref.exr" not in set(rows[0]["files"])
