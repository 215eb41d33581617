"""The viewer's stereo pairs (#19): off-axis eyes, display modes, per-eye read-out and snapshots.

The 64² room with a rig of interocular 0.3 and screen distance 6 (disparity about 2 px on the back
wall). Each eye's frame is compared with the mono viewer of that eye's scene (exactly: the same page,
camera and bake) and with the bake looked up at that eye's pixels by the IR's ray caster
(``scene_ir.bake.radiance_image``), which also stands in as each eye's "reference" for the read-out.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from scene_ir import replace, scenefile
from scene_ir.bake import cached_bake, radiance_image
from scene_ir.bundle import read_bundle
from scene_ir.ir import StereoRig
from scene_ir.raycast import id_map
from scene_ir.result import RenderResult
from scene_ir.stats import interior
from scene_ir.views import eye_scene
from scene_ir_app import view
from tests.helpers import run_cli

EYES = ("left", "right")
SE = 0.001  # the stand-in references' per-pixel "standard error", shown by the read-out


def _need_browser() -> None:
    assert view.chromium_path(), "no Chromium: tools/setup.sh installs Debian's chromium when run as root"
    assert (view.NODE_TOOLS / "node_modules" / "playwright-core").is_dir(), "run tools/setup.sh (npm ci)"


def stereo_of(scene):
    return replace(scene, camera=replace(scene.camera, stereo=StereoRig(interocular=0.3, screen_distance=6.0)))


def _shot(scene, b, reference=None, query=""):
    server, _ = view.serve_in_thread(view.site_files(scene, b, reference))
    try:
        return view.snapshot(view.url_of(server) + query, frames=1)
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def stereo(small_room):
    """The rig scene, its bake, each eye's bake image (as the reference) and the snapshots needed."""
    _need_browser()
    scene = stereo_of(small_room)
    b, _ = cached_bake(small_room, os.environ["SCENE_IR_CACHE"])  # the rig changes no light: same bake
    baked = {e: radiance_image(b, eye_scene(scene, e)) for e in EYES}
    refs = {
        e: RenderResult(lum, ids, stderr=np.full(lum.shape, SE, np.float32), name=f"bake-{e}")
        for e, (lum, ids) in baked.items()
    }
    rep = _shot(scene, b, refs)
    assert rep["error"] is None and rep["console"] == [], (rep["error"], rep["console"])
    mono_of_eye = {e: _shot(eye_scene(scene, e), b)["luminance"] for e in EYES}
    mono = _shot(small_room, b)["luminance"]
    return {"scene": scene, "bake": b, "baked": baked, "rep": rep, "mono_of_eye": mono_of_eye, "mono": mono}


@pytest.mark.browser
def test_each_eye_is_the_mono_viewer_of_its_eye_scene(stereo):
    rep = stereo["rep"]
    assert set(rep["views"]) == set(EYES) and "luminance" not in rep
    for e in EYES:
        np.testing.assert_array_equal(rep["views"][e], stereo["mono_of_eye"][e])
    assert np.mean(rep["views"]["left"] != rep["views"]["right"]) > 0.3  # the eyes see different images


@pytest.mark.browser
def test_each_eye_agrees_with_its_own_bake_image_and_not_the_other_eyes(stereo):
    """Off the outlines (id-map interiors, spheres' coats left out), each eye's frame is the bake seen by that
    eye's IR camera: measured median |rel. diff| 3e-4 against its own eye, 1.2e-2 against the other."""
    rep = stereo["rep"]
    for e, other in (("left", "right"), ("right", "left")):
        frame = rep["views"][e]
        stats = {}
        for e2 in (e, other):
            lum, ids = stereo["baked"][e2]
            keep = interior(ids) & (lum > 0)
            rel = np.abs(frame[keep] / lum[keep] - 1)
            stats[e2] = (float(np.median(rel)), float(np.mean(rel > 0.01)))
        assert stats[e][0] < 2e-3 and stats[e][1] < 0.05, stats
        assert stats[other][0] > 5e-3 and stats[other][1] > 0.3, stats


@pytest.mark.browser
def test_anaglyph_is_red_left_and_cyan_right_in_linear_float(stereo):
    rep = stereo["rep"]
    a = rep["anaglyph"]
    assert a.shape == (64, 64, 3) and a.dtype == np.float32
    np.testing.assert_array_equal(a[..., 0], rep["views"]["left"])
    np.testing.assert_array_equal(a[..., 1], rep["views"]["right"])
    np.testing.assert_array_equal(a[..., 2], rep["views"]["right"])


def _lines(hud):
    """[(eye or None, x, y, viewer value, reference value or None)] from the read-out's text."""
    out, rows = [], hud.splitlines()
    for i, row in enumerate(rows):
        if "viewer:" not in row:
            continue
        eye = row.split(" eye,")[0] if " eye," in row else None
        x, y = (int(v) for v in row.split("(")[1].split(")")[0].split(","))
        value = float(row.split("viewer:")[1].split()[0])
        nxt = rows[i + 1] if i + 1 < len(rows) else ""
        ref = float(nxt.split("reference:")[1].split("±")[0]) if "±" in nxt else None
        out.append((eye, x, y, value, ref))
    return out


@pytest.mark.browser
def test_every_mode_reads_out_the_eye_under_the_cursor(stereo):
    """The probe hovers the canvas's centre in each mode: one eye (or mono) in the single modes, both in the
    anaglyph; side by side the centre is column 0 of the right-hand image (the right eye, parallel; the left,
    cross-eyed); the references are each eye's own."""
    modes = stereo["rep"]["probe"]["modes"]
    assert list(modes) == list(view.MODES)
    frames = {**stereo["rep"]["views"], None: stereo["mono"]}
    expect = {
        "mono": [None],
        "left": ["left"],
        "right": ["right"],
        "side-by-side": ["right"],
        "cross-eyed": ["left"],
        "anaglyph": ["left", "right"],
    }
    for mode, probe in modes.items():
        got = _lines(probe["hud"])
        assert [g[0] for g in got] == expect[mode], (mode, probe)
        assert probe["size"] == ([128, 64] if mode in ("side-by-side", "cross-eyed") else [64, 64]), (mode, probe)
        for eye, x, y, value, ref in got:
            cx = probe["pixel"][0] % 64
            assert abs(x - cx) <= 1 and abs(y - probe["pixel"][1]) <= 1, (mode, probe)
            assert value == pytest.approx(float(frames[eye][y, x]), rel=1e-4), (mode, probe)
            if eye is not None:
                assert ref == pytest.approx(float(stereo["baked"][eye][0][y, x]), rel=1e-4), (mode, probe)


@pytest.mark.browser
def test_orbit_and_r_in_the_default_side_by_side_mode(stereo):
    rep = stereo["rep"]
    assert rep["info"]["mode"] == "side-by-side" and rep["info"]["modes"] == list(view.MODES)
    p = rep["probe"]
    assert p["after_drag"]["at_pose"] is False and p["after_drag"]["max_abs_diff"] > 0.01, p
    assert p["after_reset"] == {"max_abs_diff": 0, "at_pose": True}, p


@pytest.mark.browser
def test_url_picks_the_mode_and_a_mono_scene_refuses_stereo_modes(stereo, small_room):
    rep = _shot(stereo["scene"], stereo["bake"], query="?mode=anaglyph")
    assert rep["error"] is None and rep["info"]["mode"] == "anaglyph", rep["error"]
    assert "left eye" in rep["probe"]["hud"] and "right eye" in rep["probe"]["hud"]
    rep = _shot(small_room, stereo["bake"], query="?mode=left")
    assert rep["error"] and "unknown mode 'left'" in rep["error"] and "no stereo rig" in rep["error"], rep


@pytest.mark.browser
def test_snapshot_of_a_rig_writes_each_eyes_bundle(tmp_path, stereo):
    scene = stereo["scene"]
    scene_file = tmp_path / "stereo.json"
    scenefile.save(scene, scene_file)
    r = run_cli("view", scene_file, "--snapshot", tmp_path / "view.exr", "--frames", "2")
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    want = [f"view.{e}{x}" for e in EYES for x in (".exr", ".ids.png", ".json", ".png")]
    assert names == sorted(["stereo.json", *want]), names
    assert "left eye:" in r.stdout and "right eye:" in r.stdout and "side-by-side mode" in r.stdout
    for e in EYES:
        res = read_bundle(tmp_path / f"view.{e}.exr")
        np.testing.assert_array_equal(res.luminance, stereo["rep"]["views"][e])
        meta = json.loads((tmp_path / f"view.{e}.json").read_text())
        assert meta["eye"] == e and meta["files"]["exr"] == f"view.{e}.exr"
        ids, _ = id_map(eye_scene(scene, e))
        assert meta["regions"]["standard"]["pixels"] == int((ids == _index(scene, "standard")).sum())
        assert any(a["item"] == "stereo pair (viewer)" for a in meta["approximations"])


def _index(scene, name):
    return next(i + 1 for i, o in enumerate(scene.objects) if o.name == name)
