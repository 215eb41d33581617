"""What a reader must not drop silently: skins, morph targets, alpha cut-outs, animations, instanced USD
geometry, spot-shaped lights, lights of other kinds. Each is refused in one line or recorded."""

from __future__ import annotations

import copy

import pytest

from exporters import gltf, usd
from scene_ir import SceneError, snyder2005
from scene_ir.recognize import ImportOptions, ImportRefused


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
