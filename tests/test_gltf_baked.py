"""The baked glTF: the core light bake as linear vertex radiance, unlit, for any glTF viewer."""

from __future__ import annotations

import json

import numpy as np
import pytest

from exporters import gltf
from scene_ir.bake import bake
from tests.helpers import issues_text, run_cli, validate_gltf

pytestmark = pytest.mark.slow  # the module's bake of the 64² room takes about 5 s, the CLI's another 6


@pytest.fixture(scope="module")
def baked(small_room, tmp_path_factory):
    d = tmp_path_factory.mktemp("baked")
    b = bake(small_room)
    gltf.write_baked(small_room, d / "room.glb", b)
    return d / "room.glb", b


def test_baked_glb_is_valid(baked):
    (report,) = validate_gltf([baked[0]])
    assert (report["issues"]["numErrors"], report["issues"]["numWarnings"]) == (0, 0), issues_text(report)


def test_vertex_colours_are_the_bakes_radiance(baked, small_room):
    path, b = baked
    doc, binary = gltf.decode(path.read_bytes())
    assert "KHR_materials_unlit" in doc["extensionsUsed"]
    nodes = {n["name"]: n for n in doc["nodes"] if "mesh" in n}
    front, back = b.faces_of([o.name for o in small_room.objects].index("mid_right") + 1)
    for face, name in ((front, "mid_right"), (back, "mid_right.back")):
        prim = doc["meshes"][nodes[name]["mesh"]]["primitives"][0]
        col = gltf.accessor(doc, binary, prim["attributes"]["COLOR_0"])
        exact = gltf.accessor(doc, binary, prim["attributes"]["_RADIANCE"])
        pos = gltf.accessor(doc, binary, prim["attributes"]["POSITION"])
        np.testing.assert_array_equal(exact, face.radiance.astype(np.float32))
        np.testing.assert_array_equal(col[:, 0], np.clip(face.radiance, 0, 1).astype(np.float32))
        eps = gltf.sheet_offset(small_room)  # two-sided: each sheet moved along its own normal
        np.testing.assert_array_equal(pos, (face.positions + eps * face.normals).astype(np.float32))
        assert doc["materials"][prim["material"]]["extensions"] == {"KHR_materials_unlit": {}}
    assert "floor.back" not in nodes  # one-sided: its black back is left out
    assert max(f.radiance.max() for f in b.faces if f.kind == "diffuse") > 1  # the roof by the lamps: clamped
    items = {a["item"] for a in doc["extras"]["scene_ir"]["approximations"]}
    assert {"lighting (baked)", "plastic spheres", "units"} <= items
    assert doc["extras"]["scene_ir"]["baked"]["settings"]["subdiv"] == b.settings.subdiv


def test_baked_extras_validate_against_the_viewer_contract_schema(baked):
    """Every mesh node's extras.scene_ir and the document's, against the schema the site writes."""
    import jsonschema

    from scene_ir.viewer_contract import VIEWER_CONTRACT_VERSION, FaceKind, contract_schema

    schema = contract_schema()
    doc, _ = gltf.decode(baked[0].read_bytes())
    extras = doc["extras"]["scene_ir"]
    assert extras["viewer_contract"] == VIEWER_CONTRACT_VERSION
    jsonschema.validate(extras, {**schema, "$ref": "#/$defs/BakedDocumentExtras"})
    faces = [n["extras"]["scene_ir"] for n in doc["nodes"] if "mesh" in n]
    for face in faces:
        jsonschema.validate(face, {**schema, "$ref": "#/$defs/FaceExtras"})
    assert {f["face"] for f in faces} == {"diffuse", "plastic", "emitter"}  # black backs are left out
    assert all(("plastic" in f) == (f["face"] == FaceKind.PLASTIC) for f in faces)
    bad = {**faces[0], "face": "glossy"}  # the schema can fail: a kind that is not a FaceKind
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, {**schema, "$ref": "#/$defs/FaceExtras"})


def test_two_sided_sheets_are_apart_and_face_outwards_one_sided_faces_stay(baked, small_room):
    """Cycles ignores back-face culling: coplanar front and back sheets z-fought (+1000%); now they are 2ε apart."""
    path, b = baked
    doc, binary = gltf.decode(path.read_bytes())
    nodes = {n["name"]: n for n in doc["nodes"] if "mesh" in n}
    eps = gltf.sheet_offset(small_room)
    assert 0 < eps < 1e-3 * 15  # 1e-4 of the room's diagonal (about 12 units)

    def sheet(name):
        prim = doc["meshes"][nodes[name]["mesh"]]["primitives"][0]
        pos = gltf.accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
        tri = gltf.accessor(doc, binary, prim["indices"]).reshape(-1, 3)
        n = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
        return pos, n / np.linalg.norm(n, axis=1, keepdims=True)

    rect = small_room.get("mid_right")
    for name, sign in (("mid_right", 1), ("mid_right.back", -1)):
        pos, n = sheet(name)
        assert np.allclose(n, sign * np.array(rect.normal), atol=1e-5)  # winding faces its own side
        assert np.allclose((pos - rect.center) @ rect.normal, sign * eps, atol=1e-6)
    pos, _ = sheet("floor")
    assert np.allclose((pos - small_room.get("floor").center) @ small_room.get("floor").normal, 0, atol=1e-6)
    items = {a["item"] for a in doc["extras"]["scene_ir"]["approximations"]}
    assert "two-sided surfaces" in items


def test_cli_export_baked_and_refused_import(tmp_path, small_room):
    from scene_ir import save

    save(small_room, tmp_path / "s.json")
    r = run_cli("export", tmp_path / "s.json", "-o", tmp_path / "baked.glb", "--baked")
    assert r.returncode == 0, r.stderr
    assert "lighting (baked)" in r.stdout
    r = run_cli("import", tmp_path / "baked.glb", "-o", tmp_path / "back.json")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "plain export" in r.stderr
    assert not (tmp_path / "back.json").exists()
    r = run_cli("export", tmp_path / "s.json", "-o", tmp_path / "baked.usda", "--baked")
    assert r.returncode == 2 and "--baked" in r.stderr
    doc = json.loads(json.dumps(gltf.decode((tmp_path / "baked.glb").read_bytes())[0]))
    assert doc["asset"]["version"] == "2.0"
