"""The lab's chromatic stimuli (#29 ask 4): the box helper, the doerschner2004 and boyaci2004 builders, their
commands and their shipped designs.

Fast: scenes are built, not rendered, except one 16² render of 4 spp per builder; the dry runs calibrate at 16
pixels wide (the estimates are not what these tests check).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import scene_ir_app.study_plan as study_plan
from scene_ir.box import FACES, box
from scene_ir.boyaci2004 import PUNCTATE_AZIMUTH, PUNCTATE_CENTER, boyaci2004
from scene_ir.doerschner2004 import CUBE_CENTER, CUBE_SIZE, PATCH_CENTER, doerschner2004
from scene_ir.errors import SceneError
from scene_ir.ir import Diffuse
from scene_ir.scenefile import dumps, load, loads, to_data
from scene_ir_app.cli import main
from scene_ir_app.study_design import BUILDERS, builder_function, conditions, load_design

ROOT = Path(__file__).resolve().parents[1]
BUILDS = {"doerschner2004": doerschner2004, "boyaci2004": boyaci2004}


def _patch(scene):
    (patch,) = [o for o in scene.shapes if o.role in ("standard_patch", "comparison_patch")]
    return patch


def _angle(normal) -> float:
    """The angle of a normal about the vertical, degrees from +z towards +x."""
    return math.degrees(math.atan2(normal[0], normal[2]))


# --------------------------------------------------------------------------- the box


@pytest.mark.parametrize("rotation", [0.0, 37.0, (10.0, -25.0, 40.0)])
def test_box_faces_point_outward_and_close_the_box(rotation):
    center, size = np.array([0.3, -1.0, 2.0]), np.array([0.5, 1.0, 2.0])
    faces = box("b", center, size, rotation, Diffuse(reflectance=0.5))
    assert [f.name for f in faces] == [f"b_{k}" for k in FACES]
    area = 0.0
    for f in faces:
        n, c = np.array(f.normal), np.array(f.center)
        assert np.dot(n, c - center) > 0  # outward: the normal points away from the centre
        assert np.allclose(np.cross(f.u, f.v) / np.linalg.norm(np.cross(f.u, f.v)), n)
        area += f.area
    assert area == pytest.approx(2 * (size[0] * size[1] + size[1] * size[2] + size[0] * size[2]))
    # every corner of every face is a corner of the box: distance from the centre = half the diagonal
    corners = [np.array(f.point(s, t)) for f in faces for s in (-1, 1) for t in (-1, 1)]
    assert np.allclose([np.linalg.norm(p - center) for p in corners], np.linalg.norm(size) / 2)


def test_box_inward_omit_and_names():
    faces = box("room", (0, 1, -2), (3, 2, 4), inward=True, omit=("front",), names={"bottom": "floor"})
    names = [f.name for f in faces]
    assert "room_front" not in names and "floor" in names and len(faces) == 5
    for f in faces:
        assert np.dot(f.normal, np.array(f.center) - np.array([0, 1, -2])) < 0  # inward


@pytest.mark.parametrize(
    "kwargs, what",
    [
        ({"size": (1, 0, 1)}, "size must be three finite numbers > 0"),
        ({"size": (1, 1)}, "size must be three"),
        ({"omit": ("side",)}, "unknown face 'side'"),
        ({"rotation_deg": (1.0, 2.0)}, "rotation_deg must be"),
    ],
)
def test_box_bad_arguments_are_one_line(kwargs, what):
    args = {"name": "b", "center": (0, 0, 0), "size": (1, 1, 1), **kwargs}
    with pytest.raises(SceneError) as exc:
        box(**args)
    assert what in str(exc.value) and "\n" not in str(exc.value)


# --------------------------------------------------------------------------- the builders


@pytest.mark.parametrize("name", list(BUILDS))
def test_builder_validates_round_trips_and_is_spectral(name):
    scene = BUILDS[name](orientation=20.0)
    assert scene.colour_model == "spectral"
    data = to_data(scene)
    assert data["version"] == 2
    again = loads(dumps(scene))
    assert again == scene and to_data(again) == data
    assert builder_function(name) is BUILDS[name] and name in BUILDERS


@pytest.mark.parametrize("name", list(BUILDS))
@pytest.mark.parametrize("theta", [-60.0, -25.0, 0.0, 40.0, 60.0])
def test_patch_orientation_is_its_normals_angle(name, theta):
    patch = _patch(BUILDS[name](orientation=theta))
    assert _angle(patch.normal) == pytest.approx(theta, abs=1e-9)
    assert patch.normal[1] == pytest.approx(0.0, abs=1e-12) and patch.v[0] == patch.v[2] == 0.0  # about the vertical
    assert patch.role == "comparison_patch"


def test_doerschner_cube_has_six_outward_faces_beside_the_patch():
    scene = doerschner2004(orientation=60.0, cube_colour="orange")
    cube = [o for o in scene.shapes if o.name.startswith("cube_")]
    assert len(cube) == 6
    centre = np.array(CUBE_CENTER)
    for f in cube:
        n = np.array(f.normal)
        assert np.allclose(np.array(f.center) - centre, n * CUBE_SIZE / 2)
        assert f.material.reflectance.xyz()[0] > f.material.reflectance.xyz()[2]  # orange: more X than Z
    # the patch turns towards the cube for positive angles: its normal points to the cube's side (+x)
    to_cube = centre - np.array(PATCH_CENTER)
    assert np.dot(_patch(scene).normal, to_cube) > np.dot(_patch(doerschner2004(orientation=-60.0)).normal, to_cube)


def test_boyaci_two_sources_differ_in_chromaticity_and_the_rig_is_there():
    scene = boyaci2004()
    (punctate,) = scene.lights
    x_p, y_p, z_p = punctate.radiance.xyz()
    x_d, y_d, z_d = scene.environment.radiance.xyz()
    assert x_p / (x_p + y_p + z_p) > 0.44 and x_d / (x_d + y_d + z_d) < 0.27  # yellowish A, bluish sky
    assert scene.camera.stereo is not None and scene.camera.stereo.interocular == pytest.approx(0.065)
    assert boyaci2004(interocular=None, screen_distance=None).camera.stereo is None
    # positive orientations turn the patch towards the punctate source
    azimuth = math.degrees(math.atan2(PUNCTATE_CENTER[0], PUNCTATE_CENTER[2]))
    assert azimuth == pytest.approx(PUNCTATE_AZIMUTH)


# --------------------------------------------------------------------------- the commands


@pytest.mark.parametrize(
    "argv, what",
    [
        (["doerschner2004", "--orientation", "95"], "doerschner2004: orientation (degrees) must be"),
        (["doerschner2004", "--orientation", "nan"], "orientation (degrees) must be a finite number"),
        (["doerschner2004", "--cube-colour", "tangerine"], "unknown ColorChecker patch 'tangerine'"),
        (["doerschner2004", "--interocular", "0.065"], "needs both interocular and screen_distance"),
        (["boyaci2004", "--orientation", "-90"], "boyaci2004: orientation (degrees) must be"),
        (["boyaci2004", "--interocular", "-1"], "interocular must be a finite number > 0"),
        (["boyaci2004", "--orientation", "left"], "expected a number"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(tmp_path, capsys, argv, what):
    out = tmp_path / "scene.json"
    assert main([*argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and what in err, err
    assert not out.exists()


@pytest.mark.parametrize("name", list(BUILDS))
def test_command_writes_the_builders_scene(tmp_path, capsys, name):
    out = tmp_path / "scene.json"
    assert main([name, "-o", str(out), "--orientation", "-40"]) == 0
    assert load(out) == BUILDS[name](orientation=-40.0)
    assert "wrote" in capsys.readouterr().out


def test_boyaci_mono_has_one_camera(tmp_path):
    out = tmp_path / "scene.json"
    assert main(["boyaci2004", "-o", str(out), "--mono"]) == 0
    assert load(out).camera.stereo is None


# --------------------------------------------------------------------------- the designs


@pytest.mark.parametrize("name", list(BUILDS))
def test_shipped_design_is_orientations_by_both_eyes(name):
    design = load_design(ROOT / "examples" / f"{name}.toml")
    assert design.builder == name
    levels = design.factors["orientation"]
    assert levels == [-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0]
    for c in conditions(design):
        scene = builder_function(name)(**design.fixed, **c["factors"])
        assert scene.camera.stereo is not None and scene.colour_model == "spectral"
        assert _angle(_patch(scene).normal) == pytest.approx(c["factors"]["orientation"])
    assert design.outputs.reference.comparison_response  # the response per channel (docs/colour.md)


def test_dry_runs_list_the_conditions_and_write_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(study_plan, "CAL_WIDTH", 16)
    monkeypatch.setattr(study_plan, "CAL_SPP_PER_BATCH", 4)
    monkeypatch.setattr(study_plan, "CAL_BATCHES", 4)
    out = tmp_path / "out"
    files = [str(ROOT / "examples" / f"{n}.toml") for n in BUILDS]
    assert main(["study", *files, "-o", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    for name in BUILDS:
        mine = [ln for ln in lines if ln.startswith(f"{name} ")]
        assert len(mine) == 7 and all(" x 2 eyes, ~" in ln for ln in mine), lines
        for theta in (-60.0, 0.0, 60.0):
            assert sum(f"(orientation={theta})" in ln for ln in mine) == 1
    assert lines[-2].startswith("total: 14 conditions, 28 views") and "nothing was written" in lines[-1]
    assert not out.exists()


# --------------------------------------------------------------------------- one tiny render each


@pytest.mark.parametrize("name", list(BUILDS))
def test_tiny_reference_render_gives_the_patch_a_chromaticity(tmp_path, capsys, name):
    scene_file = tmp_path / "scene.json"
    extra = ["--mono"] if name == "boyaci2004" else []
    assert main([name, "-o", str(scene_file), "--orientation", "20", *extra]) == 0
    prefix = tmp_path / "ref"
    argv = ["render", str(scene_file), "-o", str(prefix), "--width", "16", "--height", "16", "--spp", "4"]
    assert main([*argv, "--batches", "4", "--quiet"]) == 0, capsys.readouterr().err
    side = json.loads(prefix.with_suffix(".json").read_text())
    assert side["channels"] == ["X", "Y", "Z"]
    region = side["regions"]["test_patch"]
    x, y = region["chromaticity"]["x"], region["chromaticity"]["y"]
    assert 0.2 < x[0] < 0.5 and 0.2 < y[0] < 0.5 and x[1] is not None and x[1] >= 0
    assert region["channels"]["Y"][0] > 0


@pytest.mark.dask
@pytest.mark.slow
def test_a_colour_study_with_the_response_and_a_colour_display(tmp_path):
    """End to end: two doerschner2004 conditions at 24², both eyes, the comparison response per channel and a
    10-bit colour display: every eye's bundle and response, colour drive images, and clipped pixels counted."""
    design = tmp_path / "d.toml"
    design.write_text(
        '[study]\nname = "d_tiny"\nbuilder = "doerschner2004"\n[factors]\norientation = [-60.0, 60.0]\n'
        '[fixed]\ncube_colour = "orange"\nwidth = 24\nheight = 24\ninterocular = 0.065\nscreen_distance = 3.5\n'
        "[outputs]\nreference = { spp = 32, batches = 4, comparison_response = true }\n"
    )
    out = tmp_path / "out"
    display = Path(__file__).resolve().parents[1] / "examples" / "display_rec709_10bit.json"
    assert main(["study", str(design), "-o", str(out), "--display", str(display)]) == 0
    record = json.loads((out / "display.json").read_text())
    assert record["display"]["kind"] == "colour" and len(record["conditions"]) == 2
    for cond in record["conditions"].values():
        for eye in ("left", "right"):
            gamut = cond[eye]["out_of_gamut"]
            below, above = gamut["below_0"], gamut["above_1"]
            assert gamut["pixels"] == 24 * 24 and max(below, above) <= gamut["out_of_gamut"] <= below + above
    for folder in (out / "conditions").iterdir():
        for eye in ("left", "right"):
            side = json.loads((folder / f"ref.{eye}.json").read_text())
            assert side["channels"] == ["X", "Y", "Z"] and (folder / f"ref.{eye}.response.exr").is_file()
            assert side["regions"]["test_patch"]["chromaticity"]["x"][0] > 0.3
