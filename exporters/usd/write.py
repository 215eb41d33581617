"""USD export (``.usda`` / ``.usdc`` / ``.usdz``): IR -> stage (:func:`to_usd`), and the file write.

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
* Sphere lights are emissive sphere meshes (the unit UV sphere under the exact
  translate and scale; UsdPreviewSurface black, no specular, ``emissiveColor``
  = radiance), tagged ``scene_ir:type = "sphere_light"``: an opaque black
  sphere that emits, as the IR's lamp is. Blender's importer turns a
  ``UsdLux.SphereLight`` into a soft-falloff point light that nothing occludes
  (walls 6–12% too bright in Cycles); this form reads within +0.4% there
  (docs/blender/README.md). The uniform environment is a ``DomeLight`` without
  a texture, colour (1, 1, 1) authored.
* Point lights are ``UsdLux.SphereLight`` with ``treatAsPoint`` true, radius 0,
  normalize on and intensity 4·I (normalized, a sphere light's radiance is
  intensity/(4πr²), so its intensity per steradian πr²·L is intensity/4 at any
  radius), under a double translate op (the position).
* Directional lights are ``UsdLux.DistantLight`` with angle 0, normalize on and
  intensity = irradiance (a normalized distant light's intensity is the
  illuminance it gives), under a double orient op whose quaternion maps the
  light's local −Z (where it shines) onto the IR's unit direction.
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
from scene_ir.geometry import camera_matrix, grid_quads, rect_matrix, sphere_tessellation_error, unit_sphere
from scene_ir.ir import (
    EYES,
    Camera,
    Diffuse,
    DirectionalLight,
    Plastic,
    PointLight,
    Rectangle,
    Scene,
    Sphere,
    SphereLight,
)
from scene_ir.raycast import clip_range
from scene_ir.records import Approximation
from scene_ir.scenefile import format_record
from scene_ir.views import reflected_approximations

from .common import FOCAL_LENGTH, SPHERE_SEGMENTS, _pxr

__all__ = ["approximations", "to_usd", "validate", "write"]


def _camera_approximation(scene: Scene) -> Approximation:
    """The camera's record: float32 apertures, and the eye cameras and window offsets where there are some."""
    cam = scene.camera
    if cam.stereo is None and cam.shift_x == 0.0:
        return Approximation(
            "camera",
            "camera field of view",
            f"focalLength {FOCAL_LENGTH} and apertures (float32)",
            "float32 rounding of the apertures",
        )
    eyes = " and the stereo pair's eyes /World/camera_left, /World/camera_right" if cam.stereo else ""
    return Approximation(
        "camera",
        "camera field of view and window shift",
        f"focalLength {FOCAL_LENGTH}, apertures and horizontalApertureOffset = shift_x x horizontalAperture "
        f"(float32){eyes}; the rig in the layer's scene_ir:meta",
        "float32 rounding of the apertures and offsets",
    )


def approximations(scene: Scene) -> list[Approximation]:
    """What the USD stage cannot hold exactly, and what was done instead."""
    out = [
        Approximation(
            "check-grids",
            "check grids and colours",
            "per-face displayColor (float32)",
            "float32 rounding, relative error < 6e-8",
        ),
        _camera_approximation(scene),
        Approximation(
            "metadata",
            "roles, render hints, image size, camera target distance",
            "prim and layer customData",
            "not used by USD renderers",
        ),
    ]
    out += _light_approximations(scene)
    if any(isinstance(s, Sphere) for s in scene.shapes):
        out.append(
            Approximation(
                "sphere-tessellation",
                "spheres",
                f"UV sphere mesh, {SPHERE_SEGMENTS[0]}x{SPHERE_SEGMENTS[1]} segments, instead of "
                "UsdGeom.Sphere (whose material binding Blender drops); centre and radius exact in the double "
                "translate and scale ops",
                f"surface up to {sphere_tessellation_error(*SPHERE_SEGMENTS):.3%} of the radius inside the true sphere",
            )
        )
    if any(isinstance(getattr(s, "material", None), Plastic) for s in scene.shapes):
        out.append(
            Approximation(
                "plastic",
                "plastic",
                "UsdPreviewSurface roughness 0, ior = int_ior/ext_ior; ext_ior in customData",
                "renderer's dielectric model instead of Mitsuba's plastic",
            )
        )
    if any(isinstance(getattr(s, "material", None), Diffuse) and not s.material.two_sided for s in scene.shapes):
        out.append(
            Approximation(
                "one-sided",
                "one-sided surfaces",
                "doubleSided false (back faces culled)",
                "seen from behind they vanish instead of showing black",
            )
        )
    out.append(
        Approximation(
            "diffuse",
            "diffuse surfaces",
            "UsdPreviewSurface metallic workflow, metallic 0, ior 1 (no specular reflection at "
            "any angle), specularColor 0, roughness 1",
            "none in renderers that follow UsdPreviewSurface; not checked here in Blender (its importer "
            "takes ior 1 as Principled IOR 1, which has no specular)",
        )
    )
    out.extend(_reflected_approximation(scene))
    return out


def _light_approximations(scene: Scene) -> list[Approximation]:
    """Record entries for point and directional lights (none when the scene has neither)."""
    out: list[Approximation] = []
    if any(isinstance(lt, SphereLight) for lt in scene.lights):
        out.append(
            Approximation(
                "sphere-lights",
                "sphere lights",
                "emissive sphere meshes (the UV sphere mesh above; UsdPreviewSurface black, no "
                "specular, emissiveColor = radiance, float32; the exact value in customData), not UsdLux lights",
                "path tracers that light with emissive geometry read them as the IR's opaque emitting "
                "spheres (Blender 5.0 Cycles: walls +0.4% against the Mitsuba reference); rasterizers that light "
                "only with UsdLux lights (Storm) show no light from them",
            )
        )
    if any(isinstance(lt, PointLight) for lt in scene.lights):
        out.append(
            Approximation(
                "point-lights",
                "point lights",
                "UsdLux.SphereLight with treatAsPoint, radius 0, normalize on, intensity = 4 x the "
                "IR's intensity (a normalized sphere light's intensity per steradian is intensity/4), exposure 0",
                "values exact (intensity float32); renderers that ignore normalize or treatAsPoint show "
                "no light or a light of another strength",
            )
        )
    if any(isinstance(lt, DirectionalLight) for lt in scene.lights):
        out.append(
            Approximation(
                "directional-lights",
                "directional lights",
                "UsdLux.DistantLight, angle 0, normalize on, intensity = the IR's irradiance; a "
                "double orient op maps its local -Z onto the direction",
                "direction to float64 rounding; intensity float32; renderers that need a non-zero angle "
                "widen it (soft shadows)",
            )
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
    emissive: float | None = None,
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
    if emissive is not None:
        sh.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(emissive, emissive, emissive))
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


def _sphere_mesh(stage: Any, path: str, center, radius: float) -> Any:
    """The unit UV-sphere mesh under an exact double translate (centre) and scale (radius)."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    pos, tri = unit_sphere(*SPHERE_SEGMENTS)
    sph = UsdGeom.Mesh.Define(stage, path)
    sph.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pos, dtype=np.float32)))
    sph.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(tri)))
    sph.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in tri.reshape(-1)]))
    sph.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    nrm = pos / np.linalg.norm(pos, axis=1, keepdims=True)
    sph.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(nrm, dtype=np.float32)))
    sph.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    sph.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(-1, -1, -1), Gf.Vec3f(1, 1, 1)]))
    r = float(radius)
    sph.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*center))
    sph.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(r, r, r))
    sph.GetPrim().SetCustomDataByKey("scene_ir:shape", "sphere")
    return sph


def _add_sphere(stage: Any, obj: Sphere, pn: str) -> tuple[Any, Any]:
    """A sphere mesh (:func:`_sphere_mesh`), matte or plastic."""
    Gf, _, _, _, _, _, Vt = _pxr()
    mat = obj.material
    sph = _sphere_mesh(stage, f"/World/{pn}", obj.center, obj.radius)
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


def _add_sphere_light(stage: Any, light: SphereLight, pn: str) -> None:
    """An emissive, black, non-specular sphere mesh: emissiveColor = radiance (float32; exact in customData)."""
    _, _, _, _, _, UsdShade, _ = _pxr()
    sph = _sphere_mesh(stage, f"/World/{pn}", light.center, light.radius)
    look = _surface(stage, f"/World/Looks/{pn}", None, diffuse=0.0, roughness=1.0, emissive=float(light.radiance))
    UsdShade.MaterialBindingAPI.Apply(sph.GetPrim()).Bind(look)
    prim = sph.GetPrim()
    prim.SetCustomDataByKey("scene_ir:radiance", float(light.radiance))
    prim.SetCustomDataByKey("scene_ir:type", light.type)
    _tag(prim, light)


def _add_light(stage: Any, light: SphereLight | PointLight | DirectionalLight, path: str) -> None:
    """One light: a sphere light (an emissive sphere mesh), a point light (a normalized point-like SphereLight
    of intensity 4·I) or a directional light (a normalized DistantLight)."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    if isinstance(light, SphereLight):
        _add_sphere_light(stage, light, path.rsplit("/", 1)[1])
        return
    if isinstance(light, PointLight):
        lt = UsdLux.SphereLight.Define(stage, path)
        lt.CreateTreatAsPointAttr(True)
        lt.CreateRadiusAttr(0.0)
        lt.CreateIntensityAttr(4.0 * float(light.intensity))
        lt.CreateNormalizeAttr(True)
        lt.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*light.position))
        lt.GetPrim().SetCustomDataByKey("scene_ir:intensity", float(light.intensity))
    elif isinstance(light, DirectionalLight):
        lt = UsdLux.DistantLight.Define(stage, path)
        lt.CreateAngleAttr(0.0)
        lt.CreateIntensityAttr(float(light.irradiance))
        lt.CreateNormalizeAttr(True)
        x, y, z, w = light.rotation_from_minus_z
        lt.AddOrientOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Quatd(w, x, y, z))
        lt.GetPrim().SetCustomDataByKey("scene_ir:irradiance", float(light.irradiance))
        lt.GetPrim().SetCustomDataByKey("scene_ir:direction", Gf.Vec3d(*light.unit_direction))
    else:
        raise SceneError(light.label, f"{type(light).__name__} is not supported here")
    lt.CreateExposureAttr(0.0)
    lt.CreateColorAttr(Gf.Vec3f(1.0, 1.0, 1.0))
    lt.GetPrim().SetCustomDataByKey("scene_ir:type", light.type)
    _tag(lt.GetPrim(), light)


def _add_lights(stage: Any, scene: Scene, prim_name: _PrimNames) -> None:
    """Every light (:func:`_add_light`) and the environment as a texture-less DomeLight."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    for light in scene.lights:
        _add_light(stage, light, f"/World/{prim_name(light.name)}")
    if scene.environment is not None:
        dome = UsdLux.DomeLight.Define(stage, "/World/environment")
        dome.CreateIntensityAttr(float(scene.environment.radiance))
        dome.CreateExposureAttr(0.0)
        dome.CreateNormalizeAttr(False)
        dome.CreateColorAttr(Gf.Vec3f(1.0, 1.0, 1.0))  # authored: some readers keep their own world colour otherwise
        dome.GetPrim().SetCustomDataByKey("scene_ir:radiance", float(scene.environment.radiance))


def _add_camera(stage: Any, scene: Scene) -> None:
    """``/World/camera`` and, for a stereo rig, ``/World/camera_left`` and ``/World/camera_right``.

    ``/World/camera`` is the scene's camera (for a rig: the midpoint between the eyes, so a USD viewer opens on
    the centred view); each eye camera is :meth:`scene_ir.ir.Camera.eye`, exactly: its pose, and its off-axis
    window as ``horizontalApertureOffset`` = shift_x · horizontalAperture, with ``scene_ir:eye`` in its customData.
    """
    near, far = clip_range(scene)
    cam = scene.camera
    _define_camera(stage, "/World/camera", cam, near, far)
    if cam.stereo is not None:
        for eye in EYES:
            prim = _define_camera(stage, f"/World/camera_{eye}", cam.eye(eye), near, far)
            prim.SetCustomDataByKey("scene_ir:eye", eye)


def _define_camera(stage: Any, path: str, cam: Camera, near: float, far: float) -> Any:
    """A perspective camera from focal length and apertures (tenths of a scene unit); returns its prim."""
    Gf, _, _, UsdGeom, *_ = _pxr()
    ucam = UsdGeom.Camera.Define(stage, path)
    ucam.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    ucam.CreateFocalLengthAttr(FOCAL_LENGTH)
    aperture = 2 * FOCAL_LENGTH * math.tan(math.radians(cam.fov_x_deg) / 2)
    ucam.CreateHorizontalApertureAttr(aperture)
    ucam.CreateVerticalApertureAttr(2 * FOCAL_LENGTH * math.tan(math.radians(cam.fov_y_deg) / 2))
    if cam.shift_x != 0.0:  # the off-axis window, in aperture units (centred cameras author none, as before)
        ucam.CreateHorizontalApertureOffsetAttr(cam.shift_x * aperture)
    ucam.CreateClippingRangeAttr(Gf.Vec2f(near, far))
    ucam.AddTransformOp(UsdGeom.XformOp.PrecisionDouble).Set(_matrix(Gf, camera_matrix(cam)))
    return ucam.GetPrim()


def _layer_data(stage: Any, scene: Scene) -> None:
    """What USD cannot hold, and the approximations record, in the root layer's customLayerData."""
    *_, Vt = _pxr()
    meta = {
        **format_record(scene),
        "units": "lengths in scene units (metersPerUnit 1); sphere-light intensity = emitted radiance; "
        "point lights: intensity = 4 x intensity per steradian (normalized); distant lights: intensity = irradiance",
    }
    approx = approximations(scene)
    stage.GetRootLayer().customLayerData = {
        "scene_ir:meta": json.dumps(meta),
        "scene_ir:approximations": json.dumps([a.to_json() for a in approx]),
        "scene_ir:approximations_text": Vt.StringArray([a.line() for a in approx]),
    }


def to_usd(scene: Scene) -> Any:
    """IR -> an in-memory ``Usd.Stage`` holding ``scene`` (pure: writes no file)."""
    *_, UsdShade, _ = _pxr()
    stage = _new_stage()
    prim_name = _PrimNames()
    for obj in scene.shapes:
        pn = prim_name(obj.name)
        if isinstance(obj, Rectangle):
            prim, look = _add_rectangle(stage, obj, pn)
        elif isinstance(obj, Sphere):
            prim, look = _add_sphere(stage, obj, pn)
        else:
            raise SceneError(obj.label, f"{type(obj).__name__} is not supported here")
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


def write(scene: Scene, path: str | Path) -> list[Approximation]:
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


def _reflected_approximation(scene: Scene) -> list[Approximation]:
    """The record's entry for a scene with reflected lighting (none without)."""
    return reflected_approximations(
        scene,
        "USD has no way to say that some objects reflect other lights: kept in the root layer's customLayerData "
        "(scene_ir:meta), read back by `scene-ir import`",
    )
