"""glTF and USD through the kind registries: plastic rectangles, disks (written as meshes, the exact disk beside
them), a third-party tessellated disk recognised, and unknown kinds refused in one line."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

import exporters
from exporters import gltf, usd
from scene_ir import SceneError, snyder2005
from scene_ir.ir import Diffuse, Disk, Plastic, PointLight, replace
from scene_ir.recognize import ImportOptions
from tests.helpers import assert_scene_close, issues_text, validate_gltf

gltf_write = importlib.import_module("exporters.gltf.write")
usd_write = importlib.import_module("exporters.usd.write")


def _with_material(scene, name: str, material):
    return replace(scene, shapes=tuple(replace(s, material=material) if s.name == name else s for s in scene.shapes))


def _plastic_rooms():
    room = snyder2005(spheres=False)
    (std,) = [s.name for s in room.shapes if s.role == "standard_patch"]
    glossy = Plastic(diffuse_reflectance=0.3)
    return {"standard": _with_material(room, std, glossy), "floor": _with_material(room, "floor", glossy)}


DISKS = (
    Disk(name="dot", center=(0.3, 1.0, -4.0), normal=(0.0, 0.2, 2.0), radius=0.25, material=Diffuse(reflectance=0.4)),
    Disk(
        name="glossy_dot",
        role="comparison_patch",
        center=(-0.5, 1.2, -4.5),
        normal=(0.3, 0.1, 1.0),
        radius=0.2,
        material=Plastic(diffuse_reflectance=0.1),
    ),
    Disk(
        name="floor_dot",
        center=(1.0, -2.49, -6.0),
        normal=(0.0, 1.0, 0.0),
        radius=0.4,
        material=Diffuse(reflectance=0.8, two_sided=True),
    ),
)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("kinds")
    room = snyder2005(spheres=False)
    scenes = {**_plastic_rooms(), "disks": replace(room, shapes=room.shapes + DISKS)}
    out = {}
    for tag, scene in scenes.items():
        for ext in (".glb", ".usda"):
            out[tag, ext] = d / f"{tag}{ext}"
            exporters.export(scene, out[tag, ext])
    return scenes, out


def test_plastic_rectangles_and_disks_are_khronos_validator_clean(files):
    _, out = files
    reports = validate_gltf([p for (_, ext), p in out.items() if ext == ".glb"])
    assert len(reports) == 3
    for r in reports:
        assert (r["issues"]["numErrors"], r["issues"]["numWarnings"]) == (0, 0), (r["file"], issues_text(r))


def test_plastic_rectangles_and_disks_are_usd_validation_clean(files):
    from pxr import Usd

    _, out = files
    for (_, ext), p in out.items():
        if ext == ".usda":
            assert usd.validate(Usd.Stage.Open(str(p))) == [], p


@pytest.mark.parametrize("tag", ["standard", "floor"])
@pytest.mark.parametrize("ext", [".glb", ".usda"])
def test_plastic_rectangles_round_trip(files, tag, ext):
    scenes, out = files
    back = exporters.import_scene(out[tag, ext])
    assert_scene_close(back, scenes[tag])
    plastic = [s for s in back.shapes if s.material.type == "plastic"]
    assert len(plastic) == 1 and plastic[0].type == "rectangle"
    if ext == ".glb":  # glTF holds the IR's float64 values: the rectangle comes back exactly
        assert plastic[0] == scenes[tag].get(plastic[0].name)


def test_plastic_rectangle_gets_the_plastic_material_and_record(files):
    scenes, _ = files
    doc, _ = gltf.to_gltf(scenes["floor"])
    (node,) = [n for n in doc["nodes"] if n.get("name") == "floor.quads"]
    mat = doc["materials"][doc["meshes"][node["mesh"]]["primitives"][0]["material"]]
    assert mat["pbrMetallicRoughness"]["roughnessFactor"] == 0.0
    assert mat["extensions"]["KHR_materials_ior"]["ior"] == pytest.approx(1.49 / 1.000277, rel=1e-15)
    assert "plastic" in [a.key for a in gltf.approximations(scenes["floor"])]
    assert "plastic" in [a.key for a in usd.approximations(scenes["floor"])]


@pytest.mark.parametrize("ext", [".glb", ".usda"])
def test_disks_round_trip_to_the_exact_disk(files, ext):
    scenes, out = files
    back, rep = exporters.import_scene(out["disks", ext], report=True)
    assert_scene_close(back, scenes["disks"])
    for disk in DISKS:
        got = back.get(disk.name)
        assert got.type == "disk"
        # centre, normal (as given, not normalised) and radius come back exactly from the extras / customData
        assert (got.center, got.normal, got.radius, got.role) == (disk.center, disk.normal, disk.radius, disk.role)
        if ext == ".glb":
            assert got == disk
    assert not [a for a in rep.approximations if "disk" in a.approximation]


def test_disk_record_states_the_meshes_true_area_error():
    room = replace(snyder2005(spheres=False), shapes=snyder2005(spheres=False).shapes + DISKS[:1])
    for mod, segments in ((gltf, gltf_write.DISK_SEGMENTS), (usd, usd_write.DISK_SEGMENTS)):
        (entry,) = [a for a in mod.approximations(room) if a.key == "disk-tessellation"]
        m = DISKS[0].mesh(*segments)
        p = m.world[m.triangles]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
        short = 1 - area / DISKS[0].area
        assert f"area {short:.3%} short" in entry.error
        assert short == pytest.approx(1 - math.sin(2 * math.pi / 64) * 64 / (2 * math.pi), rel=1e-9)
    assert "disk-tessellation" not in [a.key for a in gltf.approximations(snyder2005())]


def test_disk_extras_that_disagree_with_the_mesh_are_not_trusted(files, tmp_path):
    """A file whose extras say another disk than its mesh: the mesh is read (and the fit recorded)."""
    scenes, _ = files
    doc, binary = gltf.to_gltf(scenes["disks"])
    (node,) = [n for n in doc["nodes"] if n.get("name") == "dot"]
    node["extras"]["scene_ir"]["disk"]["radius"] = 0.5
    p = tmp_path / "edited.glb"
    p.write_bytes(gltf.encode_glb(doc, binary))
    back, rep = gltf.read(p, report=True)
    assert back.get("dot").radius == pytest.approx(0.25, rel=1e-7)
    assert any("tessellated disk (64 rim vertices)" in a.approximation for a in rep.approximations)


def _trimesh_fan_disk(path, center, normal, radius, segments=48):
    import trimesh
    from trimesh.visual.material import PBRMaterial

    n = np.asarray(normal, dtype=np.float64) / np.linalg.norm(normal)
    e1 = np.cross(n, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    phi = 2 * np.pi * np.arange(segments) / segments
    rim = center + radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    verts = np.vstack([center, rim])
    faces = np.array([(0, 1 + j, 1 + (j + 1) % segments) for j in range(segments)])
    mesh = trimesh.Trimesh(verts, faces, process=False)
    grey = PBRMaterial(name="grey", baseColorFactor=[0.5, 0.5, 0.5, 1.0], metallicFactor=0.0, roughnessFactor=1.0)
    mesh.visual = trimesh.visual.TextureVisuals(material=grey)
    sc = trimesh.Scene()
    sc.add_geometry(mesh, node_name="fan", geom_name="fan")
    sc.camera = trimesh.scene.Camera(name="camera", resolution=(64, 64), fov=(45.0, 45.0), z_near=0.05)
    sc.camera_transform = trimesh.transformations.translation_matrix([0.0, 0.0, 10.0])
    path.write_bytes(sc.export(file_type="glb"))
    return path


def test_a_fan_disk_written_by_trimesh_is_recognised_as_a_disk(tmp_path):
    center, normal, radius = np.array([0.5, -0.25, 1.0]), np.array([0.2, 0.3, 1.0]), 0.75
    p = _trimesh_fan_disk(tmp_path / "fan.glb", center, normal, radius)
    scene, rep = gltf.read(p, ImportOptions(environment=0.05, approximate=True), report=True)
    (disk,) = scene.shapes
    assert disk.type == "disk" and disk.material.type == "diffuse"
    # float32 vertices: the rim fixes the radius and centre to float32 rounding
    assert disk.radius == pytest.approx(radius, rel=2e-7)
    assert np.abs(np.subtract(disk.center, center)).max() < 2e-7
    assert np.dot(disk.unit_normal, normal / np.linalg.norm(normal)) == pytest.approx(1.0, abs=1e-12)
    (note,) = [a.approximation for a in rep.approximations if "tessellated disk" in a.approximation]
    short = 1 - math.sin(2 * math.pi / 48) * 48 / (2 * math.pi)
    assert "48 rim vertices" in note and f"{short:.3%} smaller" in note
    print(f"trimesh fan: radius error {disk.radius / radius - 1:.2e}, area {short:.3%} short: {note}")


def test_a_trimesh_cylinder_of_tiny_height_is_not_a_disk(tmp_path):
    import trimesh

    sc = trimesh.Scene()
    sc.add_geometry(trimesh.creation.cylinder(radius=0.5, height=1e-3, sections=48), node_name="can")
    sc.camera = trimesh.scene.Camera(name="camera", resolution=(64, 64), fov=(45.0, 45.0), z_near=0.05)
    sc.camera_transform = trimesh.transformations.translation_matrix([0.0, 0.0, 10.0])
    p = tmp_path / "can.glb"
    p.write_bytes(sc.export(file_type="glb"))
    with pytest.raises(SceneError) as exc:
        gltf.read(p, ImportOptions(environment=0.05, approximate=True))
    assert "node 'can'" in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("fn", "args"),
    [
        (lambda obj: gltf_write._node(obj, gltf_write._Builder((8, 4))), "glTF export"),
        (lambda obj: usd_write._prim(obj, None, "x"), "USD export"),
        (lambda obj: gltf_write._material(obj, DISKS[0], None), "glTF export"),
        (lambda obj: usd_write._look(obj, DISKS[0], None, "x", None, None), "USD export"),
    ],
)
def test_unknown_kinds_are_refused_in_one_line_naming_object_kind_and_format(fn, args):
    lamp = PointLight(name="bulb", position=(0.0, 1.0, 0.0), intensity=1.0)
    with pytest.raises(SceneError) as exc:
        fn(lamp)
    msg = str(exc.value)
    assert "\n" not in msg and "PointLight is not supported by the " + args in msg
    assert "point light 'bulb'" in msg or "disk 'dot'" in msg
