"""pyrender preview (headless EGL) and the preview-vs-reference comparison."""

import json
import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, SceneError, SphereLight, UniformEnvironment, snyder2005
from scene_ir.compare import compare, image_metrics
from scene_ir.raycast import id_map
from scene_ir.result import RenderResult
from scene_ir.stats import interior
from tests.helpers import images_on_failure, run_cli, z_threshold


@pytest.fixture(scope="module")
def room_preview():
    s = snyder2005(width=64, height=64)
    return s, pv.render_preview(s)


@pytest.mark.slow
def test_preview_renders_the_room_with_every_region(room_preview):
    s, p = room_preview
    assert p.luminance.shape == (64, 64) and p.luminance.dtype == np.float32
    assert np.isfinite(p.luminance).all() and (p.luminance >= 0).all()
    ids, _ = id_map(s)
    assert set(np.unique(p.ids)) == set(np.unique(ids))
    inner = interior(ids, 1)
    assert np.array_equal(p.ids[inner], ids[inner])  # pixel for pixel away from edges
    assert (p.ids == ids).mean() > 0.98
    assert p.meta["draw_calls"] == 1
    items = {a["item"] for a in p.approximations}
    assert items >= {"pixels", "direct light and shadows", "interreflection and environment", "plastic spheres"}


def test_sphere_light_over_plane_preview_mitsuba_formula():
    """Irradiance on a plane under a sphere light: preview, Mitsuba and E = pi L sin^2(a) cos(t) agree."""
    L, r, h = 2.0, 0.2, 2.0
    plane = Rectangle(name="plane", center=(0, 0, 0), u=(1.5, 0, 0), v=(0, 0, -1.5), material=Diffuse(reflectance=0.8))
    cam = Camera(origin=(3, 3, 0), target=(0, 0, 0), fov_deg=20, width=24, height=24)
    s = Scene(shapes=(plane,), lights=(SphereLight(name="lamp", center=(0, h, 0), radius=r, radiance=L),), camera=cam)
    p = pv.render_preview(s)
    ref = em.render_reference(s, spp=64, batches=4, rfilter="box")
    from scene_ir.raycast import camera_rays

    o, d = camera_rays(cam)
    pts = o + (-o[1] / d[..., 1])[..., None] * d
    dist = np.linalg.norm(pts - np.array([0, h, 0]), axis=-1)
    formula = 0.8 * L * (r / dist) ** 2 * (h / dist)  # rho * E / pi
    c = slice(6, 18)
    f = formula[c, c].mean()
    assert p.luminance[c, c].mean() == pytest.approx(f, rel=0.01)
    assert ref.luminance[c, c].mean() == pytest.approx(f, rel=0.01)


def test_wall_between_light_and_patch_blocks_it_in_the_preview():
    white = Diffuse(reflectance=1.0)
    patch = Rectangle(
        name="patch", role="standard_patch", center=(0, 0, 0), u=(0.5, 0, 0), v=(0, 0.5, 0), material=white
    )
    # between the lamp and the patch, out of the camera's line of sight to the patch
    wall = Rectangle(name="wall", role="wall", center=(0, 0, 1.0), u=(0, 0.6, 0), v=(0.6, 0, 0), material=white)
    lamp = SphereLight(name="lamp", center=(0, 0, 2.0), radius=0.1, radiance=10.0)
    cam = Camera(origin=(3, 0, 3), target=(0, 0, 0), fov_deg=30, width=32, height=32)
    blocked = pv.render_preview(Scene(shapes=(patch, wall), lights=(lamp,), camera=cam))
    open_ = pv.render_preview(Scene(shapes=(patch,), lights=(lamp,), camera=cam))
    lit = open_.regions["patch"]["mean"]
    assert lit > 0.01
    assert blocked.regions["patch"]["mean"] < 1e-3 * lit


def test_uniform_environment_in_linear_float():
    """An open plane under a uniform environment shows rho*L to float32 precision, over eight decades.

    The preview writes linear float: there is no 8-bit step to bracket (the old
    pyrender path quantised to 0.6% per pixel).
    """
    plane = Rectangle(name="plane", center=(0, 0, 0), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.37))
    cam = Camera(origin=(0, 0, 3), target=(0, 0, 0), fov_deg=30, width=16, height=16)
    for L in (1e-4, 0.013, 0.05, 0.9, 1e4):
        p = pv.render_preview(Scene(shapes=(plane,), environment=UniformEnvironment(radiance=L), camera=cam))
        inner = interior(p.ids, 1) & (p.ids == 1)
        assert p.luminance.dtype == np.float32 and inner.sum() > 50
        err = np.abs(p.luminance[inner] / (0.37 * L) - 1).max()
        assert err <= 1e-6, (L, err)


@pytest.mark.slow
def test_room_preview_within_a_few_percent_of_the_reference(room_preview, failure_dir):
    """Interior region means of the 64x64 preview against the path tracer (its default Gaussian filter).

    Measured at 64x64 (2-pixel margins leave few pixels per region): walls -1.4%, floor -2.9%,
    mid_right -4.9%, patches +2.2 ± 1.3%, spheres +9.3 ± 0.3% (at 512x512, docs/bench: walls -0.02%,
    spheres -1.2%). The spheres' bound fails a preview without mirror reflections (-51%).
    """
    s, p = room_preview
    ref = em.render_reference(s, spp=256, batches=16, notice=lambda m: None)
    res = compare(s, ref, RenderResult(p.luminance), margin=2)
    bounds = (("walls", 6), ("floor", 6), ("back", 6), ("standard", 6), ("comparison", 6), ("spheres", 15))
    # six regions: Bonferroni gives z_threshold(6) = 4.31 SE, looser than the 3 SE this test has always used: kept
    k = min(z_threshold(len(bounds)), 3.0)
    with images_on_failure(failure_dir, ref, p, "preview"):
        for name, bound in bounds:
            r = res["regions"][name]
            assert abs(r["bias_pct"]) < bound + k * r["bias_se_pct"], (name, r)


def test_compare_known_bias_and_noise():
    """Synthetic reference batches and a test image 5% high: compare returns +5% and z near truth."""
    rng = np.random.default_rng(7)
    s = snyder2005(width=48, height=48)
    ids, _ = id_map(s)
    truth = np.where(ids > 0, 0.1 + 0.01 * (ids % 5), 0.0)
    B, sigma = 16, 0.02
    batches = truth[None] + rng.normal(0, sigma, size=(B, 48, 48))
    ref = RenderResult(batches.mean(axis=0), batches=batches)
    res = compare(s, ref, RenderResult(truth * 1.05), margin=1)
    w = res["regions"]["walls"]
    same = compare(s, ref, RenderResult(truth), margin=1)
    zs = [r["z"] for r in same["regions"].values() if r.get("z") is not None and r["kind"] == "object"]
    # z-checks: the walls' bias and the 15 regions' z: z_threshold(16) = 4.52 would be looser than the 4 SE and
    # 4.5 this test has always used: both kept
    z = z_threshold(1 + len(zs))
    assert w["bias_pct"] == pytest.approx(5.0, abs=min(z, 4.0) * w["bias_se_pct"])
    n = w["pixels"]
    assert w["ref_se"] == pytest.approx(sigma / math.sqrt(n * B), rel=0.5)
    assert np.abs(zs).max() < min(z, 4.5) and abs(np.mean(zs)) < 1.5  # unbiased test: z ~ N(0, 1)
    m = image_metrics(truth, truth * 1.03, ids > 0)
    assert m["within_2pct"] == 0.0 and m["within_5pct"] == 1.0
    assert m["rel_mse"] == pytest.approx(0.03**2, rel=1e-9)
    with pytest.raises(SceneError, match="sizes differ"):
        compare(s, ref, RenderResult(truth[:40]))


@pytest.mark.slow
def test_cli_preview_and_compare(tmp_path):
    r = run_cli("snyder2005", "-o", tmp_path / "s.json", "--width", "32", "--height", "32")
    assert r.returncode == 0, r.stderr
    r = run_cli("render", tmp_path / "s.json", "-o", tmp_path / "ref", "--spp", "16", "--batches", "4")
    assert r.returncode == 0, r.stderr
    r = run_cli("preview", tmp_path / "s.json", "-o", tmp_path / "prev")
    assert r.returncode == 0, r.stderr
    for f in ("prev.exr", "prev.png", "prev.ids.png", "prev.json"):
        assert (tmp_path / f).is_file()
    side = json.loads((tmp_path / "prev.json").read_text())
    assert side["renderer"] == "pyrender" and side["approximations"] and side["wall_s"] > 0
    r = run_cli(
        "compare", tmp_path / "ref.exr", tmp_path / "prev.exr", "--scene", tmp_path / "s.json", "-o", tmp_path / "cmp"
    )
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "cmp.json").read_text())
    assert res["regions"]["walls"]["se_from"] == {"ref": "batches", "test": "none"}
    assert res["ref"]["renderer"] == "mitsuba" and res["test"]["renderer"] == "pyrender"
    assert (tmp_path / "cmp.png").stat().st_size > 10000
    assert "walls" in r.stdout and "notice" not in r.stderr
    # mismatched sizes: exit 2, one line, nothing written
    r = run_cli("snyder2005", "-o", tmp_path / "s2.json", "--width", "16", "--height", "16")
    r = run_cli("preview", tmp_path / "s2.json", "-o", tmp_path / "small")
    r = run_cli(
        "compare", tmp_path / "ref.exr", tmp_path / "small.exr", "--scene", tmp_path / "s.json", "-o", tmp_path / "bad"
    )
    assert r.returncode == 2 and "sizes differ" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.glob("bad*"))


@pytest.mark.slow
def test_cli_preview_bake_cache(tmp_path):
    """The second preview of a scene reuses the bake (also at another size); any change of the scene misses."""
    cache = tmp_path / "cache"
    r = run_cli("snyder2005", "-o", tmp_path / "s.json", "--width", "32", "--height", "32", "--no-spheres")
    assert r.returncode == 0, r.stderr

    def preview(scene_file, out, *extra):
        r = run_cli("preview", scene_file, "-o", tmp_path / out, "--cache", cache, *extra)
        assert r.returncode == 0, r.stderr
        return json.loads((tmp_path / f"{out}.json").read_text())

    cold = preview(tmp_path / "s.json", "a")
    warm = preview(tmp_path / "s.json", "b", "--width", "48", "--height", "48")
    assert (cold["bake_cache"], warm["bake_cache"]) == ("miss", "hit")
    assert warm["bake_s"] < cold["bake_s"] / 5
    assert len(list(cache.glob("bake_*.npz"))) == 1
    scene = json.loads((tmp_path / "s.json").read_text())
    scene["environment"]["radiance"] = 0.06
    (tmp_path / "t.json").write_text(json.dumps(scene))
    assert preview(tmp_path / "t.json", "c")["bake_cache"] == "miss"
    assert len(list(cache.glob("bake_*.npz"))) == 2
    assert preview(tmp_path / "s.json", "d", "--no-cache")["bake_cache"] is None


def test_compare_finds_the_worst_check_cell():
    """One floor check 8% bright in an otherwise exact test image: compare names that cell, with its error bar."""
    from scene_ir.raycast import cell_map

    rng = np.random.default_rng(11)
    s = snyder2005(width=128, height=128)
    ids, cells = cell_map(s)
    truth = np.where(ids > 0, 0.05 + 0.002 * (cells % 7), 0.0)
    B, sigma = 16, 0.005
    batches = truth[None] + rng.normal(0, sigma, size=(B, *truth.shape))
    ref = RenderResult(batches.mean(axis=0), batches=batches)
    floor = [o.name for o in s.objects].index("floor") + 1
    # a floor check the camera sees large: the one with the most pixels
    seen = np.bincount(cells[ids == floor])
    target = int(np.argmax(seen))
    test = truth.copy()
    test[(ids == floor) & (cells == target)] *= 1.08
    res = compare(s, ref, RenderResult(test), margin=1)["cells"]
    exact = compare(s, ref, RenderResult(truth), margin=1)["cells"]
    # z-checks: the bright cell's bias and the worst of the exact image's 177 cells: z_threshold(178) = 5.00
    # would be looser than the 4 SE and 5 this test has always used: both kept
    z = z_threshold(1 + exact["count"])
    worst = res["worst"][0]
    cols = s.get("floor").material.grid.shape[1]
    assert (worst["object"], worst["row"], worst["col"]) == ("floor", target // cols, target % cols)
    assert worst["bias_pct"] == pytest.approx(8.0, abs=min(z, 4.0) * worst["bias_se_pct"])
    assert worst["z"] > 10
    assert abs(res["worst"][1]["bias_pct"]) < 3  # the next worst is noise
    assert res["count"] > 50 and res["within_3pct"] == pytest.approx(1 - 1 / res["count"])
    assert exact["within_3pct"] == 1.0 and abs(exact["worst"][0]["z"]) < min(z, 5.0)


@pytest.mark.slow
def test_room_with_point_and_directional_lights_bundles_and_compares(tmp_path, failure_dir):
    """The default room plus a point light and a directional light: both tiers render, the bundles' sidecars
    list the lights with 0 pixels, compare runs, and the walls agree within the bake's few percent."""
    from scene_ir import DirectionalLight, PointLight, replace
    from scene_ir.bundle import bundle_paths, read_bundle, write_bundle

    s = snyder2005(width=32, height=32)
    extra = (
        PointLight(name="bulb", position=(0.0, 1.5, -5.0), intensity=2.0),
        DirectionalLight(name="sun", direction=(0.2, -1.0, -0.4), irradiance=0.5),  # the roof shades the room
    )
    s = replace(s, lights=s.lights + extra)
    ref = em.render_reference(s, spp=64, batches=8, notice=lambda m: None)
    prev = pv.render_preview(s)
    items = {a["item"] for a in prev.approximations}
    assert {"point and directional lights (direct)", "point and directional lights (interreflection)"} <= items
    for name, r in (("ref", ref), ("prev", prev)):
        write_bundle(bundle_paths(tmp_path / name, error_bars=r.batches is not None), r, s)
    side = json.loads((tmp_path / "prev.json").read_text())
    assert side["regions"]["bulb"]["pixels"] == 0 and side["regions"]["sun"]["pixels"] == 0
    assert side["ids_legend"][str(len(s.objects))] == {"name": "sun", "role": "light", "type": "directional_light"}
    res = compare(s, read_bundle(tmp_path / "ref.exr"), read_bundle(tmp_path / "prev.exr"), margin=2)
    assert res["regions"]["bulb"] == {"kind": "object", "role": "light", "pixels": 0}
    w = res["regions"]["walls"]
    # one check: z_threshold(1) = 3.89 SE would be looser than the 3 SE this test has always used: kept
    with images_on_failure(failure_dir, ref, prev, "preview"):
        assert abs(w["bias_pct"]) < 6 + min(z_threshold(1), 3.0) * w["bias_se_pct"], w
