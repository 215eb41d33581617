"""What a reader must not drop silently: skins, morph targets, alpha cut-outs, animations, instanced USD
geometry, spot-shaped lights, lights of other kinds. Each is refused in one line or recorded."""

from __future__ import annotations

import copy
import re

import pytest

from exporters import gltf, usd
from exporters.gltf.container import encode_glb
from scene_ir import Camera, Diffuse, Rectangle, Scene, SceneError, UniformEnvironment, snyder2005
from scene_ir.recognize import ImportOptions, ImportRefused
from tests.helpers import run_cli


@pytest.fixture(scope="module")
def doc_and_bin():
    return gltf.to_gltf(snyder2005(spheres=False))


def _node(doc, name):
    return next(n for n in doc["nodes"] if n.get("name") == name)


def test_skins_and_morph_targets_are_refused_naming_the_node(doc_and_bin):
    doc, binary = doc_and_bin
    d = copy.deepcopy(doc)
    _node(d, "back.quads")["skin"] = 0
    with pytest.raises(SceneError, match="node 'back': is a skinned mesh"):
        gltf.import_gltf(d, binary)
    d = copy.deepcopy(doc)
    mesh = d["meshes"][_node(d, "back.quads")["mesh"]]
    mesh["primitives"][0]["targets"] = [{"POSITION": mesh["primitives"][0]["attributes"]["POSITION"]}]
    mesh["weights"] = [0.5]
    with pytest.raises(SceneError, match="node 'back': has morph targets with weights"):
        gltf.import_gltf(d, binary)
    mesh["weights"] = [0.0]  # a morph target at weight 0 leaves the base mesh: read
    assert gltf.import_gltf(d, binary)[0].get("back").type == "rectangle"


def test_animations_and_occlusion_are_recorded_and_refused_under_strict(doc_and_bin):
    doc, binary = doc_and_bin
    d = copy.deepcopy(doc)
    d["animations"] = [{"channels": [], "samplers": []}]
    d["materials"][0]["occlusionTexture"] = {"index": 0}
    _, rep = gltf.import_gltf(d, binary)
    texts = [a.text() for a in rep.approximations]
    assert any("animation(s) ignored" in t for t in texts) and any("occlusionTexture dropped" in t for t in texts)
    with pytest.raises(ImportRefused, match="--strict"):
        gltf.import_gltf(d, binary, options=ImportOptions(strict=True))


def test_unknown_required_extensions_and_spot_lights_are_refused(doc_and_bin):
    doc, binary = doc_and_bin
    d = copy.deepcopy(doc)
    d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    with pytest.raises(ImportRefused, match="extensionsRequired 'KHR_draco_mesh_compression'"):
        gltf.import_gltf(d, binary)
    d = copy.deepcopy(doc)
    lights = d["extensions"]["KHR_lights_punctual"]["lights"]
    lights.append({"type": "spot", "intensity": 1.0, "spot": {}})
    d["nodes"].append({"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}}})
    d["scenes"][0]["nodes"].append(len(d["nodes"]) - 1)
    with pytest.raises(ImportRefused, match="node 'lamp': a spot light"):
        gltf.import_gltf(d, binary)


def _room_stage(tmp_path, name="r"):
    from pxr import Usd

    p = tmp_path / f"{name}.usda"
    usd.write(snyder2005(spheres=False), p)
    return Usd.Stage.Open(str(p))


def test_instanced_usd_geometry_is_read_not_skipped(tmp_path):
    from pxr import Sdf, UsdGeom

    stage = _room_stage(tmp_path)
    layer = stage.GetRootLayer()
    # move the back wall into a prototype (a class) and instance it back in place
    UsdGeom.Xform.Define(stage, "/Proto")
    Sdf.CopySpec(layer, "/World/back", layer, "/Proto/back")
    stage.RemovePrim("/World/back")
    stage.GetPrimAtPath("/Proto").SetSpecifier(Sdf.SpecifierClass)
    inst = UsdGeom.Xform.Define(stage, "/World/back_inst").GetPrim()
    inst.GetReferences().AddInternalReference("/Proto")
    inst.SetInstanceable(True)
    assert inst.IsInstance()
    scene, rep = usd.import_usd(stage)
    assert "back" in [s.name for s in scene.shapes]
    assert any("back_inst" in ln.source for ln in rep.lines)


def test_usd_spot_lights_light_filters_and_other_light_types_are_refused(tmp_path):
    from pxr import UsdLux

    stage = _room_stage(tmp_path)
    lt = UsdLux.SphereLight.Define(stage, "/World/spot")
    UsdLux.ShapingAPI.Apply(lt.GetPrim()).CreateShapingConeAngleAttr(30.0)
    with pytest.raises(ImportRefused, match=r"prim </World/spot>: a shaped \(spot\) light, cone angle 30°"):
        usd.import_usd(stage)
    stage = _room_stage(tmp_path, "panel")
    UsdLux.RectLight.Define(stage, "/World/panel")
    with pytest.raises(ImportRefused, match=r"prim </World/panel>: a RectLight"):
        usd.import_usd(stage)


# --------------------------------------------------------------------------- broken files from elsewhere


def _quad_glb_parts():
    """A minimal one-quad scene as (document, binary)."""
    floor = Rectangle(name="floor", center=(0, 0, -3), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.5))
    cam = Camera(origin=(0, 0, 1), target=(0, 0, -3), up=(0, 1, 0), fov_deg=40, width=16, height=16)
    return gltf.to_gltf(Scene(name="quad", shapes=(floor,), environment=UniformEnvironment(radiance=1.0), camera=cam))


def _index_view_into_vertices(doc):
    prim = doc["meshes"][0]["primitives"][0]
    doc["accessors"][prim["indices"]]["bufferView"] = doc["accessors"][prim["attributes"]["POSITION"]]["bufferView"]
    return r"accessors\[2\]: indices has index \d+, the mesh has 4 vertices"


def _zero_yfov(doc):
    doc["cameras"][0]["perspective"]["yfov"] = 0
    return r"cameras\[0\]: perspective.yfov 0 is not in \(0, 3.14159\)"


@pytest.mark.parametrize("breakage", [_index_view_into_vertices, _zero_yfov], ids=["index_view", "yfov_0"])
def test_broken_glb_is_refused_in_one_line_by_the_cli(tmp_path, breakage):
    """Two crashes found on a minimal one-quad GLB (an IndexError and a TypeError, exit 1): now exit 2, one line."""
    import re

    doc, binary = _quad_glb_parts()
    d = copy.deepcopy(doc)
    pattern = breakage(d)
    src = tmp_path / "broken.glb"
    src.write_bytes(encode_glb(d, binary))
    out = tmp_path / "out.json"
    r = run_cli("import", src, "-o", out)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(lines) == 1 and lines[0].startswith(f"error: {src}: "), r.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.glb"]
    # the unbroken file imports: the error is the breakage's
    good = tmp_path / "good.glb"
    good.write_bytes(encode_glb(doc, binary))
    assert gltf.read(good).get("floor").type == "rectangle"


@pytest.mark.parametrize(
    "edit,message",
    [
        (
            lambda d: d["accessors"][0].__setitem__("count", 40),
            r"accessors\[0\]: count 40 needs 480 bytes, buffer view 0 has 48",
        ),
        (
            lambda d: d["bufferViews"][1].__setitem__("byteLength", 4000),
            r"bufferViews\[1\]: bytes 48..4048 lie outside buffer 0",
        ),
        (lambda d: d["accessors"][2].__setitem__("componentType", 9999), r"accessors\[2\]: componentType 9999"),
        (
            lambda d: d["nodes"][0].__setitem__("children", [7]),
            r"nodes\[0\]: children\[0\] 7 is out of range: the file has 3 nodes",
        ),
        (
            lambda d: d["nodes"][0]["matrix"].__setitem__(0, float("nan")),
            r"nodes\[0\]: matrix\[0\] nan is not a finite number",
        ),
        (
            lambda d: d["cameras"][0]["perspective"].__setitem__("znear", -1),
            r"cameras\[0\]: perspective.znear -1 is not in \(0, inf\)",
        ),
        (
            lambda d: d["meshes"][0]["primitives"][0]["attributes"].__setitem__("NORMAL", 2),
            r"attributes.NORMAL: accessor 2 is SCALAR",
        ),
    ],
)
def test_broken_gltf_documents_name_object_and_field(edit, message):
    doc, binary = _quad_glb_parts()
    d = copy.deepcopy(doc)
    edit(d)
    with pytest.raises(SceneError, match=message):
        gltf.import_gltf(d, binary)


def test_non_finite_vertex_data_is_refused():
    import struct

    doc, binary = _quad_glb_parts()
    bad = struct.pack("<f", float("nan")) + binary[4:]
    with pytest.raises(SceneError, match=r"accessors\[0\]: its data has 1 NaN or infinite values"):
        gltf.import_gltf(doc, bad)


def _usda(tmp_path, edit):
    p = tmp_path / "q.usda"
    floor = Rectangle(name="floor", center=(0, 0, -3), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.5))
    cam = Camera(origin=(0, 0, 1), target=(0, 0, -3), up=(0, 1, 0), fov_deg=40, width=16, height=16)
    usd.write(Scene(name="quad", shapes=(floor,), environment=UniformEnvironment(radiance=1.0), camera=cam), p)
    text = p.read_text()
    assert edit(text) != text, "the edit must find its line"
    p.write_text(edit(text))
    return p


@pytest.mark.parametrize(
    "edit,message",
    [
        (lambda t: t.replace("float focalLength = 50", "float focalLength = 0"), r"focalLength 0 is not in \(0, inf\)"),
        (lambda t: t.replace("metersPerUnit = 1", "metersPerUnit = 0"), r"stage: metersPerUnit 0 is not in \(0, inf\)"),
        (
            lambda t: re.sub(
                r"int\[\] faceVertexIndices = \[0, 1, (\d), \d\]", r"int[] faceVertexIndices = [0, 1, \1, 9]", t
            ),
            r"prim </World/floor>: faceVertexIndices has index 9, the mesh has 4 vertices",
        ),
        (
            lambda t: re.sub(
                r"int\[\] faceVertexIndices = \[0, 1, (\d), \d\]", r"int[] faceVertexIndices = [0, 1, \1]", t
            ),
            r"prim </World/floor>: faceVertexCounts sum to 4, faceVertexIndices has 3",
        ),
    ],
)
def test_broken_usd_names_prim_and_field(tmp_path, edit, message):
    p = _usda(tmp_path, edit)
    with pytest.raises(SceneError, match=message):
        usd.read(p)
