"""Importing what other tools write (issue: scenes made elsewhere): three.js's GLTFExporter (headless Chromium),
trimesh, DCC-shaped USD stages, and Blender 5.0's own glTF and USD exporters (files committed in
tests/data/blender, made by docs/blender/build_room.py). Each import is checked field by field against the
scene the builder makes; every bad variant is refused in one line with exit 2 and nothing written."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from exporters import gltf, import_scene, usd
from scene_ir.colour import luminance
from scene_ir.images import srgb_decode
from scene_ir.recognize import ImportOptions, ImportRefused
from scene_ir_app.cli import main
from tests.helpers import assert_scene_close, run_cli
from tests.third_party.common import srgb_codes

BLENDER = Path(__file__).parent / "data" / "blender"
ENV = ImportOptions(environment=0.05)


# --------------------------------------------------------------------------- comparison with the builder


def _corners(r) -> np.ndarray:
    """The four corners in an order that does not depend on float noise (sorted on rounded coordinates)."""
    c = np.array([r.point(s, t) for s in (-1, 1) for t in (-1, 1)])
    key = np.round(c, 3)
    return c[np.lexsort((key[:, 2], key[:, 1], key[:, 0]))]


def _cell_at(r, p) -> tuple[int, int]:
    """The check cell of rectangle ``r`` that contains world point ``p``."""
    q = np.asarray(p) - r.center
    s = q @ np.array(r.u) / (np.array(r.u) @ r.u)
    t = q @ np.array(r.v) / (np.array(r.v) @ r.v)
    rows, cols = r.material.grid.shape
    return min(int((t + 1) / 2 * rows), rows - 1), min(int((s + 1) / 2 * cols), cols - 1)


def assert_same_rectangles(imp, ref, atol: float = 1e-5, stored=lambda x: x) -> float:
    """Same corners (within ``atol``), front faces and sidedness; every cell holds ``stored(builder value)``
    exactly (the file's own precision). Returns the worst relative difference from the builder's values."""
    worst = 0.0
    for r in [s for s in ref.shapes if s.type == "rectangle"]:
        m = imp.get(r.name)
        assert m.type == "rectangle"
        np.testing.assert_allclose(_corners(m), _corners(r), atol=atol, err_msg=r.name)
        assert np.dot(m.normal, r.normal) > 1 - 1e-9, r.name
        assert m.material.two_sided == r.material.two_sided, r.name
        assert m.role == r.role, r.name
        rows, cols = r.material.grid.shape
        assert m.material.grid.size == r.material.grid.size, r.name
        for i in range(rows):
            for j in range(cols):
                got = m.material.grid[_cell_at(m, r.cell_center(i, j, rows, cols))]
                want = r.material.grid[i, j]
                assert got == pytest.approx(stored(want), rel=1e-12, abs=1e-15), (r.name, i, j)
                worst = max(worst, abs(got - want) / want)
    return worst


def sphere_codes(x: float) -> float:
    return float(srgb_decode(srgb_codes(x) / 255.0))


def assert_same_spheres_and_lights(imp, ref, ior: float, light_rel: float = 1e-12, point_lights: bool = False):
    for s in [s for s in ref.shapes if s.type == "sphere"]:
        m = imp.get(s.name)
        assert m.type == "sphere" and m.material.type == "plastic", s.name
        assert m.material.int_ior / m.material.ext_ior == pytest.approx(ior, rel=1e-6)
        assert m.material.diffuse_reflectance == 0.0
        assert np.allclose(m.center, s.center, atol=1e-4) and m.radius == pytest.approx(s.radius, abs=1e-3)
    for lt in ref.lights:
        m = imp.get(lt.name)
        if point_lights:
            assert m.type == "point_light" and np.allclose(m.position, lt.center, atol=1e-5)
            assert luminance(m.intensity) == pytest.approx(lt.intensity, rel=light_rel)  # a blackbody's Y, or grey
        else:
            assert m.type == "sphere_light" and np.allclose(m.center, lt.center, atol=1e-4)
            assert m.radius == pytest.approx(lt.radius, abs=1e-3) and luminance(m.radiance) == pytest.approx(3.0, rel=light_rel)
    assert len(imp.lights) == len(ref.lights) and len(imp.shapes) == len(ref.shapes)


def assert_same_camera(imp, ref, deg: float = 1e-9):
    a, b = imp.camera, ref.camera
    assert np.allclose(a.origin, b.origin, atol=1e-5)
    for x, y in zip(a.basis(), b.basis(), strict=True):
        assert np.allclose(x, y, atol=1e-6)
    assert (a.width, a.height) == (b.width, b.height)
    assert a.fov_x_deg == pytest.approx(b.fov_x_deg, abs=deg) and a.fov_y_deg == pytest.approx(b.fov_y_deg, abs=deg)


# --------------------------------------------------------------------------- three.js


@pytest.mark.browser
def test_threejs_room_imports_to_the_builders_room(threejs_out, room):
    scene, rep = gltf.read(threejs_out[0]["default"], ENV, report=True)
    worst = assert_same_rectangles(scene, room, stored=sphere_codes)
    print(f"three.js room: worst check difference from the builder's k/255 value {worst:.3%} (8-bit sRGB)")
    assert 0 < worst < 0.01
    assert_same_spheres_and_lights(scene, room, ior=1.5)
    assert_same_camera(scene, room)
    assert np.allclose(scene.camera.target, room.get("standard").center, atol=1e-5)  # first surface on the axis
    assert scene.environment.radiance == 0.05
    lines = rep.text_lines()
    assert any(ln.startswith("environment: uniform radiance 0.05 (from --environment)") for ln in lines)
    assert sum("merged into sphere light" in ln for ln in lines) == 2
    assert (
        sum("rough dielectric specular layer dropped (F0 = 4.00%" in a.approximation for a in rep.approximations) >= 10
    )


@pytest.mark.browser
def test_threejs_blocks_of_texels_read_as_one_check(threejs_out, room):
    scene = gltf.read(threejs_out[0]["checks_block"], ENV)
    assert_same_rectangles(scene, room, stored=sphere_codes)


@pytest.mark.browser
def test_threejs_linear_colour_factor(threejs_out):
    scene = gltf.read(threejs_out[0]["linear_color"], ENV)
    assert scene.get("standard").material.reflectance == 0.5


@pytest.mark.browser
def test_without_environment_the_report_says_the_file_had_none(threejs_out):
    scene, rep = gltf.read(threejs_out[0]["default"], report=True)
    assert scene.environment is None
    assert "environment: the file has none (the format cannot hold one); none imported: give --environment L" in (
        rep.text_lines()
    )


@pytest.mark.browser
@pytest.mark.parametrize(
    "variant, match",
    [
        ("no_camera", r"camera: the file has no camera: give one with --camera-from scene.json, or --look-from"),
        ("metal", r"node 'sphere1': material '\w+' is a metal \(metallic 1\)"),
        ("rough", r"node 'sphere1': material '\w+' has roughness 0.5"),
        ("bunny", r"node 'Bunny': a \d+-triangle mesh is neither a rectangle nor a sphere \(scene-ir models"),
        ("not_grid", r"node 'back': texture '\w+' is not a grid of uniform cells: cell \(row 3, column 5\)"),
        ("nonplanar", r"node 'back': is not planar: a vertex lies 0.05 off the plane of the others"),
    ],
)
def test_threejs_bad_variants_are_refused_in_one_line(threejs_out, tmp_path, capsys, variant, match):
    out = tmp_path / "room.json"
    assert main(["import", str(threejs_out[0][variant]), "-o", str(out), "--environment", "0.05"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    import re

    assert re.search(match, err), err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.browser
def test_import_cli_report_and_options(threejs_out, room, tmp_path):
    out = tmp_path / "room.json"
    r = run_cli("import", threejs_out[0]["default"], "-o", out, "--environment", "0.05", "--role", "sphere1=wall")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("node 'floor': rectangle 'floor' (checks 20x10 from image")
    assert any(ln.startswith("approximation: node 'sphere1': tessellated sphere") for ln in lines)
    report = json.loads((tmp_path / "room.import.json").read_text())
    assert {o["source"] for o in report["objects"]} >= {"node 'floor'", "node 'camera' camera"}
    assert report["refusals"] == [] and len(report["approximations"]) >= 10
    from scene_ir import load

    assert load(out).get("sphere1").role == "wall"
    r = run_cli("import", threejs_out[0]["default"], "-o", tmp_path / "s.json", "--strict")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--strict" in r.stderr
    assert not (tmp_path / "s.json").exists() and not (tmp_path / "s.import.json").exists()


@pytest.mark.browser
def test_a_missing_camera_can_be_given_on_the_command_line(threejs_out, room, tmp_path, capsys):
    ref = tmp_path / "ref.json"
    ref.write_text(__import__("scene_ir").dumps(room))
    out = tmp_path / "a.json"
    assert main(["import", str(threejs_out[0]["no_camera"]), "-o", str(out), "--camera-from", str(ref)]) == 0
    from scene_ir import load

    assert load(out).camera == room.camera
    args = ["--look-from", "0,0,2.5", "--look-at", "0,0,-10", "--fov", "45", "--width", "64", "--height", "64"]
    assert main(["import", str(threejs_out[0]["no_camera"]), "-o", str(tmp_path / "b.json"), *args]) == 0
    cam = load(tmp_path / "b.json").camera
    assert (cam.origin, cam.fov_x_deg, cam.width) == ((0.0, 0.0, 2.5), 45.0, 64)


# --------------------------------------------------------------------------- trimesh


def test_trimesh_file_spheres_are_recognised_and_its_defaults_refused(trimesh_out, room):
    with pytest.raises(ImportRefused) as exc:
        gltf.read(trimesh_out[0], ENV)
    # glTF's default material (trimesh writes none for vertex-coloured faces) is a rough metal; its textures
    # have no sampler, so they are filtered: both are refused, naming the first
    assert "metal (metallic 1)" in str(exc.value) or "bilinearly" in str(exc.value)
    scene, rep = gltf.read(trimesh_out[0], ImportOptions(environment=0.05, approximate=True), report=True)
    for s in [s for s in room.shapes if s.type == "sphere"]:
        m = scene.get(s.name)
        assert m.type == "sphere" and np.allclose(m.center, s.center, atol=1e-5)
        assert m.radius == pytest.approx(s.radius, rel=2e-3)
    assert any("blends" in a.approximation for a in rep.approximations)


# --------------------------------------------------------------------------- USD stages shaped as DCC tools write them


def test_dcc_usd_stage_imports_to_the_builders_room(usd_out, room):
    scene, rep = usd.read(usd_out["default"], report=True)
    worst = assert_same_rectangles(scene, room, atol=2e-5, stored=sphere_codes)
    print(f"DCC USD room: worst check difference from the builder's value {worst:.3%}")
    assert_same_spheres_and_lights(scene, room, ior=1.49 / 1.000277, light_rel=1e-6)
    assert_same_camera(scene, room, deg=1e-4)
    assert scene.environment.radiance == pytest.approx(0.05, rel=1e-6)
    assert "stage: upAxis Z: rotated to the IR's +y up (exact)" in rep.text_lines()
    assert any(
        "UsdUVTexture" in a.approximation or "SphereLight is not geometry" in a.approximation
        for a in rep.approximations
    )


@pytest.mark.slow
def test_dcc_usd_y_up_metres_and_raw_codes_and_distant_light(usd_out, room):
    assert_same_rectangles(usd.read(usd_out["y_up_m"]), room, atol=2e-5, stored=sphere_codes)
    raw = usd.read(usd_out["raw_colorspace"])
    assert_same_rectangles(raw, room, atol=2e-5, stored=lambda x: round(255 * x) / 255)
    from tests.third_party.usd_dcc import SUN_DIRECTION, SUN_IRRADIANCE

    (sun,) = [lt for lt in usd.read(usd_out["distant"]).lights if lt.type == "directional_light"]
    assert sun.irradiance == pytest.approx(SUN_IRRADIANCE, rel=1e-6)
    assert np.allclose(sun.unit_direction, np.array(SUN_DIRECTION) / np.linalg.norm(SUN_DIRECTION), atol=1e-6)


@pytest.mark.parametrize(
    "variant, match",
    [
        ("no_camera", "the file has no camera"),
        ("metal", r"prim </World/sphere1/sphere1Shape>: material '\w+' is a metal \(metallic 1\)"),
        ("nonplanar", r"prim </World/back/backShape>: is not planar: a vertex lies 0.05 off"),
        (
            "not_grid",
            r"prim </World/back/backShape>: texture '[\w.]+' is not a grid of uniform cells: cell \(row 3, col",
        ),
    ],
)
def test_dcc_usd_bad_variants_are_refused_in_one_line(usd_out, tmp_path, capsys, variant, match):
    assert main(["import", str(usd_out[variant]), "-o", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    import re

    assert err.count("\n") == 1 and re.search(match, err), err
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- Blender 5.0.1 (committed files)


def test_blender_glb_imports_with_point_lights_in_its_candela(room):
    scene, rep = gltf.read(BLENDER / "room.glb", ENV, report=True)
    assert_same_rectangles(scene, room, stored=sphere_codes)
    # Blender's exporter (lighting mode "Standard") writes 683 lm/W × W/sr; --light-scale 1/683 undoes it
    assert_same_spheres_and_lights(scene, room, ior=1.5, point_lights=True, light_rel=683 * 1.001)
    assert scene.get("light_left").intensity == pytest.approx(683 * math.pi * 0.625**2 * 3, rel=1e-6)
    scaled = gltf.read(BLENDER / "room.glb", ImportOptions(environment=0.05, light_scale=1 / 683))
    assert_same_spheres_and_lights(scaled, room, ior=1.5, point_lights=True, light_rel=1e-6)
    assert_same_camera(scene, room, deg=1e-5)


def test_blender_usd_imports_with_point_lights_and_its_world(room):
    scene, rep = usd.read(BLENDER / "room.usdc", report=True)
    assert_same_rectangles(scene, room, atol=2e-5, stored=sphere_codes)
    assert_same_spheres_and_lights(scene, room, ior=1.4895874, point_lights=True, light_rel=1e-6)
    assert scene.environment.radiance == pytest.approx(0.05, rel=1e-6)  # the 1×1 EXR world colour
    assert_same_camera(scene, room, deg=1e-4)
    assert any("colour temperature 6500 K" in a.approximation for a in rep.approximations)
    # Blender writes enableColorTemperature 6500 K: a blackbody at the light's luminance (issue #29)
    assert scene.get("light_left").intensity.blackbody == 6500.0


@pytest.mark.slow
def test_our_own_exports_import_exactly_under_strict(room, tmp_path):
    """scene-ir's own files carry everything exactly: --strict finds nothing to refuse."""
    for ext in (".glb", ".usda"):
        p = tmp_path / f"r{ext}"
        (gltf if ext == ".glb" else usd).write(room, p)
        scene, rep = import_scene(p, ImportOptions(strict=True), report=True)
        assert rep.approximations == []  # (--strict would have refused any)
        assert [o.name for o in scene.objects] == [o.name for o in room.objects]
        assert_scene_close(scene, room)
