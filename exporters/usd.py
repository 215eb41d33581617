"""USD (``.usda`` / ``.usdc`` / ``.usdz``): IR -> stage, stage -> IR.

Exactness:

* Rectangles are meshes of one quad per check in the unit square
  ([−1, 1]² in z = 0) placed by a double-precision ``xformOp:transform``
  with columns u, v, normalize(u × v) and the centre, so the IR's float64
  geometry is kept exactly. Per-check reflectances are uniform (per-face)
  ``primvars:displayColor`` (float32), read by the UsdPreviewSurface through
  a ``UsdPrimvarReader_float3``.
* Spheres are triangle meshes of the unit UV sphere (``SPHERE_SEGMENTS``)
  placed by a double ``xformOp:translate`` (the centre) and a uniform double
  ``xformOp:scale`` (the radius), tagged ``scene_ir:shape = "sphere"``: the
  IR's centre and radius are exact, and consumers that drop the material
  binding of a ``UsdGeom.Sphere`` (Blender) keep it on a mesh. The importer
  also reads ``UsdGeom.Sphere`` prims (files written before).
* Sphere lights are ``UsdLux.SphereLight`` (radius, intensity = radiance,
  exposure 0, normalize off: emitted radiance = intensity); the uniform
  environment is a ``DomeLight`` without a texture, colour (1, 1, 1) authored.
* Matte surfaces have no specular lobe by UsdPreviewSurface's own
  definition: metallic workflow, metallic 0, ``ior`` 1 (normal-incidence
  reflectance ((ior − 1)/(ior + 1))² = 0), ``specularColor`` 0, roughness 1.
* The camera's field of view is set through focal length and apertures
  (float32 attributes).

The approximations record is in the root layer's ``customLayerData``
(``scene_ir:approximations``), with the values USD cannot hold.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.geometry import (
    camera_matrix,
    grid_from_cells,
    grid_quads,
    rect_matrix,
    sphere_tessellation_error,
    unit_sphere,
)
from scene_ir.ir import (
    Camera,
    Diffuse,
    Plastic,
    Rectangle,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    UniformEnvironment,
)
from scene_ir.raycast import clip_range
from scene_ir.sandbox import inside_folder, silenced_stderr
from scene_ir.scenefile import format_record
from scene_ir.tol import tol

__all__ = ["to_usd", "from_usd", "write", "read", "validate", "FOCAL_LENGTH"]

#: Focal length written to cameras (tenths of a scene unit); apertures follow from the field of view.
FOCAL_LENGTH = 50.0


def _pxr():
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt
    except ImportError:  # pragma: no cover
        raise SceneError("usd", "usd-core is not installed; run: pip install usd-core") from None
    return Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt


#: Longitude x latitude segments of the sphere mesh (as the glTF export's).
SPHERE_SEGMENTS = (64, 32)


def approximations(scene: Scene) -> list[dict[str, str]]:
    """What the USD stage cannot hold exactly, and what was done instead."""
    out = [
        {
            "item": "check grids and colours",
            "approximation": "per-face displayColor (float32)",
            "error": "float32 rounding, relative error < 6e-8",
        },
        {
            "item": "camera field of view",
            "approximation": f"focalLength {FOCAL_LENGTH} and apertures (float32)",
            "error": "float32 rounding of the apertures",
        },
        {
            "item": "roles, render hints, image size, camera target distance",
            "approximation": "prim and layer customData",
            "error": "not used by USD renderers",
        },
    ]
    if any(isinstance(s, Sphere) for s in scene.shapes):
        out.append(
            {
                "item": "spheres",
                "approximation": f"UV sphere mesh, {SPHERE_SEGMENTS[0]}x{SPHERE_SEGMENTS[1]} segments, instead of "
                "UsdGeom.Sphere (whose material binding Blender drops); centre and radius exact in the double "
                "translate and scale ops",
                "error": f"surface up to {sphere_tessellation_error(*SPHERE_SEGMENTS):.3%} of the radius inside the "
                "true sphere",
            }
        )
    if any(isinstance(getattr(s, "material", None), Plastic) for s in scene.shapes):
        out.append(
            {
                "item": "plastic",
                "approximation": "UsdPreviewSurface roughness 0, ior = int_ior/ext_ior; ext_ior in customData",
                "error": "renderer's dielectric model instead of Mitsuba's plastic",
            }
        )
    if any(isinstance(getattr(s, "material", None), Diffuse) and not s.material.two_sided for s in scene.shapes):
        out.append(
            {
                "item": "one-sided surfaces",
                "approximation": "doubleSided false (back faces culled)",
                "error": "seen from behind they vanish instead of showing black",
            }
        )
    out.append(
        {
            "item": "diffuse surfaces",
            "approximation": "UsdPreviewSurface metallic workflow, metallic 0, ior 1 (no specular reflection at "
            "any angle), specularColor 0, roughness 1",
            "error": "none in renderers that follow UsdPreviewSurface; not checked here in Blender (its importer "
            "takes ior 1 as Principled IOR 1, which has no specular)",
        }
    )
    return out


def _matrix(Gf: Any, m: np.ndarray) -> Any:
    # Gf matrices use row vectors: translation in the last row.
    return Gf.Matrix4d(*[float(x) for x in m.T.reshape(-1)])


def _surface(
    stage: Any,
    path: str,
    reader_varname: str | None,
    *,
    diffuse: float | None,
    roughness: float,
    ior: float | None = None,
) -> Any:
    Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade, Vt = _pxr()
    mat = UsdShade.Material.Define(stage, path)
    sh = UsdShade.Shader.Define(stage, path + "/surface")
    sh.CreateIdAttr("UsdPreviewSurface")
    diff = sh.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f)
    if reader_varname:
        rd = UsdShade.Shader.Define(stage, path + "/displayColor")
        rd.CreateIdAttr("UsdPrimvarReader_float3")
        rd.CreateInput("varname", Sdf.ValueTypeNames.String).Set(reader_varname)
        out = rd.CreateOutput("result", Sdf.ValueTypeNames.Float3)
        diff.ConnectToSource(out)
    else:
        diff.Set(Gf.Vec3f(diffuse, diffuse, diffuse))
    sh.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(roughness)
    sh.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
    sh.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(0)
    # Matte: ior 1 gives F0 = ((ior - 1) / (ior + 1))^2 = 0, the spec's way of saying "no specular";
    # specularColor 0 says the same to readers that use the specular workflow anyway.
    sh.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(1.0 if ior is None else ior)
    if ior is None:
        sh.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0.0, 0.0, 0.0))
    mat.CreateSurfaceOutput().ConnectToSource(sh.ConnectableAPI(), "surface")
    return mat


def _tag(prim: Any, obj: Any) -> None:
    prim.SetCustomDataByKey("scene_ir:name", obj.name)
    if obj.role:
        prim.SetCustomDataByKey("scene_ir:role", obj.role)


class _PrimNames:
    """IR names -> valid, unique USD prim names (other characters become '_')."""

    def __init__(self) -> None:
        self.used: dict[str, str] = {}

    def __call__(self, name: str) -> str:
        clean = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)
        if not clean or clean[0].isdigit():
            clean = "_" + clean
        while clean in self.used and self.used[clean] != name:
            clean += "_"
        self.used[clean] = name
        return clean


def _new_stage() -> Any:
    """An in-memory stage: Y up, metres, /World as default prim, /World/Looks for materials."""
    _, _, Usd, UsdGeom, *_ = _pxr()
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    UsdGeom.Scope.Define(stage, "/World/Looks")
    return stage


def _add_rectangle(stage: Any, obj: Rectangle, pn: str) -> tuple[Any, Any]:
    """One quad per check in the unit square, per-face displayColor, placed by an exact double transform."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    mat = obj.material
    rows, cols = mat.grid.shape
    pos, _, _ = grid_quads(rows, cols)
    mesh = UsdGeom.Mesh.Define(stage, f"/World/{pn}")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pos))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([4] * (rows * cols)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(list(range(4 * rows * cols))))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateDoubleSidedAttr(bool(mat.two_sided))
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(-1, -1, 0), Gf.Vec3f(1, 1, 0)]))
    mesh.CreateNormalsAttr(Vt.Vec3fArray([Gf.Vec3f(0, 0, 1)] * len(pos)))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    colours = np.repeat(mat.grid.reshape(-1)[:, None], 3, axis=1).astype(np.float32)
    mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform).Set(Vt.Vec3fArray.FromNumpy(colours))
    mesh.AddTransformOp(UsdGeom.XformOp.PrecisionDouble).Set(_matrix(Gf, rect_matrix(obj)))
    look = _surface(stage, f"/World/Looks/{pn}", "displayColor", diffuse=None, roughness=1.0)
    return mesh.GetPrim(), look


def _add_sphere(stage: Any, obj: Sphere, pn: str) -> tuple[Any, Any]:
    """The unit UV-sphere mesh under an exact double translate (centre) and scale (radius), matte or plastic."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    mat = obj.material
    pos, tri = unit_sphere(*SPHERE_SEGMENTS)
    sph = UsdGeom.Mesh.Define(stage, f"/World/{pn}")
    sph.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pos, dtype=np.float32)))
    sph.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(tri)))
    sph.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in tri.reshape(-1)]))
    sph.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    nrm = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    sph.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(nrm, dtype=np.float32)))
    sph.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    sph.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(-1, -1, -1), Gf.Vec3f(1, 1, 1)]))
    r = float(obj.radius)
    sph.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*obj.center))
    sph.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(r, r, r))
    sph.GetPrim().SetCustomDataByKey("scene_ir:shape", "sphere")
    if isinstance(mat, Plastic):
        rho = mat.diffuse_reflectance
        look = _surface(stage, f"/World/Looks/{pn}", None, diffuse=rho, roughness=0.0, ior=mat.eta)
        sph.GetPrim().SetCustomDataByKey("scene_ir:ext_ior", mat.ext_ior)
        sph.GetPrim().SetCustomDataByKey("scene_ir:material", "plastic")
    else:
        rho = mat.reflectance
        look = _surface(stage, f"/World/Looks/{pn}", None, diffuse=rho, roughness=1.0)
    sph.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*(3 * [rho]))]))
    return sph.GetPrim(), look


def _add_lights(stage: Any, scene: Scene, prim_name: _PrimNames) -> None:
    """Sphere lights (intensity = radiance, normalize off) and the environment as a texture-less DomeLight."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    for light in scene.lights:
        lt = UsdLux.SphereLight.Define(stage, f"/World/{prim_name(light.name)}")
        lt.CreateRadiusAttr(float(light.radius))
        lt.CreateIntensityAttr(float(light.radiance))
        lt.CreateExposureAttr(0.0)
        lt.CreateNormalizeAttr(False)
        lt.CreateColorAttr(Gf.Vec3f(1.0, 1.0, 1.0))
        lt.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*light.center))
        _tag(lt.GetPrim(), light)
        lt.GetPrim().SetCustomDataByKey("scene_ir:radiance", float(light.radiance))
    if scene.environment is not None:
        dome = UsdLux.DomeLight.Define(stage, "/World/environment")
        dome.CreateIntensityAttr(float(scene.environment.radiance))
        dome.CreateExposureAttr(0.0)
        dome.CreateNormalizeAttr(False)
        dome.CreateColorAttr(Gf.Vec3f(1.0, 1.0, 1.0))  # authored: some readers keep their own world colour otherwise
        dome.GetPrim().SetCustomDataByKey("scene_ir:radiance", float(scene.environment.radiance))


def _add_camera(stage: Any, scene: Scene) -> None:
    """A perspective camera from focal length and apertures (tenths of a scene unit)."""
    Gf, _, _, UsdGeom, *_ = _pxr()
    cam = scene.camera
    ucam = UsdGeom.Camera.Define(stage, "/World/camera")
    ucam.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    ucam.CreateFocalLengthAttr(FOCAL_LENGTH)
    ucam.CreateHorizontalApertureAttr(2 * FOCAL_LENGTH * math.tan(math.radians(cam.fov_x_deg) / 2))
    ucam.CreateVerticalApertureAttr(2 * FOCAL_LENGTH * math.tan(math.radians(cam.fov_y_deg) / 2))
    near, far = clip_range(scene)
    ucam.CreateClippingRangeAttr(Gf.Vec2f(near, far))
    ucam.AddTransformOp(UsdGeom.XformOp.PrecisionDouble).Set(_matrix(Gf, camera_matrix(cam)))


def _layer_data(stage: Any, scene: Scene) -> None:
    """What USD cannot hold, and the approximations record, in the root layer's customLayerData."""
    *_, Vt = _pxr()
    meta = {
        **format_record(scene),
        "units": "lengths in scene units (metersPerUnit 1); light intensity = emitted radiance",
    }
    approx = approximations(scene)
    stage.GetRootLayer().customLayerData = {
        "scene_ir:meta": json.dumps(meta),
        "scene_ir:approximations": json.dumps(approx),
        "scene_ir:approximations_text": Vt.StringArray(
            [f"{a['item']}: {a['approximation']} ({a['error']})" for a in approx]
        ),
    }


def to_usd(scene: Scene) -> Any:
    """IR -> an in-memory ``Usd.Stage`` holding ``scene`` (pure: writes no file)."""
    *_, UsdShade, _ = _pxr()
    stage = _new_stage()
    prim_name = _PrimNames()
    for obj in scene.shapes:
        pn = prim_name(obj.name)
        prim, look = _add_rectangle(stage, obj, pn) if isinstance(obj, Rectangle) else _add_sphere(stage, obj, pn)
        UsdShade.MaterialBindingAPI.Apply(prim).Bind(look)
        _tag(prim, obj)
    _add_lights(stage, scene, prim_name)
    _add_camera(stage, scene)
    _layer_data(stage, scene)
    return stage


def validate(stage: Any) -> list[str]:
    """Errors reported by all registered ``pxr.UsdValidation`` validators (empty when clean)."""
    from pxr import UsdValidation

    ctx = UsdValidation.ValidationContext(UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
    errors = ctx.Validate(stage)
    return [
        f"{e.GetName()}: {e.GetMessage()}" for e in errors if e.GetType() == UsdValidation.ValidationErrorType.Error
    ]


def write(scene: Scene, path: str | Path) -> list[dict[str, str]]:
    """Write ``.usda``, ``.usdc`` or ``.usdz`` (by extension) atomically; returns the approximations record."""
    from scene_ir.outputs import atomic_outputs

    path = Path(path)
    ext = path.suffix.lower()
    stage = to_usd(scene)
    with atomic_outputs() as outs:
        tmp = outs.path(path)
        with tempfile.TemporaryDirectory() as td:
            if ext == ".usdz":
                from pxr import UsdUtils

                inner = Path(td) / (path.stem + ".usdc")
                stage.GetRootLayer().Export(str(inner))
                out = Path(td) / path.name
                if not UsdUtils.CreateNewUsdzPackage(str(inner), str(out)):
                    raise SceneError(str(path), "USD could not create the usdz package")
            else:
                out = Path(td) / path.name
                if not stage.GetRootLayer().Export(str(out)):
                    raise SceneError(str(path), "USD could not write the layer")
            shutil.move(str(out), tmp)
    return approximations(scene)


def from_usd(stage: Any, source: str = "usd") -> Scene:
    """Rebuild the IR from a stage written by :func:`to_usd` (or one shaped like it)."""
    try:
        return _from_usd(stage)
    except SceneError as exc:
        raise SceneError(source, str(exc)) from None
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
        raise SceneError(source, f"unexpected USD content ({type(exc).__name__}: {exc})") from None


def _local(xf: Any) -> np.ndarray:
    return np.array(xf.GetLocalTransformation(), dtype=np.float64).T


def _read_mesh(prim: Any, name: str, role: Any) -> Rectangle:
    """A rectangle from a quad mesh in the unit square: the grid from per-face displayColor."""
    _, _, _, UsdGeom, *_ = _pxr()
    mesh = UsdGeom.Mesh(prim)
    m = _local(mesh)
    pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float64)
    counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
    idx = np.array(mesh.GetFaceVertexIndicesAttr().Get())
    if not (counts == 4).all():
        raise SceneError(f"mesh '{name}'", "only quad meshes of rectangles are read")
    col = np.array(mesh.GetDisplayColorPrimvar().Get(), dtype=np.float64)
    cen = pts[idx.reshape(-1, 4)].mean(axis=1)
    vals = col[:, 0] if len(col) == len(cen) else np.full(len(cen), col[0, 0])
    grid = grid_from_cells(pts, cen, vals, f"mesh '{name}'")
    two = bool(mesh.GetDoubleSidedAttr().Get())
    if grid.size == 1:
        mat = Diffuse(reflectance=float(grid[0, 0]), two_sided=two)
    else:
        mat = Diffuse(checks=tuple(tuple(float(x) for x in r) for r in grid), two_sided=two)
    return Rectangle(name=name, role=role, center=_v(m[:3, 3]), u=_v(m[:3, 0]), v=_v(m[:3, 1]), material=mat)


def _read_sphere(stage: Any, prim: Any, name: str, role: Any) -> Sphere:
    """A sphere (a tagged unit-sphere mesh, or a UsdGeom.Sphere): matte by displayColor, or plastic."""
    _, _, _, UsdGeom, _, UsdShade, _ = _pxr()
    sph = UsdGeom.Sphere(prim) if prim.IsA(UsdGeom.Sphere) else UsdGeom.Mesh(prim)
    m = _local(sph)
    colour = float(sph.GetDisplayColorAttr().Get()[0][0])
    if prim.GetCustomDataByKey("scene_ir:material") == "plastic":
        ext = float(prim.GetCustomDataByKey("scene_ir:ext_ior") or 1.0)
        look = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
        shader = UsdShade.Shader(stage.GetPrimAtPath(look.GetPath().AppendChild("surface")))
        ior = float(shader.GetInput("ior").Get())
        mat: Diffuse | Plastic = Plastic(diffuse_reflectance=colour, int_ior=ior * ext, ext_ior=ext)
    else:
        mat = Diffuse(reflectance=colour)
    scale = float(np.linalg.norm(m[:3, 0]))
    radius = float(sph.GetRadiusAttr().Get()) * scale if prim.IsA(UsdGeom.Sphere) else scale
    return Sphere(name=name, role=role, center=_v(m[:3, 3]), radius=radius, material=mat)


def _light_radiance(light: Any, prim: Any) -> float:
    """intensity · 2^exposure (· colour); the exact float64 value rides along in customData (float32 attributes)."""
    radiance = float(light.GetIntensityAttr().Get()) * 2.0 ** float(light.GetExposureAttr().Get() or 0.0)
    colour = light.GetColorAttr().Get()
    if colour is not None:
        radiance *= float(colour[0])
    exact = prim.GetCustomDataByKey("scene_ir:radiance")
    if exact is not None and math.isclose(exact, radiance, rel_tol=tol.readback_f32):
        radiance = float(exact)
    return radiance


def _read_camera(prim: Any, meta: dict[str, Any]) -> Camera:
    """The IR camera from focal length and apertures; image size, axis, up and target distance from layer data."""
    _, _, _, UsdGeom, *_ = _pxr()
    ucam = UsdGeom.Camera(prim)
    m = _local(ucam)
    f = float(ucam.GetFocalLengthAttr().Get())
    fovx = math.degrees(2 * math.atan(float(ucam.GetHorizontalApertureAttr().Get()) / (2 * f)))
    fovy = math.degrees(2 * math.atan(float(ucam.GetVerticalApertureAttr().Get()) / (2 * f)))
    cm = meta.get("camera", {})
    axis = cm.get("fov_axis", "x")
    origin = m[:3, 3]
    fwd = -m[:3, 2] / np.linalg.norm(m[:3, 2])
    width = int(cm.get("width", 512))
    aspect_h = max(1, round(width * math.tan(math.radians(fovy) / 2) / math.tan(math.radians(fovx) / 2)))
    return Camera(
        origin=_v(origin),
        target=_v(origin + float(cm.get("target_distance", 1.0)) * fwd),
        up=tuple(cm.get("up", list(m[:3, 1]))),
        fov_deg=fovx if axis == "x" else fovy,
        fov_axis=axis,
        width=width,
        height=int(cm.get("height", aspect_h)),
    )


def _from_usd(stage: Any) -> Scene:
    _, _, Usd, UsdGeom, UsdLux, *_ = _pxr()
    meta = json.loads(stage.GetRootLayer().customLayerData.get("scene_ir:meta", "{}"))
    shapes: list[Rectangle | Sphere] = []
    lights: list[SphereLight] = []
    env = camera = None
    for prim in Usd.PrimRange(stage.GetDefaultPrim() or stage.GetPseudoRoot()):
        name = prim.GetCustomDataByKey("scene_ir:name") or prim.GetName()
        role = prim.GetCustomDataByKey("scene_ir:role")
        if prim.IsA(UsdGeom.Mesh) and prim.GetCustomDataByKey("scene_ir:shape") != "sphere":
            shapes.append(_read_mesh(prim, name, role))
        elif prim.IsA(UsdGeom.Sphere) or prim.IsA(UsdGeom.Mesh):
            shapes.append(_read_sphere(stage, prim, name, role))
        elif prim.IsA(UsdLux.SphereLight):
            lt = UsdLux.SphereLight(prim)
            center, radius = _v(_local(lt)[:3, 3]), float(lt.GetRadiusAttr().Get())
            radiance = _light_radiance(lt, prim)
            lights.append(SphereLight(name=name, role=role or "light", center=center, radius=radius, radiance=radiance))
        elif prim.IsA(UsdLux.DomeLight):
            env = UniformEnvironment(radiance=_light_radiance(UsdLux.DomeLight(prim), prim))
        elif prim.IsA(UsdGeom.Camera):
            camera = _read_camera(prim, meta)
    if camera is None:
        raise SceneError("camera", "the stage has no UsdGeom.Camera")
    return Scene(
        name=meta.get("name", "scene"),
        shapes=tuple(shapes),
        lights=tuple(lights),
        environment=env,
        camera=camera,
        render=RenderHints(**meta["render"]) if "render" in meta else RenderHints(),
    )


def _v(a: np.ndarray) -> tuple[float, float, float]:
    return tuple(0.0 if abs(float(x)) < tol.snap_zero else float(x) for x in a)  # type: ignore[return-value]


#: Longest chain of layers (sublayers, references, payloads) followed when checking a file's dependencies.
MAX_LAYERS = 256


def check_dependencies(path: Path) -> None:
    """Refuse a USD file whose sublayers, references or payloads (followed through every layer) leave its folder.

    Only the layers themselves are opened (nothing is composed), with USD's
    diagnostics kept off the terminal.
    """
    _, Sdf, *_ = _pxr()
    folder = path.parent
    todo, seen = [path.resolve()], set()
    while todo and len(seen) < MAX_LAYERS:
        layer_path = todo.pop()
        if layer_path in seen:
            continue
        seen.add(layer_path)
        try:
            with silenced_stderr():
                layer = Sdf.Layer.FindOrOpen(str(layer_path))
        except Exception:  # pxr raises Tf.ErrorException for unreadable layers
            layer = None
        if layer is None:
            raise SceneError(str(path), f"not a readable USD file ({layer_path.name} cannot be parsed)")
        for dep in layer.GetCompositionAssetDependencies():
            target = inside_folder(dep, layer_path.parent, str(path), root=folder, decode=False)
            if target.is_file() and target.suffix.lower() in (".usd", ".usda", ".usdc"):
                todo.append(target)


def read(path: str | Path) -> Scene:
    """Read a ``.usda``/``.usdc``/``.usdz`` file into the IR (nothing outside its folder is read)."""
    _, _, Usd, *_ = _pxr()
    p = Path(path)
    if not p.is_file():
        raise SceneError(str(p), "no such file")
    check_dependencies(p)
    try:
        with silenced_stderr():
            stage = Usd.Stage.Open(str(p))
    except Exception as exc:  # pxr raises Tf.ErrorException
        first = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise SceneError(str(p), f"not a readable USD file ({first.strip()[:160]})") from None
    if stage is None:
        raise SceneError(str(p), "not a readable USD file")
    return from_usd(stage, str(p))
