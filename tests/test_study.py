"""Studies: a 2 × 2 design at 32² rendered locally, on a 2-worker Dask cluster, through a killed worker,
an interrupted run, a failing condition; display mapping round trips; bad designs and displays.

Renders are 32² with few samples: the tests are about bookkeeping, not light.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from scene_ir import SceneError
from scene_ir.display import cd_of_drive, drive_values, parse_display, to_cd
from scene_ir_app.study import conditions, load_design, parse_design, run_study
from tests.helpers import ROOT, run_cli, slow_except

DESIGN = """
[study]
name = "depth-series"
builder = "snyder2005"

[factors]
standard_depth = [{depths}]
spheres = [true, false]

[fixed]
width = 32
height = 32

[outputs]
reference = {{ spp = {spp}, batches = 4 }}
preview = {preview}
exports = [{exports}]
"""


def design_file(tmp_path: Path, depths="-3.5, -8.5", spp=16, preview="true", exports='"glb"') -> Path:
    p = tmp_path / "design.toml"
    p.write_text(DESIGN.format(depths=depths, spp=spp, preview=preview, exports=exports))
    return p


def manifest(out: Path) -> list[dict]:
    return json.loads((out / "manifest.json").read_text())["conditions"]


@pytest.mark.dask
def test_local_study_manifest_summary_and_rerun(tmp_path):
    d = design_file(tmp_path)
    r = run_cli("study", d, "-o", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    rows = manifest(tmp_path / "out")
    assert len(rows) == 4 and {r["status"] for r in rows} == {"done"}
    assert len({r["id"] for r in rows}) == 4
    assert {(r["factors"]["standard_depth"], r["factors"]["spheres"]) for r in rows} == {
        (-3.5, True),
        (-3.5, False),
        (-8.5, True),
        (-8.5, False),
    }
    for row in rows:
        folder = tmp_path / "out" / row["folder"]
        assert all((folder / f).is_file() for f in row["files"])
        assert {"ref.exr", "ref.se.exr", "prev.exr", "scene.glb", "scene.json"} <= set(row["files"])
        side = json.loads((folder / "ref.json").read_text())
        assert side["scene_sha256"] == row["scene_sha256"]
        for key in ("standard", "comparison", "ratio"):
            assert row["patches"][key]["mean"] > 0 and row["patches"][key]["se"] > 0
        assert row["patches"]["ratio"]["mean"] == pytest.approx(
            row["patches"]["standard"]["mean"] / row["patches"]["comparison"]["mean"]
        )
    # the deeper standard patch is nearer the lamps: brighter
    by = {(r["factors"]["standard_depth"], r["factors"]["spheres"]): r for r in rows}
    assert by[-8.5, False]["patches"]["standard"]["mean"] > 3 * by[-3.5, False]["patches"]["standard"]["mean"]
    csv = (tmp_path / "out" / "manifest.csv").read_text().splitlines()
    assert len(csv) == 5 and "standard_mean" in csv[0] and "scene_sha256" in csv[0]
    assert (tmp_path / "out" / "summary.png").stat().st_size > 10_000
    assert len((tmp_path / "out" / "summary.csv").read_text().splitlines()) == 5
    # a rerun renders nothing
    r = run_cli("study", d, "-o", tmp_path / "out", "--resume")
    assert r.returncode == 0, r.stderr
    assert {r["status"] for r in manifest(tmp_path / "out")} == {"skipped"}
    assert "0 rendered, 4 already done" in r.stdout


def test_condition_ids_are_stable_and_distinct(tmp_path):
    a = conditions(load_design(design_file(tmp_path)))
    b = conditions(load_design(design_file(tmp_path)))
    assert [c["id"] for c in a] == [c["id"] for c in b] and len({c["id"] for c in a}) == 4


def test_condition_ids_are_pinned():
    """The id scheme (12 hex digits of the canonical-JSON SHA-256) must not drift: resumed studies rely on it."""
    from scene_ir_app.study import condition_id

    assert condition_id({"standard_depth": -3.5, "spheres": True}) == "94edfd53bd63"
    assert condition_id({"spheres": False, "standard_depth": -8.0}) == "4718775ce5d5"


def test_unknown_study_key_is_an_error(tmp_path):
    d = design_file(tmp_path)
    d.write_text(d.read_text().replace('name = "depth-series"', 'name = "depth-series"\ncolour = "red"'))
    with pytest.raises(SceneError, match=r"study\.colour: unknown key \(known: name, builder\)"):
        load_design(d)


@pytest.mark.dask
def test_study_on_a_two_worker_cluster(tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as c:
        res = run_study(
            load_design(design_file(tmp_path, preview="false", exports="")),
            tmp_path / "out",
            scheduler=c.scheduler_address,
        )
    assert res.scheduler.startswith("tcp://127.0.0.1:")
    assert [r["status"] for r in res.rows] == ["done"] * 4


@pytest.mark.dask
def test_killed_worker_loses_and_duplicates_nothing(tmp_path):
    """SIGKILL the worker rendering a condition: Dask re-runs it elsewhere; each condition is done once."""
    from dask.distributed import Client, LocalCluster

    d = design_file(tmp_path, spp=2048, preview="false", exports="")  # about 2 s each: the kill lands mid-render
    design = load_design(d)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as c:
        cmd = [
            sys.executable,
            "-m",
            "scene_ir_app.cli",
            "study",
            str(d),
            "-o",
            str(out),
            "--scheduler",
            c.scheduler_address,
        ]
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        killed = None
        with Client(c.scheduler_address) as client:
            deadline = time.time() + 120
            while killed is None and time.time() < deadline and proc.poll() is None:
                busy = [w for w, ks in client.processing().items() if ks]
                if busy and list(out.glob("conditions/*/attempts.log")):
                    pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed = busy[0]
                time.sleep(0.02)
            stdout, stderr = proc.communicate(timeout=240)
    assert killed is not None, "no condition was seen running"
    assert proc.returncode == 0, stderr
    rows = manifest(out)
    assert sorted(r["id"] for r in rows) == sorted(c["id"] for c in conditions(design))
    assert [r["status"] for r in rows] == ["done"] * 4
    assert max(r["attempts"] for r in rows) >= 2  # the killed one ran again
    for r in rows:  # complete, not half-written
        rec = json.loads((out / r["folder"] / "condition.json").read_text())
        assert rec["status"] == "done" and all((out / r["folder"] / f).is_file() for f in rec["files"])
        assert not list((out / r["folder"]).glob(".*.tmp"))
    again = run_study(design, out)
    assert [r["status"] for r in again.rows] == ["skipped"] * 4


@pytest.mark.dask
def test_interrupted_run_resumes_without_rendering_again(tmp_path):
    # 2048 spp per condition (about 2 s each here): slow enough that the signal lands mid-study
    d = design_file(tmp_path, depths="-3.5, -6.0, -8.5", spp=2048, preview="false", exports="")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "scene_ir_app.cli", "study", str(d), "-o", str(out)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a terminal's Ctrl-C: shells start background jobs with SIGINT ignored, and children inherit that
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 120
    while not list(out.glob("conditions/*/condition.json")) and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)  # Ctrl-C
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("conditions/*/condition.json")}
    assert 1 <= len(finished) < 6, (len(finished), err)
    r = run_cli("study", d, "-o", out, "--resume")
    assert r.returncode == 0, r.stderr
    rows = {row["id"]: row for row in manifest(out)}
    assert len(rows) == 6
    for cid, mtime in finished.items():
        assert rows[cid]["status"] == "skipped"
        assert (out / "conditions" / cid / "condition.json").stat().st_mtime_ns == mtime
    assert sum(row["status"] == "done" for row in rows.values()) == 6 - len(finished)


@pytest.mark.dask
def test_failing_condition_is_retried_then_reported(tmp_path):
    d = design_file(tmp_path, depths="-12.0, -8.5", preview="false", exports="")
    r = run_cli("study", d, "-o", tmp_path / "out", "--retries", "2")
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("error: study: 2 of 4 conditions failed:") and "standard_depth" in lines[-1]
    rows = manifest(tmp_path / "out")
    failed = [row for row in rows if row["status"] == "failed"]
    assert len(failed) == 2 and all(row["factors"]["standard_depth"] == -12.0 for row in failed)
    assert all(row["attempts"] == 3 for row in failed)  # the first try and two retries
    assert all("standard_depth" in row["error"] and "\n" not in row["error"] for row in failed)
    assert sum(row["status"] == "done" for row in rows) == 2
    assert "failed" in (tmp_path / "out" / "manifest.csv").read_text()


BAD_DESIGNS = [
    (("standard_depth = [", "standard_deppth = ["), "factors.standard_deppth"),
    (("spheres = [true, false]", 'spheres = ["yes"]'), "factors.spheres[0]"),
    (("spheres = [true, false]", "spheres = []"), "factors.spheres"),
    (('builder = "snyder2005"', 'builder = "cornell"'), "study.builder"),
    (("width = 32", 'width = "wide"'), "fixed.width"),
    (("preview = true", "preview = 3"), "outputs.preview"),
    (('exports = ["glb"]', 'exports = ["fbx"]'), "outputs.exports"),
    (("[study]", "[studdy]"), "studdy"),
]


# one `study` subprocess each (about 0.8 s): `make test-fast` runs an unknown key and a wrong type, `make test` all
@pytest.mark.parametrize("edit, key", slow_except(BAD_DESIGNS, {BAD_DESIGNS[0], BAD_DESIGNS[4]}, unpack=True))
def test_bad_design_one_line_naming_the_key(tmp_path, edit, key):
    d = design_file(tmp_path)
    d.write_text(d.read_text().replace(*edit))
    r = run_cli("study", d, "-o", tmp_path / "out")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith("error: ") and key in r.stderr
    assert not (tmp_path / "out").exists()


def test_parse_design_rejects_factor_given_twice():
    with pytest.raises(SceneError, match="fixed.spheres: is also a factor"):
        parse_design(
            {
                "study": {"name": "x", "builder": "snyder2005"},
                "factors": {"spheres": [True]},
                "fixed": {"spheres": False},
            }
        )


@pytest.mark.parametrize("bits", [8, 10, 16])
def test_display_round_trip_is_exact_for_every_code(bits):
    d = parse_display({"peak_white_cd_m2": 120.0, "black_cd_m2": 0.3, "bit_depth": bits, "gamma": 2.2})
    codes = np.arange(2**bits)
    back, clipped = drive_values(d, cd_of_drive(d, codes))
    assert np.array_equal(back, codes) and clipped == 0.0


def test_display_lut_round_trip_and_clipping():
    rng = np.random.default_rng(3)
    lut = np.cumsum(rng.uniform(0.01, 1.0, 256)) + 0.5
    d = parse_display({"bit_depth": 8, "lut_cd_m2": lut.tolist()})
    codes = np.arange(256)
    assert np.array_equal(drive_values(d, cd_of_drive(d, codes))[0], codes)
    cd = np.concatenate(
        [
            np.full(30, d.black_cd_m2 - 0.1),
            np.linspace(d.black_cd_m2, d.peak_white_cd_m2, 60),
            np.full(10, d.peak_white_cd_m2 * 1.5),
        ]
    )
    assert drive_values(d, cd)[1] == pytest.approx(40 / 100)
    assert to_cd(d, np.array([0.0]), 10.0)[0] == d.black_cd_m2


@pytest.mark.dask
def test_display_images_and_bad_display_file(tmp_path):
    d = design_file(tmp_path, preview="false", exports="")
    disp = tmp_path / "display.json"
    disp.write_text(json.dumps({"peak_white_cd_m2": 100, "black_cd_m2": 0.5, "bit_depth": 10, "gamma": 2.2}))
    r = run_cli("study", d, "-o", tmp_path / "out", "--display", disp)
    assert r.returncode == 0, r.stderr
    rec = json.loads((tmp_path / "out" / "display.json").read_text())
    import imageio.v3 as iio

    for cid, entry in rec["conditions"].items():
        img = iio.imread(tmp_path / "out" / "conditions" / cid / "display.png")
        assert img.dtype == np.uint16 and img.max() <= 1023 and 0 <= entry["clipped_fraction"] < 0.05
    assert rec["scale_cd_m2_per_unit"] > 0
    disp.write_text(json.dumps({"peak_white_cd_m2": 100, "bit_depth": 12, "gamma": 2.2}))
    r = run_cli("study", d, "-o", tmp_path / "out2", "--display", disp)
    assert r.returncode == 2 and "bit_depth" in r.stderr and len(r.stderr.strip().splitlines()) == 1
