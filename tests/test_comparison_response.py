"""The comparison patch's response (#issue: the adjustable comparison surface): one render, any albedo."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters.mitsuba.response import render_response
from scene_ir import replace
from scene_ir.errors import SceneError
from scene_ir.raycast import id_map
from scene_ir.response import check_albedo, comparison_patch, synthesize, synthesize_batches
from scene_ir.snyder2005 import snyder2005
from scene_ir.stats import interior, mean_se, region_masks
from scene_ir_app.cli import main
from tests.helpers import z_threshold

SIZE, SPP, BATCHES = 48, 512, 16
ALBEDOS = (0.05, 0.3, 0.9)


def at_albedo(scene, albedo):
    """``scene`` with its comparison patch at ``albedo``."""
    shapes = tuple(
        replace(s, material=replace(s.material, reflectance=albedo)) if s.role == "comparison_patch" else s
        for s in scene.shapes
    )
    return replace(scene, shapes=shapes)


@pytest.fixture(scope="module")
def room():
    return snyder2005(width=SIZE, height=SIZE, spp=SPP)


@pytest.fixture(scope="module")
def response(room):
    return render_response(room, spp=SPP, batches=BATCHES, seed=11, notice=lambda m: None)


def regions(scene):
    """Walls, both patches (objects and the groups walls / patches), interior pixels."""
    ids, _ = id_map(scene)
    out = {
        n: r.mask
        for n, r in region_masks(scene, ids, interior(ids, 1)).items()
        if r.mask.sum() >= 4 and (r.role in ("wall", "standard_patch", "comparison_patch") or n in ("walls", "patches"))
    }
    assert {"standard", "comparison", "back", "walls"} <= set(out)
    return out


def z_scores(scene, a_batches, b_batches):
    """Region name -> z of the difference of two independent batch sets' region means."""
    z = {}
    for name, mask in regions(scene).items():
        m, se = mean_se(a_batches[:, mask].mean(axis=1))
        rm, rse = mean_se(b_batches[:, mask].mean(axis=1))
        z[name] = (m - rm) / np.hypot(se, rse)
    return z


def test_channels_sum_to_the_ordinary_render(room, response):
    """C0 + C1 + C2 + C3 is the image (to rounding), and that image agrees with Mitsuba's ``path`` per region."""
    result, resp = response
    assert resp.patch == "comparison" and resp.albedo0 == 1.0 and resp.batches.shape == (BATCHES, 4, SIZE, SIZE)
    np.testing.assert_allclose(resp.batches.sum(axis=1), result.batches, rtol=1e-5, atol=1e-7)
    assert result.meta.options.integrator == "stimuluspath"
    ref = em.render_reference(room, spp=SPP, batches=BATCHES, seed=12, notice=lambda m: None)
    z = z_scores(room, resp.batches.sum(axis=1), ref.batches)
    print("sum vs path:", {k: round(v, 2) for k, v in z.items()})
    assert max(abs(v) for v in z.values()) < z_threshold(len(z)), z


def test_response_grows_to_a_target_se():
    """``target``: the rounds stop once the patches reach it, and the channels are merged like the image."""
    room = snyder2005(width=32, height=32)
    result, resp = render_response(room, batches=4, target=em.TargetSE(0.05), seed=3, notice=lambda m: None)
    m = result.meta
    assert m["achieved_patch_rel_se"] <= 0.05 and len(m["target_rounds_spp_per_batch"]) >= 2
    assert m["spp"] == 4 * sum(m["target_rounds_spp_per_batch"]) and resp.batches.shape == (4, 4, 32, 32)
    np.testing.assert_allclose(resp.batches.sum(axis=1), result.batches, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("albedo", ALBEDOS)
def test_synthesis_matches_direct_render(room, response, albedo):
    """The image synthesised at α agrees per region with Mitsuba's ``path`` render of the room with the patch at α."""
    _, resp = response
    synth = synthesize(resp.batches, albedo, resp.albedo0)
    scene = at_albedo(room, albedo)
    direct = em.render_reference(scene, spp=SPP, batches=BATCHES, seed=20, notice=lambda m: None)
    z = z_scores(scene, synth, direct.batches)
    print(f"alpha {albedo}:", {k: round(v, 2) for k, v in z.items()})
    assert max(abs(v) for v in z.values()) < z_threshold(len(z) * len(ALBEDOS)), z
    # the patch itself moved: α = 0.05 is far from α₀ = 1
    mask = regions(scene)["comparison"]
    assert synth[:, mask].mean() == pytest.approx(direct.batches[:, mask].mean(), rel=0.2)


def test_synthesis_numpy():
    """Horner's polynomial, SE from the batches, and the one-line errors."""
    c = np.ones((3, 4, 2, 2), np.float32) * np.array([1, 2, 3, 4], np.float32)[None, :, None, None]
    assert synthesize(c, 0.5, 1.0)[0, 0, 0] == pytest.approx(1 + 2 * 0.5 + 3 * 0.25 + 4 * 0.125)
    assert synthesize(c, 0.25, 0.5)[0, 0, 0] == pytest.approx(1 + 2 * 0.5 + 3 * 0.25 + 4 * 0.125)
    mean, se = synthesize_batches(c, 1.0, 1.0)
    assert mean[0, 0] == pytest.approx(10) and se[0, 0] == 0
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(SceneError, match="must be in"):
            check_albedo(bad)


def test_scene_without_comparison_patch(room):
    no_patch = replace(room, shapes=tuple(s for s in room.shapes if s.role != "comparison_patch"))
    with pytest.raises(SceneError, match="comparison_patch"):
        comparison_patch(no_patch)
    with pytest.raises(SceneError, match="albedo must be > 0"):
        comparison_patch(at_albedo(room, 0.0))
    with pytest.raises(SceneError, match="comparison_patch"):
        render_response(no_patch, spp=4, batches=2)
    with pytest.raises(SceneError, match="llvm_"):
        render_response(room, spp=4, batches=2, options=em.MitsubaOptions(variant="scalar_rgb"))


def test_cli_render_and_comparison(tmp_path, capsys):
    """``render --comparison-response`` then ``comparison --albedo``: the files, the sidecars, bad input."""
    scene = tmp_path / "s.json"
    assert main(["snyder2005", "-o", str(scene), "--width", "24", "--height", "24", "--spp", "32"]) == 0
    out = tmp_path / "ref"
    assert main(["render", str(scene), "-o", str(out), "--comparison-response", "--quiet", "--batches", "8"]) == 0
    side = json.loads((tmp_path / "ref.json").read_text())
    assert side["comparison_response"]["patch"] == "comparison" and side["comparison_response"]["albedo0"] == 1.0
    assert (tmp_path / "ref.response.exr").is_file() and (tmp_path / "ref.response.batches.exr").is_file()
    img = tmp_path / "img"
    assert main(["comparison", str(out), "--albedo", "0.37", "-o", str(img)]) == 0
    for ext in (".exr", ".se.exr", ".batches.exr", ".json"):
        assert (tmp_path / f"img{ext}").is_file()
    assert json.loads((tmp_path / "img.json").read_text())["albedo"] == 0.37
    capsys.readouterr()
    assert main(["comparison", str(out), "--albedo", "1.2", "-o", str(tmp_path / "bad")]) == 2
    assert main(["render", str(scene), "-o", str(tmp_path / "d"), "--comparison-response", "--denoise"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("error: ") for e in err)
    assert not list(tmp_path.glob("bad*")) and not list(tmp_path.glob("d.*"))


def test_synthesis_time_512():
    """Not a timed test: prints the synthesis time of one 512² image from (C0 … C3) means."""
    c = np.random.default_rng(0).random((4, 512, 512), dtype=np.float32)
    synthesize(c, 0.3, 1.0)
    t0 = time.perf_counter()
    for _ in range(20):
        synthesize(c, 0.3, 1.0)
    print(f"synthesis at 512²: {(time.perf_counter() - t0) / 20 * 1000:.2f} ms per image")
