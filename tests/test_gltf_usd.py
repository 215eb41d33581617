"""glTF and USD: validators, exact round trips, units, camera projection, check orientation."""

import importlib
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import exporters
from exporters import gltf, usd
from scene_ir import SceneError, snyder2005
from scene_ir.mesh import sphere_tessellation_error, unit_sphere
from scene_ir.raycast import project
from tests.helpers import F32, assert_scene_close, issues_text, validate_gltf
from tests.test_scenefile import scenes

gltf_read = importlib.import_module("exporters.gltf.read")  # the module (the package exports read())

FORMATS = [".glb", ".gltf", ".usda", ".usdc", ".usdz"]
#: `make test-fast` round-trips one file of each exporter (.glb, .usda); `make test` every format.
SLOW_FORMATS = {".gltf", ".usdc", ".usdz"}


@pytest.fixture(scope="module")
def written(room, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmt")
    nos = snyder2005(spheres=False)
    files = {}
    for ext in FORMATS:
        for tag, scene in (("room", room), ("nospheres", nos)):
            p = d / f"{tag}{ext}"
            exporters.export(scene, p)
            files[tag, ext] = p
    return files


def test_gltf_validator_clean_on_room_and_no_spheres(written):
    paths = [p for (tag, ext), p in written.items() if ext in (".glb", ".gltf")]
    reports = validate_gltf(paths)
    assert len(reports) == 4
    for r in reports:
        i = r["issues"]
        assert (i["numErrors"], i["numWarnings"]) == (0, 0), (r["file"], issues_text(r))
        assert r["info"]["totalVertexCount"] > 1000


def test_gltf_validator_can_fail(tmp_path, room):
    """The validator run is live: a broken accessor bound is reported."""
    doc, binary = gltf.to_gltf(room)
    doc["accessors"][0]["max"] = [5.0, 5.0, 5.0]
    p = tmp_path / "bad.glb"
    p.write_bytes(gltf.encode_glb(doc, binary))
    (r,) = validate_gltf([p])
    assert r["issues"]["numErrors"] > 0 and "ACCESSOR_MAX_MISMATCH" in issues_text(r)


@pytest.mark.parametrize("ext", [".usda", ".usdc", ".usdz"])
def test_usd_validation_clean(written, ext):
    from pxr import Usd

    for tag in ("room", "nospheres"):
        stage = Usd.Stage.Open(str(written[tag, ext]))
        assert usd.validate(stage) == []
        assert stage.GetMetadata("upAxis") == "Y" and stage.GetMetadata("metersPerUnit") == 1.0
        assert stage.GetDefaultPrim().GetName() == "World"


def test_usd_validation_can_fail():
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.Mesh.Define(stage, "/m")
    errors = usd.validate(stage)
    assert any("upAxis" in e for e in errors) and any("defaultPrim" in e for e in errors)


# No shrinking phase: every example runs Node and USD, and shrinking such a test takes minutes.
@pytest.mark.slow
@settings(
    max_examples=12,
    deadline=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(st.lists(scenes(), min_size=4, max_size=4))
def test_generated_scenes_validate_and_round_trip(tmp_path_factory, batch):
    from pxr import Usd

    d = tmp_path_factory.mktemp("gen")
    paths = []
    for k, s in enumerate(batch):
        p = d / f"s{k}.glb"
        gltf.write(s, p)
        paths.append(p)
        assert_scene_close(gltf.read(p), s)
        stage = usd.to_usd(s)
        assert usd.validate(stage) == []
        q = d / f"s{k}.usdc"
        usd.write(s, q)
        assert_scene_close(usd.read(q), s)
        assert Usd.Stage.Open(str(q)) is not None
    for r in validate_gltf(paths):
        assert (r["issues"]["numErrors"], r["issues"]["numWarnings"]) == (0, 0), issues_text(r)


@pytest.mark.parametrize("ext", [pytest.param(e, marks=pytest.mark.slow) if e in SLOW_FORMATS else e for e in FORMATS])
def test_round_trip_within_float32(written, room, ext):
    back = exporters.import_scene(written["room", ext])
    assert_scene_close(back, room)
    nos = exporters.import_scene(written["nospheres", ext])
    assert len(nos.shapes) == 10


@pytest.mark.slow
def test_gltf_import_uses_content_not_extras(room):
    """Strip every node's extras: geometry, materials, lights come back all the same (only roles are lost)."""
    doc, binary = gltf.to_gltf(room)
    for node in doc["nodes"]:
        node.pop("extras", None)
    back = gltf.from_gltf(doc, binary)
    for a, b in zip(room.objects, back.objects, strict=True):
        assert b.role in (None, "light")
        assert b.name == a.name and b.center == a.center
    # change the content: the import follows it
    assert doc["nodes"][0]["name"] == "floor"
    doc["nodes"][0]["matrix"][12] = 0.25  # translation x of the floor
    doc["materials"][9]["pbrMetallicRoughness"]["baseColorFactor"] = [0.5, 0.5, 0.5, 1.0]
    moved = gltf.from_gltf(doc, binary)
    assert moved.get("floor").center[0] == 0.25
    assert moved.get("standard").material.reflectance == 0.5


def test_usd_import_uses_content(room, tmp_path):
    from pxr import Gf, Usd, UsdGeom

    p = tmp_path / "r.usda"
    usd.write(room, p)
    stage = Usd.Stage.Open(str(p))
    UsdGeom.Xformable(stage.GetPrimAtPath("/World/sphere2")).GetOrderedXformOps()[1].Set(Gf.Vec3d(0.5, 0.5, 0.5))
    UsdGeom.Mesh(stage.GetPrimAtPath("/World/back")).GetDisplayColorPrimvar().Set([Gf.Vec3f(0.3, 0.3, 0.3)] * 100)
    back = usd.from_usd(stage)
    assert back.get("sphere2").radius == 0.5
    assert np.allclose(back.get("back").material.grid, 0.3)


def test_units_point_light_intensity(room):
    doc, _ = gltf.to_gltf(room)
    lights = doc["extensions"]["KHR_lights_punctual"]["lights"]
    for lt, ir in zip(lights, room.lights, strict=True):
        assert lt["type"] == "point" and lt["intensity"] == pytest.approx(math.pi * ir.radius**2 * ir.radiance)
    mats = {m["name"]: m for m in doc["materials"]}
    assert mats["light_left"]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] == 3.0
    from pxr import UsdGeom, UsdLux, UsdShade

    # USD: each lamp is one normalized UsdLux.SphereLight of radius r and radiance L, so that viewers
    # lighting only from UsdLux lights light the room, and no emissive mesh that a path tracer would add to it
    stage = usd.to_usd(room)
    lamps = [
        p
        for p in stage.Traverse()
        if p.IsA(UsdLux.SphereLight) and not UsdLux.SphereLight(p).GetTreatAsPointAttr().Get()
    ]
    assert [p.GetName() for p in lamps] == [lt.name for lt in room.lights]
    for prim, ir in zip(lamps, room.lights, strict=True):
        lt = UsdLux.SphereLight(prim)
        area = 4 * math.pi * ir.radius**2
        assert lt.GetRadiusAttr().Get() == ir.radius
        assert lt.GetIntensityAttr().Get() == pytest.approx(area * ir.radiance, rel=1e-7)
        assert tuple(lt.GetColorAttr().Get()) == (1.0, 1.0, 1.0) and lt.GetNormalizeAttr().Get() is True
        ops = UsdGeom.Xformable(prim).GetOrderedXformOps()
        assert len(ops) == 1 and tuple(ops[0].Get()) == ir.center
        assert prim.GetCustomDataByKey("scene_ir:type") == "sphere_light"
    for prim in stage.Traverse():  # nothing emits but the lights: no emissive double of a lamp
        assert not (prim.IsA(UsdGeom.Mesh) and prim.GetCustomDataByKey("scene_ir:type") == "sphere_light")
        if prim.IsA(UsdShade.Shader) and UsdShade.Shader(prim).GetInput("emissiveColor"):
            assert tuple(UsdShade.Shader(prim).GetInput("emissiveColor").Get()) == (0.0, 0.0, 0.0)
    assert usd.validate(stage) == []


def test_usd_coloured_sphere_light_round_trips(tmp_path):
    """A coloured lamp of a radius float32 cannot hold: intensity = the largest channel, colour = RGB / it,
    and the file reads back to the same IR (exact radius and value from customData)."""
    from pxr import UsdLux

    from scene_ir import Camera, Diffuse, Rectangle, Scene, SphereLight
    from scene_ir.colour import RGBEmission
    from scene_ir.colour_io import light_split, written_rgb

    lamp = SphereLight(name="lamp", center=(0.1, 0.7, -0.3), radius=0.3, radiance=RGBEmission(rgb=(2.0, 1.0, 0.5)))
    floor = Rectangle(name="floor", center=(0, -1, 0), u=(2, 0, 0), v=(0, 0, -2), material=Diffuse(reflectance=0.5))
    cam = Camera(origin=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), fov_deg=40, width=16, height=16)
    scene = Scene(shapes=(floor,), lights=(lamp,), camera=cam, version=2)
    stage = usd.to_usd(scene)
    lt = UsdLux.SphereLight(stage.GetPrimAtPath("/World/lamp"))
    value, colour = light_split(written_rgb(lamp.radiance))
    assert lt.GetIntensityAttr().Get() == pytest.approx(4 * math.pi * 0.3**2 * value, rel=1e-7)
    assert tuple(lt.GetColorAttr().Get()) == pytest.approx(tuple(colour), rel=1e-7)
    assert lt.GetRadiusAttr().Get() != 0.3 and lt.GetRadiusAttr().Get() == pytest.approx(0.3, rel=1e-7)
    assert usd.validate(stage) == []
    usd.write(scene, tmp_path / "lamp.usda")
    back = usd.read(tmp_path / "lamp.usda")
    assert back.lights == scene.lights


def test_sphere_light_equals_point_light_irradiance():
    """Mitsuba: a sphere light (L, r) and a point light of intensity pi r^2 L give the same irradiance
    on a plane facing them, and both match E = pi L sin^2(alpha) cos(theta)."""
    import exporters.mitsuba as em
    from scene_ir import Camera, Diffuse, Rectangle, Scene, SphereLight

    L, r, h = 2.0, 0.2, 2.0
    plane = Rectangle(name="plane", center=(0, 0, 0), u=(1.5, 0, 0), v=(0, 0, -1.5), material=Diffuse(reflectance=1.0))
    # looking at the plane from the side, so that the lamp itself stays out of view
    cam = Camera(origin=(3, 3, 0), target=(0, 0, 0), up=(0, 1, 0), fov_deg=20, width=16, height=16)
    s = Scene(shapes=(plane,), lights=(SphereLight(name="lamp", center=(0, h, 0), radius=r, radiance=L),), camera=cam)
    em.choose_variant("auto")
    import mitsuba as mi

    d_sphere = em.to_mitsuba_dict(s, spp=256, rfilter="box")
    d_point = em.to_mitsuba_dict(s, spp=16, rfilter="box")
    del d_point["lamp"]
    doc, _ = gltf.to_gltf(s)
    intensity = doc["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"]
    d_point["lamp"] = {"type": "point", "position": [0.0, h, 0.0], "intensity": {"type": "rgb", "value": intensity}}
    img_s = np.stack([np.asarray(mi.render(em.load(d_sphere), seed=k))[..., 0] for k in range(4)])
    img_p = np.asarray(mi.render(em.load(d_point), seed=0))[..., 0]
    # analytic radiance of a white Lambertian plane: E/pi at the pixel's plane point
    from scene_ir.raycast import camera_rays

    o, dirs = camera_rays(cam)
    t = -o[1] / dirs[..., 1]
    pts = o + t[..., None] * dirs
    dist = np.linalg.norm(pts - np.array([0, h, 0]), axis=-1)
    cos_t = h / dist
    expect = L * (r / dist) ** 2 * cos_t  # = (pi L sin^2 a cos t) / pi
    c = slice(4, 12)
    # point light: no Monte Carlo noise but pixel-footprint jitter, so compare the region mean
    assert img_p[c, c].mean() == pytest.approx(expect[c, c].mean(), rel=2e-3)
    mean_s = img_s.mean(axis=0)[c, c].mean()
    se_s = img_s[:, c, c].mean(axis=(1, 2)).std(ddof=1) / 2
    # Measured here: Mitsuba's sphere emitter comes out 0.08% below the exact formula, with
    # se ~2e-6 (0.01%): a small renderer bias (float32 cone sampling), far below the 0.3% allowed.
    assert mean_s == pytest.approx(expect[c, c].mean(), rel=3e-3), (mean_s, se_s)
    assert mean_s == pytest.approx(img_p[c, c].mean(), rel=3e-3)


def _gltf_project(doc, pts):
    node = next(n for n in doc["nodes"] if "camera" in n)
    persp = doc["cameras"][node["camera"]]["perspective"]
    cam_to_world = np.asarray(node["matrix"]).reshape(4, 4).T
    view = np.linalg.inv(cam_to_world)
    n, f, a, yfov = persp["znear"], persp["zfar"], persp["aspectRatio"], persp["yfov"]
    proj = np.array(
        [
            [1 / (a * math.tan(yfov / 2)), 0, 0, 0],
            [0, 1 / math.tan(yfov / 2), 0, 0],
            [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)],
            [0, 0, -1, 0],
        ]
    )  # glTF spec, finite zfar
    clip = (proj @ view @ np.c_[pts, np.ones(len(pts))].T).T
    ndc = clip[:, :3] / clip[:, 3:]
    return ndc


@pytest.mark.slow
@pytest.mark.parametrize("fov_axis", ["x", "y"])
def test_camera_projects_points_to_the_same_pixels(fov_axis, tmp_path):
    from pxr import Gf, Usd, UsdGeom

    from scene_ir import replace

    base = snyder2005(width=96, height=64)
    cam = replace(base.camera, origin=(0.3, -0.2, 2.0), target=(-0.5, 0.4, -9.0), fov_axis=fov_axis, fov_deg=40.0)
    scene = replace(base, camera=cam)
    rng = np.random.default_rng(3)
    pts = rng.uniform((-2.4, -2.4, -9.9), (2.4, 2.4, -1.0), size=(50, 3))
    px = project(cam, pts)
    # glTF: the exported camera through the glTF spec's projection matrix
    p = tmp_path / "c.gltf"
    gltf.write(scene, p)
    doc, _ = gltf.decode(p.read_bytes())
    ndc = _gltf_project(doc, pts)
    gl_px = np.c_[(ndc[:, 0] + 1) / 2 * cam.width, (1 - ndc[:, 1]) / 2 * cam.height]
    np.testing.assert_allclose(gl_px, px, atol=1e-6)
    # USD: UsdGeom's own frustum
    q = tmp_path / "c.usda"
    usd.write(scene, q)
    stage = Usd.Stage.Open(str(q))
    ucam = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera")).GetCamera(Usd.TimeCode.Default())
    fr = ucam.frustum
    m = fr.ComputeViewMatrix() * fr.ComputeProjectionMatrix()
    usd_px = []
    for x in pts:
        v = m.Transform(Gf.Vec3d(*x))
        usd_px.append(((v[0] + 1) / 2 * cam.width, (1 - v[1]) / 2 * cam.height))
    np.testing.assert_allclose(np.array(usd_px), px, atol=2e-3)  # float32 apertures
    # and the re-imported IR cameras
    for back in (gltf.read(p), usd.read(q)):
        np.testing.assert_allclose(project(back.camera, pts), px, atol=2e-3)


def test_check_cells_land_on_the_same_3d_region(room, tmp_path):
    """Cell (i, j) of every grid sits at rect.cell_center(i, j) with value grid[i, j] in glTF and USD."""
    from pxr import Usd, UsdGeom

    doc, binary = gltf.to_gltf(room)
    q = tmp_path / "r.usdc"
    usd.write(room, q)
    stage = Usd.Stage.Open(str(q))
    for rect in room.shapes[:8]:
        grid = rect.material.grid
        rows, cols = grid.shape
        expect = np.array([rect.cell_center(i, j, rows, cols) for i in range(rows) for j in range(cols)])
        values = grid.reshape(-1)
        # glTF: quads in the node frame
        ((ni, node, m, _),) = [w for w in gltf_read._walk(doc) if w[1].get("name") == f"{rect.name}.quads"]
        prim = doc["meshes"][node["mesh"]]["primitives"][0]
        pos = gltf.accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
        col = gltf.accessor(doc, binary, prim["attributes"]["COLOR_0"])
        quad_centres = pos.reshape(-1, 4, 3).mean(axis=1)
        world = (m @ np.c_[quad_centres, np.ones(len(quad_centres))].T).T[:, :3]
        np.testing.assert_allclose(world, expect, atol=1e-6)
        np.testing.assert_allclose(col[::4, 0], values, rtol=F32)
        # USD: faces in the prim's world transform
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath(f"/World/{rect.name}"))
        pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float64)
        xf = np.array(mesh.ComputeLocalToWorldTransform(Usd.TimeCode.Default())).T
        centres = pts.reshape(-1, 4, 3).mean(axis=1)
        world = (xf @ np.c_[centres, np.ones(len(centres))].T).T[:, :3]
        np.testing.assert_allclose(world, expect, atol=1e-6)
        np.testing.assert_allclose(np.array(mesh.GetDisplayColorPrimvar().Get())[:, 0], values, rtol=F32)


def test_approximations_recorded(room, written):
    doc, _ = gltf.decode(written["room", ".glb"].read_bytes())
    items = {a["item"] for a in doc["extras"]["scene_ir"]["approximations"]}
    assert {"environment", "spheres", "sphere lights", "plastic", "check grids"} <= items
    assert doc["extras"]["scene_ir"]["environment"] == {"radiance": 0.05}
    from pxr import Usd

    stage = Usd.Stage.Open(str(written["room", ".usda"]))
    rec = json.loads(stage.GetRootLayer().customLayerData["scene_ir:approximations"])
    assert any(a["item"] == "plastic" for a in rec)


def test_tessellation_error_is_stated_and_true():
    err = sphere_tessellation_error(*gltf.SPHERE_SEGMENTS)
    assert 0 < err < 0.005
    pos, tri = unit_sphere(*gltf.SPHERE_SEGMENTS)
    assert np.allclose(np.linalg.norm(pos, axis=1), 1.0, atol=1e-6)
    # outward winding: each triangle's normal points away from the centre
    a, b, c = (pos[tri[:, k]].astype(np.float64) for k in range(3))
    assert (np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0).all()


@pytest.mark.parametrize(
    "content,ext,frag",
    [
        (b"\x89PNG\r\n\x1a\n", ".glb", "glTF"),
        (b"glTF\x02\x00\x00\x00", ".glb", "glTF"),
        (b'{"asset": {"version": "1.0"}}', ".gltf", "glTF 2.0"),
        (b"#usda 1.0\n(\n garbage", ".usda", "USD"),
        (b"not usd at all", ".usdc", "USD"),
    ],
)
def test_importers_reject_bad_files(tmp_path, content, ext, frag):
    p = tmp_path / f"bad{ext}"
    p.write_bytes(content)
    with pytest.raises(SceneError, match=frag) as info:
        exporters.import_scene(p)
    assert "\n" not in str(info.value)


def test_an_independent_reader_sees_the_same_room(written, room):
    """trimesh, a third-party glTF reader, puts every surface and sphere where the IR says.

    Rectangles: every vertex on the IR's plane, the corners c ± u ± v reached.
    Spheres and lights: a closed mesh (once seam vertices are merged) centred on
    the IR's centre, its volume within the stated tessellation error of 4/3 π r³.
    """
    import trimesh

    sc = trimesh.load(str(written["room", ".glb"]), force="scene")
    for obj in room.objects:
        node = f"{obj.name}.quads" if obj.type == "rectangle" else obj.name
        T, geom = sc.graph[node]
        m = sc.geometry[geom].copy()
        m.apply_transform(T)
        v = m.vertices
        c = np.asarray(obj.center)
        if obj.type == "rectangle":
            n = np.asarray(obj.normal)
            assert np.abs((v - c) @ n).max() < 1e-5, obj.name
            corners = np.array([c + a * np.asarray(obj.u) + b * np.asarray(obj.v) for a in (-1, 1) for b in (-1, 1)])
            assert min(np.linalg.norm(v - k, axis=1).min() for k in corners) < 1e-5, obj.name
            assert np.allclose(v.min(axis=0), corners.min(axis=0), atol=1e-5)
            assert np.allclose(v.max(axis=0), corners.max(axis=0), atol=1e-5)
        else:
            m.merge_vertices()
            assert m.is_watertight, obj.name
            np.testing.assert_allclose(m.bounds.mean(axis=0), c, atol=1e-5 * max(1.0, np.abs(c).max()))
            exact = 4 / 3 * math.pi * obj.radius**3
            err = sphere_tessellation_error(*gltf.SPHERE_SEGMENTS)
            assert exact * (1 - err) ** 3 <= m.volume <= exact, (obj.name, m.volume / exact)


def test_usd_for_third_party_readers(room):
    """What Blender needs (#10): an authored dome colour, spheres as meshes with their material bound,
    and matte surfaces whose UsdPreviewSurface has no specular (metallic workflow, ior 1)."""
    from pxr import UsdGeom, UsdLux, UsdShade

    stage = usd.to_usd(room)
    dome = UsdLux.DomeLight(stage.GetPrimAtPath("/World/environment"))
    assert dome.GetColorAttr().HasAuthoredValue() and tuple(dome.GetColorAttr().Get()) == (1.0, 1.0, 1.0)
    sphere = stage.GetPrimAtPath("/World/sphere2")
    assert sphere.IsA(UsdGeom.Mesh) and not any(p.IsA(UsdGeom.Sphere) for p in stage.Traverse())
    mesh = UsdGeom.Mesh(sphere)
    pts = np.array(mesh.GetPointsAttr().Get())
    assert np.allclose(np.linalg.norm(pts, axis=1), 1.0, atol=1e-6)  # the unit sphere, placed by the ops
    assert set(mesh.GetFaceVertexCountsAttr().Get()) == {3}
    bound = UsdShade.MaterialBindingAPI(sphere).ComputeBoundMaterial()[0]
    assert bound and bound.GetPath().name == "sphere2"
    wall = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath("/World/back")).ComputeBoundMaterial()[0]
    sh = UsdShade.Shader(stage.GetPrimAtPath(wall.GetPath().AppendChild("surface")))
    ior, workflow = sh.GetInput("ior").Get(), sh.GetInput("useSpecularWorkflow").Get()
    assert (workflow, ior, sh.GetInput("metallic").Get()) == (0, 1.0, 0.0)
    assert ((ior - 1) / (ior + 1)) ** 2 == 0.0  # UsdPreviewSurface's normal-incidence specular
    shp = UsdShade.Shader(stage.GetPrimAtPath(bound.GetPath().AppendChild("surface")))
    assert shp.GetInput("ior").Get() == pytest.approx(room.get("sphere2").material.eta, rel=1e-7)
    assert usd.validate(stage) == []
    items = {a["item"]: a for a in usd.approximations(room)}
    assert "Blender" in items["spheres"]["approximation"]


def test_gltf_record_names_light_units_and_one_sidedness(room):
    items = {a["item"]: a for a in gltf.approximations(room)}
    assert "683" in items["light units"]["error"] and "candela" in items["light units"]["approximation"]
    assert "Cycles" in items["one-sided surfaces"]["error"]
