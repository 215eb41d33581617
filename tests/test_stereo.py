"""Binocular (stereo) pairs: each eye's off-axis camera in every tier, disparity from the id maps, the CLI.

The eyes of a rig (interocular e, screen distance Z) are parallel cameras at ∓e/2 whose windows are shifted
by ±e/(4·Z·tan(fov_x/2)) of the width (``Camera.shift_x``, Mitsuba's ``principal_point_offset_x``). A point
at distance d then has the disparity (right minus left) e·(1/Z − 1/d)·(W/2)/tan(fov_x/2) pixels.
"""

from __future__ import annotations

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, SceneError, StereoRig, UniformEnvironment, replace
from scene_ir.raycast import id_map, project
from scene_ir.stats import interior
from scene_ir.views import eye_scene
from tests.helpers import images_on_failure, slow_except


def quiet(msg: str) -> None:
    """A notice sink that drops everything."""


def patch_scene(size: int = 64, rig: StereoRig | None = None) -> Scene:
    """A white 0.3 × 0.3 patch 2.5 in front of the camera, over a black wall at 3; uniform environment 1.

    The patch faces the camera and sees the environment over its whole hemisphere, so its radiance is 1; the
    wall (reflectance 0) is black. The patch sits off-centre (x = 0.1, y = 0.05) so that a sign error in
    either axis moves it.
    """
    return Scene(
        shapes=(
            Rectangle(
                name="wall", role="wall", center=(0, 0, 0), u=(4, 0, 0), v=(0, 4, 0), material=Diffuse(reflectance=0.0)
            ),
            Rectangle(
                name="patch",
                role="standard_patch",
                center=(0.1, 0.05, 0.5),
                u=(0.15, 0, 0),
                v=(0, 0.15, 0),
                material=Diffuse(reflectance=1.0),
            ),
        ),
        environment=UniformEnvironment(radiance=1.0),
        camera=Camera(
            origin=(0, 0, 3),
            target=(0, 0, 0),
            fov_deg=50,
            width=size,
            height=size,
            stereo=rig or StereoRig(interocular=0.4, screen_distance=2.0),
        ),
    )


def sample_centroid(scene: Scene, name: str, kx: int = 64, ky: int = 1) -> tuple[float, float]:
    """(x, y) centroid in pixels of object ``name``'s image, from id maps supersampled kx × ky per pixel.

    ``ky`` rows per pixel come from an id map ky times the size; the ``kx // ky`` further columns from that many
    id maps whose windows are shifted by a fraction of a (fine) pixel through ``shift_x``. The centroid of the
    samples' own positions (not of the pixel centres weighted by coverage, which is biased at edges by up to
    f(1 − f)/2 px per edge) puts each vertical edge within 1/(2·kx) px.
    """
    cam = scene.camera
    idx = [o.name for o in scene.objects].index(name) + 1
    m = max(1, kx // ky)
    sx = sy = n = 0.0
    for j in range(m):
        delta = (j + 0.5) / m - 0.5  # fine pixels
        fine = replace(
            cam, width=cam.width * ky, height=cam.height * ky, shift_x=cam.shift_x + delta / (ky * cam.width)
        )
        rows, cols = np.nonzero(id_map(scene, fine)[0] == idx)
        sx += float(((cols + 0.5 + delta) / ky).sum())
        sy += float(((rows + 0.5) / ky).sum())
        n += len(rows)
    return sx / n, sy / n


# --------------------------------------------------------------------------- step 1: every tier honours shift_x


def test_mitsuba_sensor_has_the_principal_point_offset():
    s = patch_scene()
    left, right = (em.to_mitsuba_dict(eye_scene(s, eye))["sensor"] for eye in ("left", "right"))
    assert left["principal_point_offset_x"] == s.camera.eye("left").shift_x > 0
    assert right["principal_point_offset_x"] == s.camera.eye("right").shift_x < 0
    mono = replace(s, camera=replace(s.camera, stereo=None))
    assert "principal_point_offset_x" not in em.to_mitsuba_dict(mono)["sensor"]  # mono dicts as before


def test_xml_keeps_the_principal_point_offset(tmp_path):
    es = eye_scene(patch_scene(), "left")
    em.write_xml(es, tmp_path / "eye.xml")
    text = (tmp_path / "eye.xml").read_text()
    assert 'name="principal_point_offset_x"' in text
    mi = em._import_mitsuba()[0]
    with em.variant_scope(em.resolve_variant("auto")):
        loaded = mi.load_file(str(tmp_path / "eye.xml"))
    assert loaded.sensors()[0] is not None


@pytest.mark.parametrize("eye", ["left", "right"])
def test_mitsuba_eye_lands_where_the_id_map_says(eye, failure_dir):
    """A 64² box-filtered render (4 × 4 spp) of one eye: the bright patch covers the pixels the id map gives it.

    With a box filter a pixel's expected value is the fraction of it the patch covers (radiance 1 on black),
    so the luminance centroid is the coverage centroid, here within 0.1 px of the id map's 64-sample centroid
    (the window shift moves the patch by shift_x·W = 6.9 px, so a wrong sign is off by 13.7 px).
    """
    es = eye_scene(patch_scene(), eye)
    r = em.render_reference(es, spp=16, batches=4, rfilter="box", notice=quiet)
    lum = r.luminance.astype(np.float64)
    yy, xx = np.mgrid[: lum.shape[0], : lum.shape[1]] + 0.5
    cx, cy = (lum * xx).sum() / lum.sum(), (lum * yy).sum() / lum.sum()
    want = sample_centroid(es, "patch", kx=64, ky=8)
    ids, _ = id_map(es)
    with images_on_failure(failure_dir, (ids == 2).astype(np.float32), r, f"mitsuba_{eye}"):
        assert abs(cx - want[0]) < 0.1 and abs(cy - want[1]) < 0.1, ((cx, cy), want)
        core = interior(ids, 1)  # pixels whose whole footprint is one object
        assert lum[core & (ids == 2)].min() > 0.5 and lum[core & (ids == 1)].max() == 0.0
        assert ((lum > 0.5) != (ids == 2))[core].sum() == 0  # bright exactly where the id map says


@pytest.mark.parametrize("eye", ["left", "right"])
def test_preview_id_pass_matches_the_eye_id_map(eye):
    es = eye_scene(patch_scene(), eye)
    p = pv.render_preview(es, notice=quiet)
    ids, _ = id_map(es)
    assert np.array_equal(p.ids, ids)
    centred = replace(es, camera=replace(es.camera, shift_x=0.0))
    assert not np.array_equal(ids, id_map(centred)[0])  # the shift matters at this size


def test_reframing_keeps_the_shift_and_scales_the_rig():
    from scene_ir.frame import transform

    s = patch_scene()
    t = transform(s, (1.0, 2.0, 3.0), 0.25)
    assert t.camera.shift_x == s.camera.shift_x
    assert t.camera.stereo == StereoRig(interocular=0.1, screen_distance=0.5)
    for eye in ("left", "right"):
        a, b = s.camera.eye(eye), t.camera.eye(eye)
        assert b.shift_x == pytest.approx(a.shift_x, rel=1e-15)
        np.testing.assert_allclose(b.origin, (np.subtract(a.origin, (1.0, 2.0, 3.0))) * 0.25, atol=1e-15)


def test_project_and_rays_agree_for_an_eye():
    es = eye_scene(patch_scene(), "right")
    from scene_ir.raycast import camera_rays

    o, d = camera_rays(es.camera)
    pts = o + 2.0 * d[::7, ::5].reshape(-1, 3)
    px = project(es.camera, pts)
    rows, cols = np.mgrid[0:64:7, 0:64:5]
    np.testing.assert_allclose(px[:, 0], cols.reshape(-1) + 0.5, atol=1e-9)
    np.testing.assert_allclose(px[:, 1], rows.reshape(-1) + 0.5, atol=1e-9)


# --------------------------------------------------------------------------- step 2: the builder and its options


def test_snyder2005_rig_both_or_neither():
    from scene_ir import SceneError, snyder2005

    s = snyder2005(width=32, height=32, interocular=0.065, screen_distance=6.0)
    assert s.camera.stereo == StereoRig(interocular=0.065, screen_distance=6.0)
    assert snyder2005(width=32, height=32).camera.stereo is None
    for kw in ({"interocular": 0.065}, {"screen_distance": 6.0}):
        with pytest.raises(SceneError, match="needs both interocular and screen_distance"):
            snyder2005(**kw)


@pytest.mark.parametrize(
    ("rig", "message"),
    [
        ({"interocular": 0.0, "screen_distance": 6.0}, "interocular must be > 0"),
        ({"interocular": -0.1, "screen_distance": 6.0}, "interocular must be > 0"),
        ({"interocular": 0.065, "screen_distance": 0.0}, "screen_distance must be > 0"),
        ({"interocular": float("nan"), "screen_distance": 6.0}, "interocular"),
        ({"interocular": 0.065, "screen_distance": float("inf")}, "screen_distance"),
    ],
)
def test_rig_validation_errors(rig, message):
    from scene_ir import SceneError, snyder2005

    with pytest.raises(SceneError, match=message) as exc:
        snyder2005(**rig)
    assert "\n" not in str(exc.value) and "stereo rig" in str(exc.value)


def test_rig_in_a_scene_file_is_validated(tmp_path):
    import json

    from scene_ir import dumps, load, snyder2005
    from scene_ir.errors import SceneError

    data = json.loads(dumps(snyder2005(width=32, height=32, interocular=0.065, screen_distance=6.0)))
    assert data["camera"]["stereo"] == {"interocular": 0.065, "screen_distance": 6.0}
    data["camera"]["stereo"]["screen_distance"] = -6.0
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(SceneError, match="screen_distance must be > 0"):
        load(tmp_path / "bad.json")


def test_cli_snyder2005_stereo_options(tmp_path):
    from scene_ir import load, snyder2005
    from tests.helpers import run_cli

    r = run_cli("snyder2005", "-o", tmp_path / "s.json", "--interocular", "0.065", "--screen-distance", "6")
    assert r.returncode == 0, r.stderr
    assert load(tmp_path / "s.json") == snyder2005(interocular=0.065, screen_distance=6.0)
    assert "stereo pair: interocular 0.065, screen distance 6" in r.stdout
    r = run_cli("snyder2005", "-o", tmp_path / "t.json", "--interocular", "0.065")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "screen_distance" in r.stderr
    r = run_cli("snyder2005", "-o", tmp_path / "t.json", "--interocular", "0", "--screen-distance", "6")
    assert r.returncode == 2 and "stereo rig: interocular must be > 0" in r.stderr
    assert not (tmp_path / "t.json").exists()


# --------------------------------------------------------------------------- step 3: one bundle per eye


BUNDLE = ["{p}.batches.exr", "{p}.exr", "{p}.ids.png", "{p}.json", "{p}.png", "{p}.se.exr"]


def _stereo_room_file(path, size=48, spp=16):
    from tests.helpers import run_cli

    r = run_cli(
        "snyder2005", "-o", path, "--width", size, "--height", size, "--spp", spp,
        "--interocular", "0.3", "--screen-distance", "6",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return path


@pytest.fixture(scope="module")
def stereo_cli(tmp_path_factory):
    """A 48² stereo room rendered by the CLI (16 spp in 4 batches, seed 7)."""
    from tests.helpers import run_cli

    d = tmp_path_factory.mktemp("stereo_cli")
    _stereo_room_file(d / "s.json")
    r = run_cli("render", d / "s.json", "-o", d / "out" / "ref", "--seed", "7", "--batches", "4", "--quiet")
    assert r.returncode == 0, r.stderr
    return d, r


def test_cli_render_writes_one_full_bundle_per_eye(stereo_cli):
    import json

    import imageio.v3 as iio

    from scene_ir import load
    from scene_ir.images import read_exr, read_exr_channels
    from scene_ir.scenefile import scene_hash

    d, r = stereo_cli
    out = d / "out"
    names = sorted(f.format(p=f"ref.{eye}") for eye in ("left", "right") for f in BUNDLE)
    assert sorted(p.name for p in out.glob("ref*")) == names
    pair = load(d / "s.json")
    pair = replace(pair, render=replace(pair.render, seed=7))  # what was rendered: the file with --seed 7
    for eye in ("left", "right"):
        es = eye_scene(pair, eye)
        side = json.loads((out / f"ref.{eye}.json").read_text())
        assert side["eye"] == eye
        assert side["stereo"] == {
            "interocular": 0.3,
            "screen_distance": 6.0,
            "shift_x": pair.camera.eye(eye).shift_x,
            "pair_scene_sha256": scene_hash(pair),
        }
        assert side["scene_sha256"] == scene_hash(es)
        # the one seed scheme, the same base seed for both eyes
        assert side["spp"] == 16 and side["seeds"] == [7 * 100_003 + b for b in range(4)]
        ids = iio.imread(out / f"ref.{eye}.ids.png")
        assert np.array_equal(ids, id_map(es)[0])  # regions of the eye, not of the midpoint camera
        lum, se = read_exr(out / f"ref.{eye}.exr"), read_exr(out / f"ref.{eye}.se.exr")
        batches = read_exr_channels(out / f"ref.{eye}.batches.exr")
        assert sorted(batches) == ["B0", "B1", "B2", "B3"] and np.isfinite(lum).all() and (se >= 0).all()
        np.testing.assert_allclose(np.mean(list(batches.values()), axis=0), lum, rtol=1e-6, atol=1e-7)
        std = side["regions"]["standard"]
        assert std["pixels"] > 0 and std["se"] > 0
        k = es.objects.index(es.get("standard")) + 1
        assert np.mean(lum[ids == k]) == pytest.approx(std["mean"], rel=1e-5)
    # the eyes differ: the partition edges move between them (3.1 px for the standard patch at d = 11)
    ids_l, ids_r = (iio.imread(out / f"ref.{eye}.ids.png") for eye in ("left", "right"))
    assert not np.array_equal(ids_l, ids_r)
    assert r.stdout.count("rendered snyder2005 (left eye)") == 1 and r.stdout.count("(right eye)") == 1
    assert r.stdout.count("(standard_patch)") == 2


@pytest.mark.slow
def test_cli_preview_writes_both_eyes_and_compare_works_per_eye(stereo_cli, tmp_path):
    """Slow: the preview bakes the room's light (about 9 s on 2 cores) before drawing both eyes."""
    import json

    import imageio.v3 as iio

    from scene_ir import load
    from tests.helpers import run_cli

    d, _ = stereo_cli
    out = d / "out"
    p = run_cli("preview", d / "s.json", "-o", out / "prev")
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("previewed snyder2005 (left eye)") == 1 and "(right eye)" in p.stdout
    assert sorted(x.name for x in out.glob("prev*")) == sorted(
        f"prev.{eye}{ext}" for eye in ("left", "right") for ext in (".exr", ".ids.png", ".json", ".png")
    )
    pair = load(d / "s.json")
    for eye in ("left", "right"):
        side = json.loads((out / f"prev.{eye}.json").read_text())
        assert side["eye"] == eye and side["renderer"] == "pyrender"
        ids = iio.imread(out / f"prev.{eye}.ids.png")
        assert (ids == id_map(eye_scene(pair, eye))[0]).mean() > 0.98  # the raster's ids, aliased at edges
        r = run_cli(
            "compare", out / f"ref.{eye}.exr", out / f"prev.{eye}.exr", "--scene", d / "s.json",
            "-o", tmp_path / f"cmp_{eye}",
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert f"({eye} eye)" in r.stdout and "notice" not in r.stderr  # the eye's scene hash matches
        res = json.loads((tmp_path / f"cmp_{eye}.json").read_text())
        assert res["eye"] == eye and res["regions"]["walls"]["se_from"] == {"ref": "batches", "test": "none"}
    # --eye agrees with the sidecars, or is refused; bundles of two eyes are refused; nothing is written
    cases = [
        ((out / "ref.left.exr", out / "prev.right.exr"), (), "the two bundles are of different eyes"),
        ((out / "ref.left.exr", out / "prev.left.exr"), ("--eye", "right"), "right eye asked for"),
        ((out / "ref.left.exr", out / "prev.left.exr"), ("--eye", "middle"), "invalid choice"),
    ]
    for (a, b), extra, message in cases:
        r = run_cli("compare", a, b, "--scene", d / "s.json", "-o", tmp_path / "bad", *extra)
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = run_cli(
        "compare", out / "ref.left.exr", out / "prev.left.exr", "--scene", d / "s.json", "-o", tmp_path / "e",
        "--eye", "left",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert not list(tmp_path.glob("bad*"))


def test_compare_view_resolution():
    from scene_ir import SceneError, snyder2005
    from scene_ir_app.eyes import compare_view

    pair = snyder2005(width=16, height=16, interocular=0.065, screen_distance=6.0)
    mono = snyder2005(width=16, height=16)
    assert compare_view(pair, {"a": {"eye": "left"}, "b": {}}, None)[0] == "left"
    assert compare_view(pair, {"a": {}, "b": {}}, "right")[1] == eye_scene(pair, "right")
    assert compare_view(mono, {"a": {}, "b": {}}, None) == (None, mono)
    for scene, metas, flag, message in (
        (pair, {"a": {}, "b": {}}, None, "give --eye left|right"),
        (pair, {"a": {"eye": "left"}, "b": {"eye": "right"}}, None, "different eyes"),
        (pair, {"a": {"eye": "left"}, "b": {}}, "right", "right eye asked for, but a is the left eye"),
        (mono, {"a": {"eye": "left"}, "b": {}}, None, "has a single camera"),
        (mono, {"a": {}, "b": {}}, "left", "has a single camera"),
    ):
        with pytest.raises(SceneError, match=message):
            compare_view(scene, metas, flag)


@pytest.mark.slow
@pytest.mark.parametrize(
    "options",
    [("--target-se", "0.05", "--batches", "4"), ("--denoise", "--spp", "8"), ("--comparison-response", "--spp", "8")],
    ids=["target-se", "denoise", "comparison-response"],
)
def test_cli_render_options_per_eye(tmp_path, options):
    """Every render option writes its full bundle per eye (48², a few spp; each eye a separate CLI render)."""
    import json

    from tests.helpers import run_cli

    _stereo_room_file(tmp_path / "s.json", size=32)
    r = run_cli("render", tmp_path / "s.json", "-o", tmp_path / "ref", "--quiet", *options)
    assert r.returncode == 0, r.stderr
    for eye in ("left", "right"):
        side = json.loads((tmp_path / f"ref.{eye}.json").read_text())
        assert side["eye"] == eye
        files = {tmp_path / name for name in side["files"].values()}
        assert all(f.is_file() for f in files)
        if "--denoise" in options:
            assert side["denoised"] is True and not (tmp_path / f"ref.{eye}.se.exr").exists()
        if "--target-se" in options:
            assert side["achieved_patch_rel_se"] <= 0.05
        if "--comparison-response" in options:
            assert (tmp_path / f"ref.{eye}.response.exr").is_file()
            assert (tmp_path / f"ref.{eye}.response.batches.exr").is_file()
            c = run_cli("comparison", tmp_path / f"ref.{eye}", "--albedo", "0.5", "-o", tmp_path / f"a50_{eye}")
            assert c.returncode == 0, c.stderr
    assert not (tmp_path / "ref.exr").exists()


def test_cli_mono_render_keeps_its_file_names(tmp_path):
    import json

    from tests.helpers import run_cli

    r = run_cli("snyder2005", "-o", tmp_path / "m.json", "--width", "16", "--height", "16")
    assert r.returncode == 0, r.stderr
    r = run_cli("render", tmp_path / "m.json", "-o", tmp_path / "ref", "--spp", "4", "--batches", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.glob("ref*")) == sorted(f.format(p="ref") for f in BUNDLE)
    side = json.loads((tmp_path / "ref.json").read_text())
    assert "eye" not in side and "stereo" not in side and "(left eye)" not in r.stdout


@pytest.fixture(scope="module")
def stereo_room():
    from scene_ir import snyder2005

    return snyder2005(width=64, height=64, spp=64, interocular=0.3, screen_distance=6.0)


@pytest.mark.parametrize("eye", ["left", "right"])
def test_each_eye_renders_with_every_visible_region(stereo_room, eye):
    """tests/test_mitsuba.py's room check, per eye: every visible object has pixels, a mean and an SE."""
    import math

    es = eye_scene(stereo_room, eye)
    r = em.render_reference(es, spp=32, batches=4, notice=quiet)
    assert np.isfinite(r.luminance).all() and (r.luminance >= 0).all()
    ids, _ = id_map(es)
    assert np.array_equal(r.ids, ids)
    visible = {es.objects[k - 1].name for k in np.unique(ids) if k}
    for name in visible:
        reg = r.regions[name]
        assert reg["pixels"] == int((ids == es.objects.index(es.get(name)) + 1).sum())
        assert reg["pixels"] > 0 and math.isfinite(reg["mean"]) and reg["se"] is not None
    std, comp = r.regions["standard"], r.regions["comparison"]
    assert std["mean"] > 5 * comp["mean"] > 0
    assert r.stderr is not None and (r.stderr > 0).mean() > 0.5


@pytest.mark.slow
@pytest.mark.parametrize("eye", ["left", "right"])
def test_each_eye_preview_within_a_few_percent_of_the_reference(stereo_room, eye, failure_dir):
    """tests/test_preview_compare.py's preview-vs-reference bounds, per eye (64², 256 spp in 16 batches).

    Slow: a 256-spp reference and the light bake per test.
    """
    from scene_ir.compare import compare
    from scene_ir.result import RenderResult
    from tests.helpers import z_threshold

    es = eye_scene(stereo_room, eye)
    p = pv.render_preview(es, notice=quiet)
    ref = em.render_reference(es, spp=256, batches=16, notice=quiet)
    res = compare(es, ref, RenderResult(p.luminance), margin=2)
    bounds = (("walls", 6), ("floor", 6), ("back", 6), ("standard", 6), ("comparison", 6), ("spheres", 15))
    k = min(z_threshold(len(bounds)), 3.0)  # as the single-camera test
    with images_on_failure(failure_dir, ref, p, f"preview_{eye}"):
        for name, bound in bounds:
            r = res["regions"][name]
            assert abs(r["bias_pct"]) < bound + k * r["bias_se_pct"], (name, r)


# --------------------------------------------------------------------------- step 4: USD and glTF


def _pair(size=(96, 64)):
    from scene_ir import snyder2005

    return snyder2005(width=size[0], height=size[1], interocular=0.3, screen_distance=6.0)


def _points(n=50):
    return np.random.default_rng(5).uniform((-2.4, -2.4, -9.9), (2.4, 2.4, -1.0), size=(n, 3))


def test_usd_eye_cameras_project_like_the_eyes(tmp_path):
    """UsdGeom's own frustum of each eye camera puts points on the pixels ``project(eye)`` gives (float32 apertures).

    A wrong sign of horizontalApertureOffset would be off by 2·|shift_x|·W = 5.8 px at 96 px wide.
    """
    from pxr import Gf, Usd, UsdGeom

    from exporters import usd

    pair = _pair()
    q = tmp_path / "pair.usda"
    approx = usd.write(pair, q)
    stage = Usd.Stage.Open(str(q))
    pts = _points()
    for path, cam in (("/World/camera", pair.camera),) + tuple(
        (f"/World/camera_{eye}", pair.camera.eye(eye)) for eye in ("left", "right")
    ):
        prim = stage.GetPrimAtPath(path)
        fr = UsdGeom.Camera(prim).GetCamera(Usd.TimeCode.Default()).frustum
        m = fr.ComputeViewMatrix() * fr.ComputeProjectionMatrix()
        got = []
        for x in pts:
            v = m.Transform(Gf.Vec3d(*x))
            got.append(((v[0] + 1) / 2 * cam.width, (1 - v[1]) / 2 * cam.height))
        np.testing.assert_allclose(np.array(got), project(cam, pts), atol=2e-3, err_msg=path)
    assert stage.GetPrimAtPath("/World/camera_left").GetCustomDataByKey("scene_ir:eye") == "left"
    off = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera_right")).GetHorizontalApertureOffsetAttr().Get()
    ha = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera_right")).GetHorizontalApertureAttr().Get()
    assert off / ha == pytest.approx(pair.camera.eye("right").shift_x, rel=1e-6)
    assert not UsdGeom.Camera(stage.GetPrimAtPath("/World/camera")).GetHorizontalApertureOffsetAttr().HasAuthoredValue()
    assert [a.key for a in approx].count("camera") == 1 and "camera_left" in approx[1].approximation
    assert usd.validate(stage) == []


@pytest.mark.parametrize("ext", [".usda", ".glb"])
def test_stereo_file_round_trips_with_its_rig(tmp_path, ext):
    """scene-ir's own USD and glTF files of a stereo pair read back as the same IR, the rig exactly."""
    import exporters
    from tests.helpers import assert_scene_close

    pair = _pair()
    p = tmp_path / f"pair{ext}"
    exporters.export(pair, p)
    back, rep = exporters.import_scene(p, report=True)
    assert back.camera.stereo == pair.camera.stereo  # exact: from the scene-ir record
    assert back.camera.shift_x == 0.0
    assert_scene_close(pair, back)
    for eye in ("left", "right"):
        assert_scene_close(eye_scene(pair, eye), eye_scene(back, eye))
    texts = [ln.text() for ln in rep.lines]
    assert sum("eye of the stereo pair" in t for t in texts) == 2, texts
    assert not any(ln.status in ("ignored", "refused") and "camera" in ln.source for ln in rep.lines), texts


def test_gltf_writes_both_eyes_poses_and_records_the_shift(tmp_path):
    from exporters import gltf
    from scene_ir.geometry import camera_matrix
    from tests.helpers import mat4_from_gltf, validate_gltf

    pair = _pair()
    doc, _ = gltf.to_gltf(pair)
    nodes = {n.get("name"): n for n in doc["nodes"] if "camera" in n}
    assert sorted(nodes) == ["camera", "camera_left", "camera_right"]
    for eye in ("left", "right"):
        e = pair.camera.eye(eye)
        np.testing.assert_allclose(mat4_from_gltf(nodes[f"camera_{eye}"]), camera_matrix(e), atol=1e-7)
        assert nodes[f"camera_{eye}"]["extras"]["scene_ir"] == {"eye": eye, "shift_x": e.shift_x}
    record = doc["extras"]["scene_ir"]
    assert record["camera"]["stereo"] == {"interocular": 0.3, "screen_distance": 6.0}
    items = [a["item"] for a in record["approximations"]]
    assert "stereo pair" in items and "camera window shift" not in items
    approx = gltf.write(pair, tmp_path / "pair.glb")
    (st,) = [a for a in approx if a.key == "stereo-off-axis"]
    assert "symmetric" in st.approximation and "2.9 px" in st.error  # |shift_x|·W = 0.0302 · 96
    (report,) = validate_gltf([tmp_path / "pair.glb"])
    assert (report["issues"]["numErrors"], report["issues"]["numWarnings"]) == (0, 0)


def test_a_single_shifted_camera_in_usd_and_gltf(tmp_path):
    """A camera with shift_x and no rig: USD holds it (and the reader reads the file's offset); glTF records it."""
    from pxr import Sdf, Usd, UsdGeom

    from exporters import gltf, usd
    from scene_ir import snyder2005

    base = snyder2005(width=64, height=48)
    shifted = replace(base, camera=replace(base.camera, shift_x=0.1))
    q = tmp_path / "s.usda"
    usd.write(shifted, q)
    assert usd.read(q).camera.shift_x == pytest.approx(0.1, rel=1e-6)
    stage = Usd.Stage.Open(str(q))
    ucam = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera"))
    ucam.GetHorizontalApertureOffsetAttr().Set(0.25 * ucam.GetHorizontalApertureAttr().Get())
    stage.GetRootLayer().Save()
    assert usd.read(q).camera.shift_x == pytest.approx(0.25, rel=1e-6)  # the file's offset, not the record's
    ucam.CreateVerticalApertureOffsetAttr(1.0)
    stage.GetRootLayer().Save()
    with pytest.raises(SceneError, match="vertical aperture offset"):
        usd.read(q)
    assert Sdf is not None
    approx = gltf.write(shifted, tmp_path / "s.glb")
    assert [a.key for a in approx].count("camera-off-axis") == 1
    assert gltf.read(tmp_path / "s.glb").camera.shift_x == 0.1  # from the record: glTF cameras have no shift


def test_cli_export_prints_the_stereo_approximation(tmp_path):
    from scene_ir import save
    from tests.helpers import run_cli

    save(_pair((32, 32)), tmp_path / "s.json")
    r = run_cli("export", tmp_path / "s.json", "-o", tmp_path / "s.glb")
    assert r.returncode == 0, r.stderr
    assert "stereo pair: each eye's pose as a camera node" in r.stdout
    r = run_cli("import", tmp_path / "s.glb", "-o", tmp_path / "back.json")
    assert r.returncode == 0, r.stderr
    from scene_ir import load

    assert load(tmp_path / "back.json").camera.stereo == StereoRig(interocular=0.3, screen_distance=6.0)


# --------------------------------------------------------------------------- step 5: disparity from the id maps


def _formula(e: float, z: float, d: float, width: int, fov_x_deg: float) -> float:
    """Disparity (right minus left, pixels) of a point at distance d: e·(1/Z − 1/d)·(W/2)/tan(fov_x/2)."""
    return e * (1 / z - 1 / d) * (width / 2) / np.tan(np.radians(fov_x_deg) / 2)


DISPARITY_CASES = [((64, 64), 0.3, 6.0), ((64, 64), 0.065, 6.0), ((64, 64), 0.065, 3.0), ((96, 64), 0.3, 6.0)]
DISPARITY_CASES += [((64, 64), 0.3, 11.0)]


@pytest.mark.parametrize(
    ("size", "e", "z"),  # test-fast: one pair off and one on the screen plane; make test: all (3 s each)
    slow_except(DISPARITY_CASES, [((64, 64), 0.3, 6.0), ((64, 64), 0.3, 11.0)], unpack=True),
)
def test_disparity_from_the_id_maps(size, e, z):
    """The room's two fronto-parallel patches (standard at d = 11, comparison at d = 7.49; no spheres, so nothing
    hides part of one eye's view) have the disparity of the formula within 0.05 px, and no vertical disparity.

    Centroids from 64 samples per pixel across (4 per pixel for the rows): each vertical edge lies within
    1/128 px, so a centroid within 1/128 px and a disparity within 1/64 px = 0.016 px (measured: at most
    0.0102 px). Z = 11 puts the standard patch on the screen plane: zero disparity.
    """
    from scene_ir import snyder2005

    room = snyder2005(width=size[0], height=size[1], spheres=False, interocular=e, screen_distance=z)
    left, right = eye_scene(room, "left"), eye_scene(room, "right")
    fov = room.camera.fov_x_deg
    for name, d in (("standard", 11.0), ("comparison", 7.49)):
        (xl, yl), (xr, yr) = (sample_centroid(s, name, kx=64, ky=4) for s in (left, right))
        want = _formula(e, z, d, size[0], fov)
        assert abs((xr - xl) - want) < 0.05, (name, xr - xl, want)
        assert abs(yr - yl) <= 1e-9, (name, yr - yl)  # the eyes' rows are the same rays
        if d == z:
            assert abs(xr - xl) <= 1e-9, (name, xr - xl)  # the screen plane: zero disparity


def test_disparity_of_projected_points_and_no_vertical_disparity():
    """``project`` of points at many depths in both eyes: the formula to 1e-9 px, rows equal to 1e-9 px."""
    rig = StereoRig(interocular=0.065, screen_distance=6.0)
    cam = Camera(origin=(0.2, -0.1, 2.5), target=(0.5, 0.3, -10), fov_deg=45, width=512, height=384, stereo=rig)
    _, up, fwd = cam.basis()
    rng = np.random.default_rng(11)
    d = rng.uniform(1.0, 40.0, 200)
    lateral = rng.uniform(-0.3, 0.3, (200, 2))
    right_axis = cam.basis()[0]
    pts = np.asarray(cam.origin) + d[:, None] * fwd + lateral[:, :1] * d[:, None] * right_axis
    pts += lateral[:, 1:] * d[:, None] * up
    pl, pr = project(cam.eye("left"), pts), project(cam.eye("right"), pts)
    want = _formula(0.065, 6.0, d, 512, cam.fov_x_deg)
    np.testing.assert_allclose(pr[:, 0] - pl[:, 0], want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pr[:, 1] - pl[:, 1], 0.0, rtol=0, atol=1e-9)
    on_screen = np.asarray(cam.origin) + 6.0 * fwd + np.outer(rng.uniform(-1, 1, 20), right_axis)
    np.testing.assert_allclose(project(cam.eye("right"), on_screen), project(cam.eye("left"), on_screen), atol=1e-9)
