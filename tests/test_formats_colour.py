"""Formats in colour (issue #29 ask 2): glTF and USD write colour as linear Rec. 709 RGB and read it back exactly.

* scene-ir's own files round-trip to the same IR: RGB values and spectra (kept in extras / customData);
* the files stay valid (Khronos glTF-Validator, UsdValidation);
* foreign-like files (a glb built with pygltflib, no extras; a DCC-shaped USD stage) import their colours: factors,
  sRGB textures decoded per channel, coloured lights, and USD colour temperature as a blackbody;
* grey-looking colours stay grey numbers.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

import exporters
from exporters import gltf, usd
from scene_ir import scenefile as sf
from scene_ir.camera import RenderHints
from scene_ir.colour import (
    Blackbody,
    RGBEmission,
    RGBReflectance,
    SampledReflectance,
    colour_values,
    luminance,
    rgb_to_xyz,
)
from scene_ir.colour_io import light_split, written_rgb
from scene_ir.colour_room import checker_spectrum
from scene_ir.images import srgb_decode
from scene_ir.ir import (
    Diffuse,
    DirectionalLight,
    Plastic,
    PointLight,
    Rectangle,
    Scene,
    Sphere,
    SphereLight,
    UniformEnvironment,
    replace,
)
from scene_ir.snyder2005 import room_camera, snyder2005
from tests.helpers import assert_scene_close, issues_text, validate_gltf

RGB = {"rgb": [0.8, 0.3, 0.1]}
FORMATS = [".glb", ".gltf", ".usda"]


def _rect(name, center, u, v, material):
    return Rectangle(name=name, role="wall", center=center, u=u, v=v, material=material)


def rgb_scene() -> Scene:
    """Uniform RGB walls, an RGB check grid (with one grey cell), an RGB plastic sphere, an RGB point light, an RGB
    directional light, a blackbody sphere light and an RGB environment."""
    checks = ((RGB, {"rgb": [0.1, 0.6, 0.9]}, 0.5), ({"rgb": [0.2, 0.2, 0.7]}, {"rgb": [0.9, 0.8, 0.05]}, RGB))
    shapes = (
        _rect("floor", (0, -5, -8), (5, 0, 0), (0, 0, -5), Diffuse(reflectance={"rgb": [0.6, 0.5, 0.2]})),
        _rect("back", (0, 0, -13), (5, 0, 0), (0, 5, 0), Diffuse(checks=checks)),
        _rect("left", (-5, 0, -8), (0, 0, -5), (0, 5, 0), Diffuse(reflectance=0.5, two_sided=True)),
        Sphere(name="ball", center=(1, -4, -9), radius=1.0, material=Plastic(diffuse_reflectance=RGB)),
    )
    lights = (
        SphereLight(name="lamp", center=(-2, 3, -8), radius=0.625, radiance={"blackbody": 3000, "luminance": 3.0}),
        PointLight(name="bulb", position=(2, 3, -6), intensity={"rgb": [4.0, 2.5, 1.0]}),
        DirectionalLight(name="sun", direction=(0.0, -0.6, -0.8), irradiance={"rgb": [0.3, 0.35, 0.5]}),
    )
    return Scene(
        name="rgb_room",
        shapes=shapes,
        lights=lights,
        environment=UniformEnvironment(radiance={"rgb": [0.02, 0.03, 0.05]}),
        camera=room_camera(64, 64),
        render=RenderHints(spp=16),
    )


def spectral_scene() -> Scene:
    """The same room with reflectance spectra (ColorChecker), a sampled light spectrum, an illuminant and RGB in
    another space."""
    orange, foliage = (checker_spectrum(n) for n in ("orange", "foliage"))
    s = rgb_scene()
    d = sf.to_data(s)
    d["shapes"][0]["material"]["reflectance"] = {"spectrum": [list(p) for p in orange]}
    d["shapes"][1]["material"]["checks"][0][0] = {"spectrum": [list(p) for p in foliage]}
    d["shapes"][3]["material"]["diffuse_reflectance"] = {"rgb": [0.5, 0.2, 0.1], "space": "linear-rec2020"}
    d["lights"][1]["intensity"] = {"spectrum": [[380, 0.2], [550, 1.0], [780, 0.4]], "luminance": 2.0}
    d["lights"][2]["irradiance"] = {"illuminant": "D65", "luminance": 0.4}
    d["environment"]["radiance"] = {"illuminant": "A", "luminance": 0.03}
    return sf.from_data(d)


def _colours(scene: Scene) -> list:
    return [(label, path, value) for label, path, value in colour_values(scene)]


def _check_exact_colours(back: Scene, scene: Scene, ext: str) -> Scene:
    """Every colour value the same IR value (scene equality of the colours), the rest within float32; returns
    ``back`` with the directional light's direction (float64 rounding through its quaternion) set to the scene's."""
    sun, want = back.get("sun"), scene.get("sun").direction
    assert np.allclose(sun.direction, want, rtol=0, atol=1e-15)
    back = replace(back, lights=tuple(replace(lt, direction=want) if lt is sun else lt for lt in back.lights))
    assert _colours(back) == _colours(scene), ext
    for a, b in zip(back.objects, scene.objects, strict=True):
        assert getattr(a, "material", None) == getattr(b, "material", None) or ext == ".usda", (ext, a.name)
    assert back.lights == scene.lights and back.environment == scene.environment
    assert_scene_close(back, scene)
    return back


@pytest.fixture(scope="module", params=["rgb", "spectral"])
def coloured(request, tmp_path_factory):
    scene = rgb_scene() if request.param == "rgb" else spectral_scene()
    d = tmp_path_factory.mktemp(f"colour_{request.param}")
    files = {}
    for ext in FORMATS:
        files[ext] = d / f"room{ext}"
        exporters.export(scene, files[ext])
    return scene, files


@pytest.mark.parametrize("ext", FORMATS)
def test_coloured_scenes_round_trip_exactly(coloured, ext):
    scene, files = coloured
    back = exporters.import_scene(files[ext])
    assert back.colour_model == scene.colour_model
    back = _check_exact_colours(back, scene, ext)
    if ext != ".usda":  # glTF keeps every number exactly (USD's float32 camera apertures and ior excepted)
        assert sf.scene_hash(back) == sf.scene_hash(scene)


def test_grey_cells_and_white_lights_stay_grey(coloured):
    scene, files = coloured
    back = exporters.import_scene(files[".glb"])
    assert back.get("left").material.reflectance == 0.5
    assert back.get("back").material.checks[0][2] == 0.5


def test_coloured_gltf_holds_linear_rec709_rgb_and_is_valid(coloured):
    scene, files = coloured
    reports = validate_gltf([files[".glb"], files[".gltf"]])
    for r in reports:
        i = r["issues"]
        assert (i["numErrors"], i["numWarnings"]) == (0, 0), (r["file"], issues_text(r))
    doc = json.loads(files[".gltf"].read_text())
    floor = next(m for m in doc["materials"] if m["name"] == "floor")
    want = written_rgb(scene.get("floor").material.reflectance, True)
    assert floor["pbrMetallicRoughness"]["baseColorFactor"][:3] == [float(c) for c in want]
    lights = {lt["name"]: lt for lt in doc["extensions"]["KHR_lights_punctual"]["lights"]}
    bulb = lights["bulb"]
    assert max(bulb["color"]) == 1.0 and min(bulb["color"]) >= 0.0
    rgb = written_rgb(scene.get("bulb").intensity)
    assert np.allclose(np.multiply(bulb["color"], bulb["intensity"]), rgb, rtol=1e-15, atol=0)
    lamp = next(m for m in doc["materials"] if m["name"] == "lamp")
    strength = lamp["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"]
    assert np.allclose(np.multiply(lamp["emissiveFactor"], strength), written_rgb(scene.get("lamp").radiance))
    items = [a["item"] for a in doc["extras"]["scene_ir"]["approximations"]]
    assert "colour" in items and (("spectra and other RGB spaces" in items) == (scene.colour_model == "spectral"))


def test_coloured_usd_is_valid_and_holds_rgb(coloured):
    from pxr import Usd, UsdGeom, UsdLux

    scene, files = coloured
    stage = Usd.Stage.Open(str(files[".usda"]))
    assert usd.validate(stage) == []
    lt = UsdLux.SphereLight(stage.GetPrimAtPath("/World/bulb"))
    rgb = np.asarray(lt.GetColorAttr().Get()) * lt.GetIntensityAttr().Get() / 4.0
    assert np.allclose(rgb, written_rgb(scene.get("bulb").intensity), rtol=2e-7)
    colours = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/World/back")).GetDisplayColorAttr().Get())
    cells = [written_rgb(x, True) for row in scene.get("back").material.values for x in row]
    assert np.array_equal(np.unique(colours, axis=0), np.unique(np.float32(cells), axis=0))


def test_the_importer_follows_the_files_rgb_not_stale_extras(tmp_path):
    """An exact value whose RGB no longer matches the file's content is ignored: the content wins."""
    scene = rgb_scene()
    doc, binary = gltf.to_gltf(scene)
    floor = next(m for m in doc["materials"] if m["name"] == "floor")
    floor["pbrMetallicRoughness"]["baseColorFactor"][:3] = [0.25, 0.5, 0.75]
    p = tmp_path / "edited.glb"
    p.write_bytes(gltf.encode_glb(doc, binary))
    assert gltf.read(p).get("floor").material.reflectance == RGBReflectance(rgb=(0.25, 0.5, 0.75))


def test_spectra_are_written_as_their_rec709_rgb():
    """Reflectance spectra under E divided by E's RGB (a flat spectrum v stays (v, v, v)); lights by the inverse
    matrix (their XYZ exactly)."""
    v = SampledReflectance(spectrum=((380, 0.4), (780, 0.4)))
    assert np.allclose(written_rgb(v, True), 0.4, rtol=1e-12)
    bb = Blackbody(blackbody=3000, luminance=2.0)
    assert np.allclose(rgb_to_xyz("linear-rec709") @ written_rgb(bb), bb.xyz(), rtol=1e-12)
    intensity, colour = light_split(written_rgb(bb))
    assert max(colour) == 1.0 and intensity == pytest.approx(float(np.max(written_rgb(bb))))


# --------------------------------------------------------------------------- foreign-like files


def _png(codes: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(codes.astype(np.uint8), mode="RGB").save(buf, format="PNG")
    return buf.getvalue()


def _foreign_glb(path) -> dict:
    """A glb as another tool writes it (pygltflib, no extras): a coloured factor wall, an sRGB colour texture wall of
    2x3 checks (nearest), a coloured point light, a camera."""
    import pygltflib as G

    codes = np.array([[[200, 40, 30], [30, 160, 60], [90, 90, 90]], [[10, 20, 250], [250, 220, 0], [128, 64, 32]]])
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=np.float32)  # image row 0 at the top (+v)
    idx = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint32)
    png = _png(codes)
    blob = quad.tobytes() + uv.tobytes() + idx.tobytes() + png
    offs = np.cumsum([0, quad.nbytes, uv.nbytes, idx.nbytes]).tolist()
    views = [
        G.BufferView(buffer=0, byteOffset=offs[0], byteLength=quad.nbytes, target=34962),
        G.BufferView(buffer=0, byteOffset=offs[1], byteLength=uv.nbytes, target=34962),
        G.BufferView(buffer=0, byteOffset=offs[2], byteLength=idx.nbytes, target=34963),
        G.BufferView(buffer=0, byteOffset=offs[3], byteLength=len(png)),
    ]
    accessors = [
        G.Accessor(bufferView=0, componentType=5126, count=4, type="VEC3", min=[-1, -1, 0], max=[1, 1, 0]),
        G.Accessor(bufferView=1, componentType=5126, count=4, type="VEC2"),
        G.Accessor(bufferView=2, componentType=5125, count=6, type="SCALAR"),
    ]
    matte = {"KHR_materials_specular": {"specularFactor": 0.0}}
    pbr = {"metallicFactor": 0.0, "roughnessFactor": 1.0}
    materials = [
        G.Material(name="red", pbrMetallicRoughness=G.PbrMetallicRoughness(baseColorFactor=[0.7, 0.2, 0.1, 1], **pbr)),
        G.Material(
            name="checks",
            pbrMetallicRoughness=G.PbrMetallicRoughness(baseColorTexture=G.TextureInfo(index=0), **pbr),
        ),
    ]
    for m in materials:
        m.extensions = dict(matte)
    attrs = G.Attributes(POSITION=0, TEXCOORD_0=1)
    meshes = [G.Mesh(primitives=[G.Primitive(attributes=attrs, indices=2, material=k)]) for k in (0, 1)]
    nodes = [
        G.Node(name="floor", mesh=0, matrix=[4, 0, 0, 0, 0, 0, -4, 0, 0, 4, 0, 0, 0, -4, -8, 1]),
        G.Node(name="back", mesh=1, matrix=[3, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0, 0, -12, 1]),
        G.Node(name="bulb", translation=[0, 3, -8], extensions={"KHR_lights_punctual": {"light": 0}}),
        G.Node(name="cam", camera=0, translation=[0, 0, 5]),
    ]
    light = {"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 8.0}
    doc = G.GLTF2(
        asset=G.Asset(version="2.0", generator="a foreign tool"),
        scene=0,
        scenes=[G.Scene(nodes=[0, 1, 2, 3])],
        nodes=nodes,
        meshes=meshes,
        materials=materials,
        textures=[G.Texture(source=0, sampler=0)],
        samplers=[G.Sampler(magFilter=9728, minFilter=9728)],
        images=[G.Image(bufferView=3, mimeType="image/png")],
        cameras=[G.Camera(type="perspective", perspective=G.Perspective(yfov=0.8, aspectRatio=1.0, znear=0.1))],
        accessors=accessors,
        bufferViews=views,
        buffers=[G.Buffer(byteLength=len(blob))],
        extensions={"KHR_lights_punctual": {"lights": [light]}},
        extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular"],
    )
    doc.set_binary_blob(blob)
    doc.save_binary(str(path))
    return {"codes": codes, "light": light}


def test_a_foreign_coloured_glb_imports_its_colours(tmp_path):
    p = tmp_path / "foreign.glb"
    made = _foreign_glb(p)
    (report,) = validate_gltf([p])
    assert report["issues"]["numErrors"] == 0, issues_text(report)
    scene = gltf.read(p)
    assert scene.get("floor").material.reflectance == RGBReflectance(rgb=(0.7, 0.2, 0.1))
    checks = scene.get("back").material.checks
    assert len(checks) == 2 and len(checks[0]) == 3
    for i in range(2):
        for j in range(3):
            want = srgb_decode(made["codes"][1 - i, j] / 255.0)  # grid row 0 at -v: the image's bottom row
            got = checks[i][j]
            if want[0] == want[1] == want[2]:
                assert got == want[0]  # grey codes stay a grey number
            else:
                assert got == RGBReflectance(rgb=tuple(float(x) for x in want))
    assert scene.get("bulb").intensity == RGBEmission(rgb=(8.0, 4.0, 2.0))  # colour x intensity, exact


def _foreign_usd(tmp_path):
    """A DCC-shaped stage (Z up, cm, textures, normalized SphereLights) of the default room, then coloured: a
    coloured sRGB texture on the floor, a coloured diffuseColor on the comparison patch, one lamp at 3000 K
    (enableColorTemperature) and one of colour (1, 0.5, 0.25)."""
    from PIL import Image
    from pxr import Gf, Usd, UsdLux, UsdShade

    from tests.third_party.usd_dcc import write_dcc_usd

    room = snyder2005(width=32, height=32)
    path = write_dcc_usd(room, tmp_path / "dcc.usda")
    rows, cols = room.get("floor").material.cells
    rng = np.random.default_rng(3)
    codes = rng.integers(20, 240, size=(rows, cols, 3)).astype(np.uint8)
    Image.fromarray(codes, mode="RGB").save(tmp_path / "dcc.floor.png")
    stage = Usd.Stage.Open(str(path))
    surf = UsdShade.Shader(stage.GetPrimAtPath("/World/Looks/comparisonMat/PreviewSurface"))
    surf.GetInput("diffuseColor").Set(Gf.Vec3f(0.6, 0.4, 0.2))
    left = UsdLux.SphereLight(stage.GetPrimAtPath("/World/light_left/light_leftLight"))
    left.CreateEnableColorTemperatureAttr(True)
    left.CreateColorTemperatureAttr(3000.0)
    UsdLux.SphereLight(stage.GetPrimAtPath("/World/light_right/light_rightLight")).GetColorAttr().Set(
        Gf.Vec3f(1.0, 0.5, 0.25)
    )
    stage.Save()
    return room, path, codes


def test_a_foreign_coloured_usd_imports_colour_and_colour_temperature(tmp_path):
    room, path, codes = _foreign_usd(tmp_path)
    scene, rep = usd.read(path, report=True)
    floor = scene.get("floor").material
    got = np.array([[written_rgb(x, True) for x in row] for row in floor.values])
    want = srgb_decode(codes[::-1] / 255.0)  # image row 0 at the top (+v), grid row 0 at -v
    assert np.allclose(got, want, rtol=1e-12, atol=0), np.abs(got - want).max()
    patch = scene.get("comparison").material.reflectance
    assert np.allclose(patch.rgb, (0.6, 0.4, 0.2), rtol=1e-7)
    lamp = scene.get("light_left").radiance
    assert isinstance(lamp, Blackbody) and lamp.blackbody == 3000.0
    assert lamp.luminance == pytest.approx(3.0, rel=1e-6)  # UsdLux's blackbody colour has luminance 1
    assert any("3000 K read as Planck's blackbody" in a.approximation for a in rep.approximations)
    right = scene.get("light_right").radiance
    assert np.allclose(right.rgb, (3.0, 1.5, 0.75), rtol=1e-6)
    assert scene.colour_model == "spectral"


@pytest.mark.slow
def test_a_colour_temperature_under_a_coloured_colour_is_their_rgb_product(tmp_path):
    """A colour temperature under a coloured inputs:color is their product in RGB (UsdLux's definition)."""
    from pxr import Gf, Usd, UsdLux

    room, path, _ = _foreign_usd(tmp_path)
    stage = Usd.Stage.Open(str(path))
    left = UsdLux.SphereLight(stage.GetPrimAtPath("/World/light_left/light_leftLight"))
    left.GetColorAttr().Set(Gf.Vec3f(1.0, 0.8, 0.8))
    stage.Save()
    lamp = usd.read(path).get("light_left").radiance
    bb = written_rgb(Blackbody(blackbody=3000.0))
    assert np.allclose(lamp.rgb, 3.0 * np.array([1.0, 0.8, 0.8]) * bb, rtol=1e-6)
    assert luminance(lamp) < 3.0


def test_grey_exports_keep_no_colour_records(room):
    """A grey scene's files carry no colour entries (they are bit-identical to before: tools/behaviour_hashes.py)."""
    doc, _ = gltf.to_gltf(room)
    assert "colour" not in [a["item"] for a in doc["extras"]["scene_ir"]["approximations"]]
    assert all("value" not in (m.get("extras") or {}).get("scene_ir", {}) for m in doc["materials"])
    assert all(lt["color"] == [1.0, 1.0, 1.0] for lt in doc["extensions"]["KHR_lights_punctual"]["lights"])
    assert math.isclose(luminance(room.lights[0].radiance), 3.0)
