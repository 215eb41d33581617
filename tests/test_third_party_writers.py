"""The third-party writers (tests/third_party/) make what they claim: validator-clean files, each check's texel
where the IR has the check, units, lights and cameras as documented. three.js runs once per session."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import issues_text, validate_gltf
from tests.third_party import threejs, usd_dcc
from tests.third_party.common import srgb_codes
from tests.third_party.gltf_read import accessor, image, node_matrix, read_glb

F32 = 2.0**-23


# --------------------------------------------------------------------------- fixtures (threejs_out, trimesh_out, usd_out:
# tests/conftest.py, shared with the importer tests)


@pytest.fixture(scope="module")
def gltf_reports(threejs_out, trimesh_out):
    paths = [*threejs_out[0].values(), trimesh_out[0]]
    return {r["file"]: r for r in validate_gltf(paths)}


# --------------------------------------------------------------------------- glTF helpers


def _world(doc):
    """World matrix of every node index."""
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", ())}

    def world(i):
        m = node_matrix(doc["nodes"][i])
        return world(parent[i]) @ m if i in parent else m

    return {i: world(i) for i in range(len(doc["nodes"]))}


def _mesh_node(doc, name):
    (i,) = [i for i, n in enumerate(doc["nodes"]) if n.get("name") == name and "mesh" in n]
    return i


def _prim_world(doc, binary, name):
    """(world positions, primitive, node) of the mesh node ``name``."""
    i = _mesh_node(doc, name)
    prim = doc["meshes"][doc["nodes"][i]["mesh"]]["primitives"][0]
    p = accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
    w = _world(doc)[i]
    return (w[:3, :3] @ p.T).T + w[:3, 3], prim, doc["nodes"][i]


def _rect_st(rect, pts):
    """IR local (s, t) of world points on ``rect``."""
    c, u, v = (np.asarray(a) for a in (rect.center, rect.u, rect.v))
    return np.column_stack([(pts - c) @ u / (u @ u), (pts - c) @ v / (v @ v)])


def _cell_blocks(rect, vertex_st, vertex_uv, img, origin_top=True):
    """For each IR cell: the image texels its footprint covers, found through the file's own texture coordinates."""
    rows, cols = rect.material.grid.shape
    fit, *_ = np.linalg.lstsq(np.column_stack([vertex_st, np.ones(len(vertex_st))]), vertex_uv, rcond=None)
    h, w = img.shape[:2]
    out = np.empty((rows, cols), dtype=object)
    for i in range(rows):
        for j in range(cols):
            corners = np.array([[-1 + 2 * (j + a) / cols, -1 + 2 * (i + b) / rows, 1] for a in (0, 1) for b in (0, 1)])
            uv = corners @ fit
            x = uv[:, 0] * w
            y = (uv[:, 1] if origin_top else 1 - uv[:, 1]) * h
            x0, x1, y0, y1 = (int(round(f(a))) for f, a in ((min, x), (max, x), (min, y), (max, y)))
            out[i, j] = img[y0:y1, x0:x1, 0]
    return out


def _gltf_cells(doc, binary, rect):
    pts, prim, _ = _prim_world(doc, binary, rect.name)
    tex = doc["materials"][prim["material"]]["pbrMetallicRoughness"]["baseColorTexture"]
    img = image(doc, binary, doc["textures"][tex["index"]]["source"])
    uv = accessor(doc, binary, prim["attributes"]["TEXCOORD_0"]).astype(np.float64)
    return _cell_blocks(rect, _rect_st(rect, pts), uv, img), img


def _assert_checks_in_place(doc, binary, room, k=1):
    for rect in (s for s in room.shapes if s.type == "rectangle" and not s.material.is_uniform):
        cells, img = _gltf_cells(doc, binary, rect)
        want = srgb_codes(rect.material.grid)
        assert img.shape[:2] == (want.shape[0] * k, want.shape[1] * k), rect.name
        for (i, j), block in np.ndenumerate(cells):
            assert block.shape == (k, k) and (block == want[i, j]).all(), (rect.name, i, j, block, want[i, j])


def _assert_rect_geometry(doc, binary, rect):
    """Corners at the IR's corners (float32) and every triangle facing the IR's front normal."""
    pts, prim, _ = _prim_world(doc, binary, rect.name)
    corners = np.array([rect.point(s, t) for s in (-1, 1) for t in (-1, 1)])
    for p in pts:
        assert np.min(np.abs(corners - p).max(axis=1)) < 8 * F32 * 10, (rect.name, p)
    tri = accessor(doc, binary, prim["indices"]).reshape(-1, 3)
    for a, b, c in tri:
        assert np.cross(pts[b] - pts[a], pts[c] - pts[a]) @ np.asarray(rect.normal) > 0, rect.name


# --------------------------------------------------------------------------- three.js


@pytest.mark.browser
def test_threejs_run_report(threejs_out):
    _, rep = threejs_out
    assert rep["three"] == "187"
    assert rep["console"] == [], rep["console"]  # GLTFExporter warned about nothing
    assert rep["wall_s"] < 120, rep["wall_s"]
    assert len(rep["jobs"]) == len(threejs.VARIANTS) + 1


@pytest.mark.browser
def test_gltf_files_are_validator_clean(gltf_reports):
    for name, r in gltf_reports.items():
        i = r["issues"]
        assert (i["numErrors"], i["numWarnings"]) == (0, 0), (name, issues_text(r))


@pytest.mark.browser
def test_threejs_checks_land_on_their_cells(threejs_out, room):
    paths, _ = threejs_out
    _assert_checks_in_place(*read_glb(paths["default"]), room)
    _assert_checks_in_place(*read_glb(paths["checks_block"]), room, k=4)


@pytest.mark.browser
def test_threejs_texture_encoding(threejs_out):
    """DataTexture (flipY false) -> PNG row 0 = grid row 0; TEXCOORD_0 = PlaneGeometry's uv, v = 0 on the −v edge."""
    doc, binary = read_glb(threejs_out[0]["default"])
    assert doc["asset"]["generator"] == "THREE.GLTFExporter r187"
    assert doc["samplers"][0] == {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}
    img = image(doc, binary, 0)
    assert img.shape == (20, 10, 4) and (img[..., 3] == 255).all()
    uv = accessor(doc, binary, doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"])
    np.testing.assert_array_equal(uv, [[0, 1], [1, 1], [0, 0], [1, 0]])
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["indices"]]
    assert acc["componentType"] == 5123  # UNSIGNED_SHORT indices
    assert {doc["bufferViews"][a["bufferView"]].get("byteStride") for a in doc["accessors"][:3]} == {12, 8}
    assert sorted(doc["extensionsUsed"]) == ["KHR_lights_punctual", "KHR_materials_emissive_strength"]


@pytest.mark.browser
def test_threejs_objects(threejs_out, room):
    doc, binary = read_glb(threejs_out[0]["default"])
    names = [n["name"] for n in doc["nodes"]]
    assert {o.name for o in room.objects} | {"camera"} == set(names)
    for o in room.objects:
        node = doc["nodes"][_mesh_node(doc, o.name)]
        assert node["extras"] == {"role": o.role}
        mat = doc["materials"][doc["meshes"][node["mesh"]]["primitives"][0]["material"]]
        if o.type == "rectangle":
            _assert_rect_geometry(doc, binary, o)
            assert mat.get("doubleSided", False) is o.material.two_sided
            assert mat["pbrMetallicRoughness"]["roughnessFactor"] == 1
        else:
            pts, _, _ = _prim_world(doc, binary, o.name)
            assert len(pts) == 33 * 17
            np.testing.assert_allclose(np.linalg.norm(pts - o.center, axis=1).max(), o.radius, rtol=1e-6)
    lights = doc["extensions"]["KHR_lights_punctual"]["lights"]
    for light, lamp in zip(lights, room.lights, strict=True):
        assert light["type"] == "point" and light["intensity"] == pytest.approx(lamp.intensity, rel=1e-12)
        assert "range" not in light
    cam = doc["cameras"][0]["perspective"]
    assert cam["yfov"] == pytest.approx(math.radians(room.camera.fov_y_deg)) and cam["aspectRatio"] == 1
    assert doc["cameras"][0]["name"] == "PerspectiveCamera"  # GLTFExporter names the camera by its type
    w = _world(doc)[names.index("camera")]
    np.testing.assert_allclose(w[:3, 3], room.camera.origin)
    np.testing.assert_allclose(-w[:3, 2], room.camera.basis()[2], atol=1e-12)


@pytest.mark.browser
def test_threejs_materials(threejs_out, room):
    doc, _ = read_glb(threejs_out[0]["default"])
    mats = {doc["nodes"][_mesh_node(doc, o.name)]["mesh"]: o for o in room.objects}
    for m, o in mats.items():
        mat = doc["materials"][doc["meshes"][m]["primitives"][0]["material"]]
        pbr = mat["pbrMetallicRoughness"]
        if o.type == "sphere":
            assert pbr == {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0, "roughnessFactor": 0}
        elif o.type == "sphere_light":
            assert mat["emissiveFactor"] == [1, 1, 1]
            assert mat["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] == o.radiance
        elif o.material.is_uniform:
            assert "baseColorFactor" not in pbr  # white is glTF's default, so it is left out
    doc, _ = read_glb(threejs_out[0]["linear_color"])
    mat = doc["materials"][
        doc["meshes"][doc["nodes"][_mesh_node(doc, "standard")]["mesh"]]["primitives"][0]["material"]
    ]
    assert mat["pbrMetallicRoughness"]["baseColorFactor"] == [0.5, 0.5, 0.5, 1]  # linear, not sRGB-encoded


@pytest.mark.browser
def test_threejs_variants(threejs_out, room):
    paths, _ = threejs_out
    assert "cameras" not in read_glb(paths["no_camera"])[0]
    for variant, key, value in (("metal", "metallicFactor", 1), ("rough", "roughnessFactor", 0.5)):
        doc, _ = read_glb(paths[variant])
        mesh = doc["nodes"][_mesh_node(doc, "sphere1")]["mesh"]
        assert doc["materials"][doc["meshes"][mesh]["primitives"][0]["material"]]["pbrMetallicRoughness"][key] == value
    doc, binary = read_glb(paths["bunny"])
    _mesh_node(doc, "Bunny")
    doc, binary = read_glb(paths["nonplanar"])
    back = doc["nodes"][_mesh_node(doc, "back")]
    z = accessor(doc, binary, doc["meshes"][back["mesh"]]["primitives"][0]["attributes"]["POSITION"])[:, 2]
    np.testing.assert_allclose(z, [0.05, 0, 0, 0], atol=1e-7)
    doc, binary = read_glb(paths["not_grid"])
    cells, _ = _gltf_cells(doc, binary, room.get("back"))
    odd = [(i, j) for (i, j), b in np.ndenumerate(cells) if len(np.unique(b)) > 1]
    assert odd == [(3, 5)]


# --------------------------------------------------------------------------- trimesh


def test_trimesh_glb(trimesh_out, room):
    doc, binary = read_glb(trimesh_out[0])
    assert doc["asset"]["generator"] == "https://github.com/mikedh/trimesh"
    assert "samplers" not in doc and "extensionsUsed" not in doc
    assert {n["name"] for n in doc["nodes"]} == {o.name for o in room.objects} | {"camera"}
    for o in room.objects:
        node = doc["nodes"][_mesh_node(doc, o.name)]
        assert node["extras"] == {"role": o.role}
        prim = doc["meshes"][node["mesh"]]["primitives"][0]
        assert doc["accessors"][prim["indices"]]["componentType"] == 5125  # UNSIGNED_INT
        if o.type == "rectangle":
            _assert_rect_geometry(doc, binary, o)
            if o.material.is_uniform:
                assert "material" not in prim
                np.testing.assert_array_equal(accessor(doc, binary, prim["attributes"]["COLOR_0"]), 255)
        else:
            pts, _, _ = _prim_world(doc, binary, o.name)
            assert np.linalg.norm(pts - o.center, axis=1).max() == pytest.approx(o.radius, rel=1e-6)
    _assert_checks_in_place(doc, binary, room)
    cam = doc["cameras"][0]
    assert cam["name"] == "camera" and "zfar" not in cam["perspective"]
    assert cam["perspective"]["yfov"] == pytest.approx(math.radians(room.camera.fov_y_deg))
    raw, _ = read_glb(trimesh_out[1])
    assert {tuple(m.get("emissiveFactor", ())) for m in raw["materials"]} >= {(3.0, 3.0, 3.0)}


def test_trimesh_raw_emissive_is_invalid_gltf(trimesh_out):
    (r,) = validate_gltf([trimesh_out[1]])
    assert r["issues"]["numErrors"] > 0 and "VALUE_NOT_IN_RANGE" in issues_text(r)


# --------------------------------------------------------------------------- USD


def _usd(path):
    from pxr import Usd

    return Usd.Stage.Open(str(path))


def _ir_points(stage, prim, pts, units):
    """Stage points of ``prim`` (local) back in the IR frame (metres, Y up)."""
    from pxr import Gf, UsdGeom

    m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(0)
    world = np.array([list(m.Transform(Gf.Vec3d(*map(float, p)))) for p in pts])
    return (units.axes.T @ world.T).T / units.s


def test_usd_stages_validate(usd_out):
    from exporters.usd import validate

    for name, path in usd_out.items():
        assert validate(_usd(path)) == [], name
    stage = _usd(usd_out["default"])
    assert (stage.GetMetadata("upAxis"), stage.GetMetadata("metersPerUnit")) == ("Z", 0.01)
    assert _usd(usd_out["y_up_m"]).GetMetadata("upAxis") == "Y"


def test_usd_validation_is_live(usd_out):
    from pxr import Sdf

    from exporters.usd import validate

    stage = _usd(usd_out["default"])
    reader = stage.GetPrimAtPath("/World/Looks/floorMat/stReader")
    reader.RemoveProperty("inputs:varname")
    reader.CreateAttribute("inputs:varname", Sdf.ValueTypeNames.Token).Set("st")
    assert validate(stage), "a token varname should be reported"


@pytest.mark.parametrize("variant", ["default", "y_up_m", "raw_colorspace"])
def test_usd_rectangles_and_checks(usd_out, room, variant):
    import imageio.v3 as iio
    from pxr import UsdGeom, UsdShade

    stage = _usd(usd_out[variant])
    units = usd_dcc.Units(stage.GetMetadata("upAxis"), stage.GetMetadata("metersPerUnit"))
    for rect in (s for s in room.shapes if s.type == "rectangle"):
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"/World/{rect.name}/{rect.name}Shape"))
        pts = _ir_points(stage, mesh.GetPrim(), mesh.GetPointsAttr().Get(), units)
        want = np.array([rect.point(s, t) for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        np.testing.assert_allclose(pts, want, atol=2e-6 * 10)
        assert mesh.GetDoubleSidedAttr().Get() is rect.material.two_sided
        st = np.array(UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st").ComputeFlattened(), dtype=np.float64)
        if rect.material.is_uniform:
            continue
        tex = UsdShade.Shader(stage.GetPrimAtPath(f"/World/Looks/{rect.name}Mat/diffuseTexture"))
        space = tex.GetInput("sourceColorSpace").Get()
        img = iio.imread(tex.GetInput("file").Get().resolvedPath)
        cells = _cell_blocks(rect, _rect_st(rect, pts), st, img[..., None] if img.ndim == 2 else img, origin_top=False)
        grid = rect.material.grid
        expect = np.round(255 * grid) if variant == "raw_colorspace" else srgb_codes(grid)
        assert space == ("raw" if variant == "raw_colorspace" else "sRGB")
        for (i, j), block in np.ndenumerate(cells):
            assert block.shape == (1, 1) and block[0, 0] == expect[i, j], (rect.name, i, j)


def test_usd_lights_units_and_camera(usd_out, room):
    from pxr import UsdGeom, UsdLux

    stage = _usd(usd_out["default"])
    units = usd_dcc.Units("Z", 0.01)
    exposures = []
    for lamp in room.lights:
        lux = UsdLux.SphereLight(stage.GetPrimAtPath(f"/World/{lamp.name}/{lamp.name}Light"))
        m = UsdGeom.Xformable(lux.GetPrim()).ComputeLocalToWorldTransform(0)
        r_world = lux.GetRadiusAttr().Get() * m.GetRow3(0).GetLength()
        exposure = lux.GetExposureAttr().Get()
        radiance = lux.GetIntensityAttr().Get() * 2**exposure / (4 * math.pi * r_world**2)
        assert lux.GetNormalizeAttr().Get() is True and radiance == pytest.approx(lamp.radiance, rel=1e-6)
        assert r_world == pytest.approx(lamp.radius * 100, rel=1e-6)
        np.testing.assert_allclose(_ir_points(stage, lux.GetPrim(), [(0, 0, 0)], units)[0], lamp.center, atol=1e-9)
        exposures.append(exposure)
    assert exposures == [0, 1]
    dome = UsdLux.DomeLight(stage.GetPrimAtPath("/World/environment"))
    env = np.array(dome.GetColorAttr().Get()) * dome.GetIntensityAttr().Get()
    np.testing.assert_allclose(env, room.environment.radiance, rtol=1e-6)
    cam = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera"))
    fov = 2 * math.degrees(math.atan(cam.GetHorizontalApertureAttr().Get() / 2 / cam.GetFocalLengthAttr().Get()))
    assert fov == pytest.approx(room.camera.fov_x_deg, rel=1e-6)
    m = np.array(UsdGeom.Xformable(cam).ComputeLocalToWorldTransform(0))
    np.testing.assert_allclose(units.axes.T @ -m[2, :3], room.camera.basis()[2], atol=1e-6)
    np.testing.assert_allclose(units.axes.T @ m[3, :3] / 100, room.camera.origin, atol=1e-9)


def test_usd_variants(usd_out, room):
    import imageio.v3 as iio
    from pxr import UsdGeom, UsdLux, UsdShade

    stage = _usd(usd_out["distant"])
    sun = UsdLux.DistantLight(stage.GetPrimAtPath("/World/sun/sunLight"))
    assert (sun.GetAngleAttr().Get(), sun.GetNormalizeAttr().Get()) == (0, True)
    assert sun.GetIntensityAttr().Get() == pytest.approx(usd_dcc.SUN_IRRADIANCE)
    m = np.array(UsdGeom.Xformable(sun).ComputeLocalToWorldTransform(0))
    d = np.asarray(usd_dcc.SUN_DIRECTION) / np.linalg.norm(usd_dcc.SUN_DIRECTION)
    np.testing.assert_allclose(usd_dcc.Units("Z", 0.01).axes.T @ -m[2, :3], d, atol=1e-6)
    assert not _usd(usd_out["no_camera"]).GetPrimAtPath("/World/camera")
    metal = _usd(usd_out["metal"])  # keep each stage referenced while its prims are used
    surf = UsdShade.Shader(metal.GetPrimAtPath("/World/Looks/sphere1Mat/PreviewSurface"))
    assert surf.GetInput("metallic").Get() == 1
    bent = _usd(usd_out["nonplanar"])
    mesh = UsdGeom.Mesh(bent.GetPrimAtPath("/World/back/backShape"))
    assert [p[2] for p in mesh.GetPointsAttr().Get()] == [0, 0, 5, 0]  # 0.05 m in centimetres
    odd_stage = _usd(usd_out["not_grid"])
    tex = UsdShade.Shader(odd_stage.GetPrimAtPath("/World/Looks/backMat/diffuseTexture"))
    img = iio.imread(tex.GetInput("file").Get().resolvedPath)[..., 0]
    blocks = img.reshape(10, 4, 10, 4).transpose(0, 2, 1, 3).reshape(10, 10, 16)
    odd = [(9 - i, j) for i in range(10) for j in range(10) if len(np.unique(blocks[i, j])) > 1]
    assert odd == [usd_dcc.ODD_CELL]  # image rows run from the grid's last row
    sphere = UsdGeom.Sphere(stage.GetPrimAtPath("/World/sphere1/sphere1Shape"))
    assert sphere.GetRadiusAttr().Get() == pytest.approx(room.get("sphere1").radius * 100)
