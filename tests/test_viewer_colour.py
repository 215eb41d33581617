"""The three.js viewer and the baked glTF in colour (issue #29, ask 1).

A colour bake reaches the page as linear Rec. 709 R, G, B per vertex (a spectral scene's from its bands' XYZ); the
page shades per channel, shows display sRGB and reads its float targets back per channel. Checked here:

* the coloured room (``scene_ir.colour_room.coloured_room("rgb")``, 64², on the default room's tessellation) seen
  by the viewer agrees with the preview per channel and region, within the viewer's 64² tolerance of
  tests/test_viewer.py (4% on walls and patches);
* the default room given in RGB, every reflectance (v, v, v) and the lights grey (the equal-energy white), gives
  the grey viewer's Y, pixel by pixel;
* the baked glb of a colour scene passes the Khronos validator and carries the exact RGB floats and its extras;
* the contract's schema validates colour and grey ``viewer.json``;
* what the viewer cannot give is refused in one line.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from exporters import gltf
from scene_ir import scenefile
from scene_ir.bake import cached_bake
from scene_ir.colour import rgb_to_xyz
from scene_ir.colour_room import coloured_room
from scene_ir.errors import SceneError
from scene_ir.snyder2005 import snyder2005
from scene_ir.stats import PATCH_ROLES
from scene_ir.viewer_contract import BakedColour, BakedDocumentExtras, ViewerConfig, contract_schema
from scene_ir_app import view
from scene_ir_app.tiers import ViewerOptions, tier
from tests.helpers import issues_text, run_cli, validate_gltf

#: The viewer's tolerance on walls and patches at 64² (tests/test_viewer.py: the bake's own interpolation).
REGION_RTOL = 0.04


def _cache() -> str:
    return os.environ["SCENE_IR_CACHE"]


@pytest.fixture(scope="module")
def rgb_room():
    return coloured_room("rgb", width=64, height=64)


def _in_rgb(scene):
    """``scene`` with every reflectance v given as RGB (v, v, v); its lights stay grey (the equal-energy white)."""

    def walk(node):
        if isinstance(node, dict):
            return {
                k: ({"rgb": [v, v, v]} if k in ("reflectance", "diffuse_reflectance") and isinstance(v, float)
                    else [[{"rgb": [c, c, c]} for c in row] for row in v] if k == "checks" else walk(v))
                for k, v in node.items()
            }  # fmt: skip
        return [walk(v) for v in node] if isinstance(node, list) else node

    data = walk(scenefile.to_data(scene))
    data["version"] = 2
    return scenefile.from_data(data)


def _region_means(result, names):
    """{region: {channel: mean}} of a colour result's walls and patches."""
    return {
        name: {c: r.channels[c][0] for c in names}
        for name, r in result.regions.items()
        if r.role in ("wall", *PATCH_ROLES) and r.pixels > 0
    }


# --------------------------------------------------------------------------- the page in Chromium


def _gridded(scene):
    """``scene`` with each uniform wall given as the default room's check grid of that one value: the bake then
    tessellates the walls as finely as the default room's (4×4 sub-quads per check), where a uniform wall gets
    4×4 over the whole wall."""
    grids = {o.name: o.material.checks for o in snyder2005().shapes if getattr(o.material, "checks", None)}
    data = scenefile.to_data(scene)
    for shape in data["shapes"]:
        grid, mat = grids.get(shape["name"]), shape["material"]
        if grid is not None and "reflectance" in mat:
            value = mat.pop("reflectance")
            mat["checks"] = [[value] * len(grid[0]) for _ in grid]
    return scenefile.from_data(data)


def _rel(a, b, names):
    return {k: {c: a[k][c] / b[k][c] - 1.0 for c in names} for k in a}


def _worst(rel):
    return max(abs(v) for d in rel.values() for v in d.values())


@pytest.mark.browser
def test_coloured_room_snapshot_agrees_with_the_preview_per_channel(rgb_room, record):
    """``coloured_room("rgb")`` at 64² on the default room's tessellation: every wall and patch within 4% of the
    preview in X, Y and Z (measured: within 1.5%, the roof).

    As given, its uniform walls get 4×4 sub-quads each, so near the lamps the bake's interpolated direct light
    (which the viewer draws) is far from the preview's per-pixel one: roof +48%, left +23% (measured; the
    viewer is within 0.01-4.6% of the bake looked up at the same pixels there). That is the bake's tessellation,
    not colour, so the walls are given the default room's check grids, each cell the wall's one RGB value."""
    from exporters.preview import render_preview

    room = _gridded(rgb_room)
    seen = tier("viewer").render(room, ViewerOptions(frames=2, cache_dir=_cache()))
    prev = render_preview(room, cache_dir=_cache())
    assert seen.channels == ("X", "Y", "Z") == prev.channels  # colour's default: XYZ
    assert seen.colour.shape == (3, 64, 64) and seen.colour.dtype == np.float32
    a, b = _region_means(seen, "XYZ"), _region_means(prev, "XYZ")
    assert len(a) >= 10 and a.keys() == b.keys()
    rel = _rel(a, b, "XYZ")
    record(**{f"{k}.{c}": round(v, 5) for k, d in rel.items() for c, v in d.items()})
    assert _worst(rel) <= REGION_RTOL, rel
    # the floor is orange: its channels differ, so a page drawing grey (or one channel thrice) fails here
    assert a["floor"]["X"] > 1.5 * a["floor"]["Z"]
    assert "colour (viewer)" in {x.item for x in seen.approximations}


@pytest.mark.browser
def test_grey_scene_given_in_rgb_gives_the_grey_viewers_luminance(small_room):
    coloured = _in_rgb(small_room)
    assert coloured.colour_model == "rgb"
    opts = ViewerOptions(frames=2, cache_dir=_cache(), channels="RGB")
    grey = tier("viewer").render(small_room, ViewerOptions(frames=2, cache_dir=_cache()))
    rgb = tier("viewer").render(coloured, opts)
    y = (rgb_to_xyz("linear-rec709")[1] @ rgb.colour.reshape(3, -1).astype(np.float64)).reshape(grey.luminance.shape)
    diff = np.abs(y - grey.luminance)
    assert diff.max() <= 1e-4 * max(1.0, float(grey.luminance.max())), diff.max()
    assert np.median(diff / np.maximum(grey.luminance, 1e-6)) < 1e-5
    assert rgb.colour[0].mean() > rgb.colour[2].mean()  # the equal-energy white's RGB is (1.205, 0.948, 0.909)·Y


def test_viewer_refuses_lms_and_mixed_colour_rooms_in_one_line(tmp_path, small_room):
    path = tmp_path / "room.json"
    scenefile.save(small_room, path)
    r = run_cli("view", path, "--snapshot", tmp_path / "v", "--channels", "LMS")
    assert r.returncode == 2 and r.stderr.strip() == (
        "error: --channels: the viewer cannot give LMS: it draws linear Rec. 709 R, G, B (use XYZ or RGB)"
    )
    assert list(tmp_path.iterdir()) == [path]
    data = scenefile.to_data(small_room)
    lamp = {**data["lights"][0], "name": "warm_lamp", "radiance": {"rgb": [1.0, 0.5, 0.2]}}
    data.update(version=2, reflected_lighting={"name": "warm", "objects": ["sphere1"], "lights": [lamp]})
    mixed = scenefile.from_data(data)
    with pytest.raises(SceneError, match="one colour model") as e:
        view.check_supported(mixed)
    assert "\n" not in str(e.value) and "own room is mono and the reflected one rgb" in str(e.value)


# --------------------------------------------------------------------------- the baked glTF and the contract


@pytest.fixture(scope="module", params=["rgb", "spectral"])
def colour_glb(request, tmp_path_factory):
    scene = coloured_room(request.param, width=32, height=32)
    b, _ = cached_bake(scene, _cache())
    path = tmp_path_factory.mktemp("baked") / f"{request.param}.glb"
    gltf.write_baked(scene, path, b)
    return scene, b, path


def test_colour_baked_glb_is_valid_and_carries_the_exact_rgb(colour_glb):
    scene, b, path = colour_glb
    (report,) = validate_gltf([path])
    assert (report["issues"]["numErrors"], report["issues"]["numWarnings"]) == (0, 0), issues_text(report)
    doc, binary = gltf.decode(path.read_bytes())
    nodes = {n["name"]: n for n in doc["nodes"] if "mesh" in n}
    floor = b.faces_of([o.name for o in scene.objects].index("floor") + 1)[0]
    prim = doc["meshes"][nodes["floor"]["mesh"]]["primitives"][0]
    exact = gltf.accessor(doc, binary, prim["attributes"]["_RADIANCE"])
    col = gltf.accessor(doc, binary, prim["attributes"]["COLOR_0"])
    rgb = gltf.baked_rgb(b.channels, floor.radiance)
    assert exact.shape == (len(floor.positions), 3)
    np.testing.assert_array_equal(exact, rgb.astype(np.float32))
    np.testing.assert_array_equal(col, np.clip(rgb, 0, 1).astype(np.float32))
    # the floor is orange: R above G above B, and its Y is the bake's (spectral: from the bands directly)
    y = rgb @ rgb_to_xyz("linear-rec709")[1]
    np.testing.assert_allclose(y, b.channels.to_channels(floor.radiance, "Y")[1], rtol=1e-12)
    assert (rgb[:, 0] > rgb[:, 1]).all() and (rgb[:, 1] > rgb[:, 2]).all()
    extras = doc["extras"]["scene_ir"]
    BakedDocumentExtras.model_validate(extras)
    colour = BakedColour.model_validate(extras["baked"]["colour"])
    assert (colour.model, colour.bake_channels) == (b.channels.model, b.channels.n)
    items = {a["item"] for a in extras["approximations"]}
    assert f"colour ({'RGB' if colour.model == 'rgb' else 'spectral'} scene, baked)" in items


def test_cli_export_baked_writes_colour(tmp_path):
    path = tmp_path / "room.json"
    scenefile.save(coloured_room("rgb", width=16, height=16), path)
    r = run_cli("export", path, "-o", tmp_path / "room.glb", "--baked")
    assert r.returncode == 0, r.stderr
    assert "colour (RGB scene, baked)" in r.stdout
    doc, _ = gltf.decode((tmp_path / "room.glb").read_bytes())
    assert doc["extras"]["scene_ir"]["baked"]["colour"]["channels"] == ["R", "G", "B"]


def test_schema_validates_colour_and_grey_viewer_json(rgb_room, small_room):
    import jsonschema

    schema = {**contract_schema(), "$ref": "#/$defs/ViewerConfig"}
    for scene in (rgb_room, coloured_room("spectral", width=64, height=64), small_room):
        b, _ = cached_bake(scene, _cache())
        config = json.loads(view.site_files(scene, b)["viewer.json"])
        jsonschema.validate(config, schema)
        ViewerConfig.model_validate(config)
        if scene.colour_model == "mono":
            assert "colour" not in config and isinstance(config["lamps"][0]["radiance"], float)
            continue
        assert config["colour"]["channels"] == ["R", "G", "B"] and len(config["environment"]) == 3
        lamp = np.array(config["lamps"][0]["radiance"])
        assert lamp[0] > lamp[2]  # 3000 K lamps are reddish
        bad = {**config, "colour": {**config["colour"], "space": "linear-rec2020"}}
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


@pytest.mark.browser
def test_cli_snapshot_writes_xyz_that_compare_reads_per_channel(tmp_path):
    """``view --snapshot`` of a colour scene writes an XYZ bundle (the default) that ``compare`` compares per
    channel against the preview's; ``--channels RGB`` writes R, G, B."""
    from scene_ir.bundle import read_bundle

    path = tmp_path / "room.json"
    scenefile.save(coloured_room("rgb", width=32, height=32), path)
    assert run_cli("preview", path, "-o", tmp_path / "prev").returncode == 0
    r = run_cli("view", path, "--snapshot", tmp_path / "view", "--frames", "2")
    assert r.returncode == 0, r.stderr
    shot = read_bundle(tmp_path / "view.exr")
    assert shot.channels == ("X", "Y", "Z") and shot.colour.shape == (3, 32, 32)
    sidecar = json.loads((tmp_path / "view.json").read_text())
    assert sidecar["channels"] == ["X", "Y", "Z"] and "chromaticity" in sidecar["regions"]["back"]
    r = run_cli("compare", tmp_path / "prev.exr", tmp_path / "view.exr", "--scene", path, "-o", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    cmp = json.loads((tmp_path / "cmp.json").read_text())
    assert set(cmp["regions"]["back"]["channels"]) == {"X", "Y", "Z"} and "colour" in cmp
    r = run_cli("view", path, "--snapshot", tmp_path / "rgb", "--frames", "2", "--channels", "RGB")
    assert r.returncode == 0, r.stderr
    assert read_bundle(tmp_path / "rgb.exr").channels == ("R", "G", "B")


@pytest.mark.browser
def test_colour_stereo_pair_reads_each_eye_in_rgb_and_the_anaglyph_is_each_eyes_y():
    pair = _in_rgb(snyder2005(width=48, height=48, interocular=0.3, screen_distance=6.0))
    b, _ = cached_bake(pair, _cache())
    rep = view.snapshot_served(view.serve(view.site_files(pair, b)), frames=2)
    assert rep["error"] is None and rep["console"] == [], rep
    assert rep["channels"] == ("R", "G", "B") and rep["views"]["left"].shape == (48, 48, 3)
    y = {e: rep["views"][e].astype(np.float64) @ rgb_to_xyz("linear-rec709")[1] for e in ("left", "right")}
    assert np.abs(y["left"] - y["right"]).max() > 0.01  # the eyes differ, so the check below can fail
    for c, eye in enumerate(("left", "right", "right")):
        np.testing.assert_allclose(rep["anaglyph"][..., c], y[eye], atol=1e-6)
    assert " G " in rep["probe"]["modes"]["anaglyph"]["hud"]  # the read-out is per channel in every mode
