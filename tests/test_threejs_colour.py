"""Colour through three.js r187 in headless Chromium, both ways (issue #29, ask 4's last item and ask 5).

* Written by three.js: the coloured room with a coloured check grid (:func:`tests.third_party.threejs_colour.
  colour_scene`), built as a three.js user would (linear ``setRGB``, sRGB ``setHex``, an 8-bit sRGB
  ``DataTexture``, coloured bulbs: an emissive sphere with a ``PointLight``) and exported by GLTFExporter,
  imports to the expected IR value by value: linear colours exactly, hex colours and checks to their 8-bit codes,
  lights exactly (within float32 asked).
* Read by three.js: GLTFLoader's materials and lights for scene-ir's glb of the coloured room and of the check
  scene hold what we wrote (float32 asked; measured).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from exporters import gltf
from scene_ir.colour_io import written_rgb
from scene_ir.colour_room import coloured_room
from scene_ir.images import srgb_decode
from scene_ir.recognize import ImportOptions
from tests.helpers import issues_text, validate_gltf
from tests.test_import_third_party import _corners, assert_same_camera
from tests.third_party.common import srgb_codes
from tests.third_party.threejs_colour import HEX, colour_scene, expected_import, read_frame, run_colour_jobs

F32 = 2.0**-24  # float32's unit roundoff
ENV = ImportOptions(environment=0.05)


@pytest.fixture(scope="module")
def colour_run(tmp_path_factory):
    """One Chromium run: three.js writes ``three.glb``; GLTFLoader reads our ``room.glb`` and ``checks.glb``."""
    d = tmp_path_factory.mktemp("threejs_colour")
    scene, room = colour_scene(), coloured_room("rgb", width=64, height=64, spp=16)
    gltf.write(scene, d / "checks.glb")
    gltf.write(room, d / "room.glb")
    rep = run_colour_jobs(
        [
            {"kind": "export", "scene": scene, "options": {"hex": list(HEX)}, "out": d / "three.glb"},
            {"kind": "read", "glb": d / "room.glb", "out": d / "room.json"},
            {"kind": "read", "glb": d / "checks.glb", "out": d / "checks.json"},
        ]
    )
    print(f"three.js r{rep['three']} colour run: {rep['wall_s']:.2f} s, console {rep['console']}")
    read = {k: json.loads((d / f"{k}.json").read_text()) for k in ("room", "checks")}
    return {"scene": scene, "room": room, "three": d / "three.glb", "read": read, "report": rep}


def _rgb(v) -> np.ndarray:
    return np.asarray(v.rgb if hasattr(v, "rgb") else [float(v)] * 3, dtype=np.float64)


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


# --------------------------------------------------------------------------- written by three.js


@pytest.mark.browser
def test_three_colour_run_is_clean_and_validator_clean(colour_run):
    rep = colour_run["report"]
    assert rep["three"] == "187" and rep["console"] == [], rep["console"]
    (r,) = validate_gltf([colour_run["three"]])
    assert (r["issues"]["numErrors"], r["issues"]["numWarnings"]) == (0, 0), issues_text(r)


@pytest.mark.browser
def test_three_coloured_room_imports_to_the_expected_ir(colour_run):
    scene = colour_run["scene"]
    want = expected_import(scene)
    imp = gltf.read(colour_run["three"], ENV)
    assert imp.colour_model == "rgb" and imp.environment.radiance == 0.05
    assert [o.name for o in imp.shapes] == [o.name for o in scene.shapes] and len(imp.lights) == len(scene.lights)
    hex_rel = light_rel = radius_rel = 0.0
    for s in scene.shapes:
        m = imp.get(s.name)
        assert m.type == "rectangle" and m.role == s.role, s.name
        np.testing.assert_allclose(_corners(m), _corners(s), atol=1e-5, err_msg=s.name)
        assert m.material.two_sided == s.material.two_sided, s.name
        if s.material.checks:  # the texture's 8-bit codes, decoded per channel with the exact sRGB curve
            got = np.array([[_rgb(c) for c in row] for row in m.material.checks])
            np.testing.assert_array_equal(got, want[s.name], err_msg=s.name)
            np.testing.assert_array_equal(srgb_codes(got), srgb_codes(want[s.name]))
            continue
        got = _rgb(m.material.reflectance)
        if s.name in HEX:  # setHex: the 8-bit sRGB code, decoded by three's SRGBToLinear (rounded constants)
            np.testing.assert_array_equal(srgb_codes(got), srgb_codes(_rgb(s.material.reflectance)), err_msg=s.name)
            np.testing.assert_allclose(got, want[s.name], rtol=4e-16, err_msg=s.name)  # Math.pow vs numpy's pow
            exact = srgb_decode(srgb_codes(got) / 255.0)
            hex_rel = max(hex_rel, _rel(got, exact))
            assert _rel(got, _rgb(s.material.reflectance)) > 1e-4, s.name  # quantised: not the linear value
        else:  # setRGB in linear: the floats themselves
            np.testing.assert_array_equal(got, want[s.name], err_msg=s.name)
    for lt in scene.lights:
        m = imp.get(lt.name)
        assert m.type == "sphere_light" and np.allclose(m.center, lt.center, atol=1e-6)
        light_rel = max(light_rel, _rel(_rgb(m.radiance), want[lt.name]))
        radius_rel = max(radius_rel, abs(m.radius - lt.radius) / lt.radius)
    assert hex_rel < 1e-9
    assert light_rel <= 2 * F32 and radius_rel <= 4 * F32
    assert_same_camera(imp, scene)
    print(
        f"three.js colour import: setRGB colours and check codes exact; setHex vs the exact sRGB decode of its "
        f"code {hex_rel:.2e} rel; radiances {light_rel:.2e} rel; radii (float32 vertices) {radius_rel:.2e} rel"
    )


@pytest.mark.browser
def test_three_bulbs_merge_and_the_report_says_which_colours(colour_run):
    _, rep = gltf.read(colour_run["three"], ENV, report=True)
    lines = rep.text_lines()
    assert sum("point light merged into sphere light" in ln for ln in lines) == 2
    assert any(ln.startswith("node 'back': rectangle 'back' (checks 3x4 from image") for ln in lines)
    assert rep.refusals == []


# --------------------------------------------------------------------------- read by three.js


def _assert_uniform_and_lights(read: dict, scene) -> tuple[float, float]:
    """Uniform colours, emissives and point lights as GLTFLoader made them; (worst colour, worst light) rel."""
    meshes = {m["parent"]: m for m in read["meshes"]}
    lights = {lt["parent"]: lt for lt in read["lights"]}
    assert read["colorSpace"] == "srgb-linear"
    worst_c = worst_l = 0.0
    for s in scene.shapes:
        m = meshes[s.name]
        if s.material.checks:
            assert m["color"] == [1, 1, 1] and m["vertexColors"] is True, s.name
            continue
        want = written_rgb(s.material.reflectance, True)
        np.testing.assert_allclose(m["color"], want, rtol=F32, atol=0, err_msg=s.name)
        worst_c = max(worst_c, _rel(m["color"], want))
        assert m["vertexColors"] is False, s.name
    for lt in scene.lights:
        m, p = meshes[lt.name], lights[lt.name]
        assert m["color"] == [0, 0, 0], lt.name
        radiance = np.multiply(m["emissive"], m["emissiveIntensity"])
        intensity = np.multiply(p["color"], p["intensity"])
        np.testing.assert_allclose(radiance, written_rgb(lt.radiance), rtol=F32, err_msg=lt.name)
        np.testing.assert_allclose(intensity, written_rgb(lt.intensity), rtol=F32, err_msg=lt.name)
        np.testing.assert_allclose(p["position"], lt.center, atol=1e-12)
        assert p["type"] == "PointLight" and p["decay"] == 2
        worst_l = max(worst_l, _rel(radiance, written_rgb(lt.radiance)), _rel(intensity, written_rgb(lt.intensity)))
    return worst_c, worst_l


@pytest.mark.browser
def test_three_reads_our_coloured_room(colour_run):
    c, lt = _assert_uniform_and_lights(colour_run["read"]["room"], colour_run["room"])
    print(f"GLTFLoader on our coloured room: colours {c:.2e} rel, emissive x strength and point lights {lt:.2e} rel")


@pytest.mark.browser
def test_three_reads_our_coloured_checks_as_float32_vertex_colours(colour_run):
    scene, read = colour_run["scene"], colour_run["read"]["checks"]
    _assert_uniform_and_lights(read, scene)
    (m,) = [m for m in read["meshes"] if m["parent"] == "back"]
    back = scene.get("back")
    rows, cols = len(back.material.checks), len(back.material.checks[0])
    pos = np.asarray(m["positions"]).reshape(-1, 3)
    col = np.asarray(m["colors"]).reshape(-1, 3)
    tri = np.asarray(m["index"]).reshape(-1, 3)
    seen = set()
    for t in tri:
        x, y, _ = pos[t].mean(axis=0)  # the unit square [-1, 1]^2: x along u, y along v
        i, j = int((y + 1) / 2 * rows), int((x + 1) / 2 * cols)
        want = _rgb(back.material.checks[i][j]).astype(np.float32)
        np.testing.assert_array_equal(col[t], np.broadcast_to(want, (3, 3)), err_msg=str((i, j)))
        seen.add((i, j))
    assert len(seen) == rows * cols


# --------------------------------------------------------------------------- rendered by three.js

SIZE = 128


@pytest.fixture(scope="module")
def render_run(tmp_path_factory):
    """three.js frames of our glb of the coloured room: direct light only (no environment) and the full room (an
    AmbientLight of pi * 0.05 for the environment), with the same rooms' Mitsuba (direct) and preview renders."""
    d = tmp_path_factory.mktemp("threejs_render")
    direct = coloured_room("rgb", width=SIZE, height=SIZE, ambient_radiance=0.0, max_depth=2, spp=64)
    full = coloured_room("rgb", width=SIZE, height=SIZE)
    jobs = []
    for key, scene, env in (("direct", direct, 0.0), ("full", full, 0.05)):
        gltf.write(scene, d / f"{key}.glb")
        opts = {"width": SIZE, "height": SIZE, "environment": env}
        jobs.append({"kind": "render", "glb": d / f"{key}.glb", "options": opts, "out": d / f"{key}.f32"})
    rep = run_colour_jobs(jobs)
    frames = {j: read_frame(d / f"{j}.f32", SIZE, SIZE) for j in ("direct", "full")}
    return {"direct": direct, "full": full, "frames": frames, "report": rep}


def _region_rgb(scene, frame: np.ndarray) -> dict[str, np.ndarray]:
    """Mean linear RGB of every object region's interior (the camera's id map, 1-pixel margin)."""
    from scene_ir.raycast import id_map
    from scene_ir.stats import interior, region_masks

    ids, _ = id_map(scene)
    masks = region_masks(scene, ids, interior(ids))
    return {k: frame[:, r.mask].mean(axis=1) for k, r in masks.items() if r.kind == "object" and r.mask.any()}


def _xy(rgb: np.ndarray) -> np.ndarray:
    from scene_ir.colour import rgb_to_xyz

    xyz = rgb_to_xyz("linear-rec709") @ rgb
    return xyz[:2] / xyz.sum()


@pytest.mark.browser
def test_three_frame_of_our_coloured_room_has_the_references_colour(render_run):
    """Direct light is what three.js's model computes exactly (no interreflection): against Mitsuba at max depth 2
    without environment, every lit wall and patch region keeps its chromaticity (within 0.001 in x, y; measured
    below 1e-4), and its level within 5% per channel (measured +0.2% to +3.3%: shadow maps and point lights for
    sphere lights). The full room is printed against the
    preview: three.js has no interreflection, and its AmbientLight lights what the room hides."""
    import exporters.mitsuba as em
    from exporters.preview import render_preview

    rep = render_run["report"]
    assert [e for e in rep["console"] if e["type"] in ("error", "pageerror")] == [], rep["console"]
    scene = render_run["direct"]
    opts = em.MitsubaOptions(channels="RGB", max_depth=2, rfilter="box")
    ref = em.render_reference(scene, spp=64, batches=4, options=opts).colour
    three, mine = _region_rgb(scene, render_run["frames"]["direct"]), _region_rgb(scene, ref)
    lit = [k for k, v in mine.items() if v[1] > 1e-3]
    assert {"floor", "back", "left", "right", "standard"} <= set(lit)
    lines = []
    for k in lit:
        rel, dxy = three[k] / mine[k] - 1, np.abs(_xy(three[k]) - _xy(mine[k])).max()
        lines.append(f"{k}: RGB {' '.join(f'{x:+.3f}' for x in rel)}, xy {dxy:.1e}")
        assert dxy <= 0.001 and np.abs(rel).max() < 0.05, lines[-1]
    pv = render_preview(render_run["full"], channels="RGB")
    full, prev = (
        _region_rgb(render_run["full"], render_run["frames"]["full"]),
        _region_rgb(render_run["full"], pv.colour),
    )
    lines.append(
        "full room, three.js / preview - 1 per channel: "
        + "; ".join(f"{k} {' '.join(f'{x:+.2f}' for x in full[k] / prev[k] - 1)}" for k in prev if prev[k][1] > 1e-3)
    )
    print("three.js frame of our coloured room vs Mitsuba direct light:\n  " + "\n  ".join(lines))
