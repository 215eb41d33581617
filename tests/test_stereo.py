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
from scene_ir import Camera, Diffuse, Rectangle, Scene, StereoRig, UniformEnvironment, replace
from scene_ir.raycast import id_map, project
from scene_ir.stats import interior
from scene_ir.views import eye_scene
from tests.helpers import images_on_failure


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
    (the window shift moves the patch by 2·shift_x·W = 13.7 px, so a wrong sign is off by 27 px).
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
