"""Speed-against-error benchmark harness (--quick) and rendering to a target standard error."""

import json
import math

import numpy as np
import pytest

import exporters.mitsuba as em
from scene_ir import Camera, Diffuse, Rectangle, Scene, SceneError, SphereLight, UniformEnvironment
from tests.helpers import run_cli, z_threshold


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench")
    # --quick is the documented <3 min mode (64x64, ladder 16/64/256, 4096-spp reference)
    r = run_cli("bench", "--quick", "-o", d / "bench")
    assert r.returncode == 0, r.stderr[-2000:]
    return d, json.loads((d / "bench.json").read_text()), r


@pytest.mark.slow
@pytest.mark.browser
def test_bench_outputs_and_structure(bench):
    d, res, r = bench
    for ext in (".csv", ".json", ".png", ".md"):
        assert (d / f"bench{ext}").stat().st_size > 200
    names = {row["config"] for row in res["rows"]}
    assert {
        "published",
        "scalar_rgb",
        "llvm_rgb",
        "llvm_mono",
        "llvm_stratified",
        "llvm_multijitter",
        "llvm_orthogonal",
        "llvm_ldsampler",
        "llvm_box",
        "llvm_depth5",
        "preview",
        "viewer",
        "env0_guided",
        "denoised_guided",
    } <= names
    assert res["machine"]["cores"] >= 1 and res["reference"]["spp"] == 4096
    for row in res["rows"]:
        assert row["time_s"] > 0 and row["peak_rss_mb"] > 50 and math.isfinite(row["rel_mse"])
    assert (d / "cache").is_dir()  # the converged reference is cached for the next run
    assert "speed-up" in r.stdout
    for name in ("env0_guided", "denoised_guided"):  # the guide's training is timed and recorded
        assert res["configs"][name]["setup_s"] > 0 and res["configs"][name]["guide"]["records"] > 0
    assert res["summary"]["env0_guided"]["setup_s"] == res["configs"]["env0_guided"]["setup_s"]


@pytest.mark.slow
@pytest.mark.browser
def test_bench_errors_fall_with_spp(bench):
    _, res, _ = bench
    for name in ("published", "llvm_rgb", "llvm_ldsampler"):
        rows = sorted((x for x in res["rows"] if x["config"] == name), key=lambda x: x["spp"])
        mse = [x["rel_mse"] for x in rows]
        assert mse[0] > mse[1] > mse[2] > 0, (name, mse)
        assert -1.35 < res["summary"][name]["mse_slope"] < -0.7, (name, res["summary"][name])
        std = [abs(x["standard_bias_pct"]) / max(x["standard_se_pct"], 1e-9) for x in rows]
        # unbiased: patch bias within a few SE; 3 configs × 3 rungs: |z| < z_threshold(9) = 4.39 (was 5)
        assert max(std) < z_threshold(9), (name, std)
    depth = [x for x in res["rows"] if x["config"] == "llvm_depth5"]
    assert min(x["rel_mse"] for x in depth) > 0  # biased: has a floor


def small_patch_scene():
    white = Diffuse(reflectance=0.8)
    shapes = (
        Rectangle(name="floor", role="wall", center=(0, -1, 0), u=(2, 0, 0), v=(0, 0, -2), material=white),
        Rectangle(
            name="patch",
            role="standard_patch",
            center=(0, 0, 0),
            u=(0.5, 0, 0),
            v=(0, 0.5, 0),
            material=Diffuse(reflectance=1.0),
        ),
    )
    return Scene(
        shapes=shapes,
        lights=(SphereLight(name="lamp", center=(0, 1.5, 1.5), radius=0.3, radiance=2.0),),
        environment=UniformEnvironment(radiance=0.2),
        camera=Camera(origin=(0, 0, 3), target=(0, 0, 0), fov_deg=30, width=16, height=16),
    )


def test_target_se_is_met_and_matches_repeats():
    s = small_patch_scene()
    target = 0.004
    means, ses = [], []
    for seed in range(6):
        r = em.render_reference(s, spp=32, batches=8, seed=seed, target_se=target)
        p = r.regions["patch"]
        assert r.meta["achieved_patch_rel_se"] <= target
        assert p["se"] / p["mean"] <= target + 1e-12
        assert r.meta["spp"] == r.meta["spp_per_batch"] * len(r.batches) and len(r.batches) == 8
        assert r.meta["target_rounds_spp_per_batch"][0] == em.PILOT_SPP
        means.append(p["mean"])
        ses.append(p["se"])
    spread = float(np.std(means, ddof=1))
    ratio = spread / float(np.mean(ses))
    assert 0.35 < ratio < 2.5, (spread, ses)  # the reported SE is the real spread of repeats


@pytest.mark.slow
def test_target_se_stops_near_the_samples_it_needs():
    """A target that needs several rounds: the samples used are (target / achieved)² of what it needed.

    Measured over 10 seeds at 0.0008 with the default 16 batches: median 1.44, range 1.11-2.59 (with 8
    batches: median 1.23, range 1.05-4.19; the SE that drives the rounds is itself an estimate).
    """
    s = small_patch_scene()
    target = 0.0008
    over = []
    for seed in range(8):
        r = em.render_reference(s, spp=32, batches=16, seed=seed, target_se=target, notice=lambda m: None)
        assert len(r.meta["target_rounds_spp_per_batch"]) >= 2  # the pilot alone is not enough here
        over.append((target / r.meta["achieved_patch_rel_se"]) ** 2)
    assert float(np.median(over)) < 2.0, over


def test_target_se_bounds_stop_with_a_clear_error():
    s = small_patch_scene()
    with pytest.raises(SceneError, match="not reached within 64 spp"):
        em.render_reference(s, spp=32, batches=8, target_se=1e-6, max_spp=64)
    no_patch = Scene(shapes=(s.shapes[0],), environment=s.environment, camera=s.camera)
    with pytest.raises(SceneError, match="no standard_patch"):
        em.render_reference(no_patch, spp=32, target_se=0.01)


@pytest.mark.slow
def test_target_se_cli_records_in_sidecar(tmp_path):
    from scene_ir import save

    save(small_patch_scene(), tmp_path / "s.json")
    r = run_cli("render", tmp_path / "s.json", "-o", tmp_path / "ref", "--spp", "32", "--target-se", "0.01")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "ref.json").read_text())
    assert side["target_se"] == 0.01 and side["achieved_patch_rel_se"] <= 0.01
    assert side["spp"] >= 32 and side["wall_s"] > 0
    r = run_cli("render", tmp_path / "s.json", "-o", tmp_path / "no", "--target-se", "1e-7", "--max-spp", "64")
    assert r.returncode == 2 and "not reached" in r.stderr
    assert not list(tmp_path.glob("no*"))
