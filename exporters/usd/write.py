"""USD export (``.usda`` / ``.usdc`` / ``.usdz``): IR -> stage (:func:`to_usd`), and the file write.

Exactness:

* Rectangles are the shape's mesh, one quad per check in the unit square ([−1, 1]² in z = 0), placed by a
  double ``xformOp:transform`` with columns u, v, normalize(u × v) and the centre: the IR's float64 geometry
  exactly. Per-check reflectances are uniform (per-face) ``primvars:displayColor`` (float32), read by the
  UsdPreviewSurface through a ``UsdPrimvarReader_float3``.
* Spheres are the shape's unit UV-sphere mesh (``SPHERE_SEGMENTS``) under a double ``xformOp:translate``
  (centre) and a uniform double ``xformOp:scale`` (radius), tagged ``scene_ir:shape = "sphere"``: exact centre
  and radius, and consumers that drop a ``UsdGeom.Sphere``'s material binding (Blender) keep it on a mesh.
  The importer also reads ``UsdGeom.Sphere`` prims (files written before).
* Disks (USD has no disk prim) are the unit disk's fan (``DISK_SEGMENTS``) under a double transform (columns
  r·e1, r·e2, normal, centre), tagged ``scene_ir:shape = "disk"``, the exact disk in customData
  ``scene_ir:disk``; the fan's area is short of πr² (recorded).
* What a shape, material or light becomes is registered per IR kind (:func:`scene_ir.kinds.dispatch`); an
  unregistered kind is refused in one line naming the object, its kind and the USD export.
* Sphere lights are ``UsdLux.SphereLight`` of the lamp's radius, normalize on, intensity 4πr²·L (× colour as
  in :mod:`.colours`), treatAsPoint off under a double translate, r and L exact in customData, so that
  viewers lighting only from UsdLux lights (Storm, RealityKit, EEVEE) light the room. No emissive mesh (path
  tracers would count the lamp twice), no black occluder (Blender's importer cannot be told that shadow rays
  ignore it; docs/blender/README.md). The uniform environment is a ``DomeLight``, no texture, colour 1 authored.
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

from scene_ir.colour import is_grey
from scene_ir.colour_io import colour_approximations, written_rgb
from scene_ir.errors import SceneError
from scene_ir.geometry import camera_matrix
from scene_ir.ir import (
    EYES,
    Camera,
    Diffuse,
    DirectionalLight,
    Disk,
    Plastic,
    PointLight,
    Rectangle,
    Scene,
    Sphere,
    SphereLight,
)
from scene_ir.kinds import dispatch
from scene_ir.mesh import ShapeMesh, disk_tessellation_error, sphere_tessellation_error
from scene_ir.raycast import clip_range
from scene_ir.records import Approximation, ApproximationRecord
from scene_ir.scenefile import format_record
from scene_ir.views import reflected_approximations

from .colours import cell_rgb, exact, keep_exact, lux_value, surface_colour
from .common import FOCAL_LENGTH, SPHERE_SEGMENTS, _pxr
from .shading import preview_surface as _surface

__all__ = ["RECORD", "TIER", "approximations", "to_usd", "validate", "write"]


#: The tier's name in refusals and in its approximations record.
TIER = "the USD export"
#: Disk tessellation (rim segments, rings): one fan of 64 triangles, the rim's vertices on the circle (as glTF's).
DISK_SEGMENTS = (64, 1)
#: What the USD stage cannot hold exactly, registered per IR kind (:func:`approximations` collects it).
RECORD = ApproximationRecord(TIER)
_prim = dispatch(TIER)  # shape, stage, prim name -> (its mesh prim, the colour primvar its look reads or None)
_look = dispatch(TIER, owner=1)  # material, shape, stage, prim name, prim, primvar -> its UsdShade.Material
_base = dispatch(TIER, owner=1)  # material, shape -> (rows, cols) base reflectances (its display colours)
_light = dispatch(TIER)  # light, stage, path -> its prims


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
    """What the USD stage cannot hold exactly, and what was done instead (:data:`RECORD`, in its order)."""
    return RECORD(scene)


@RECORD.entry()
def _always(scene: Scene) -> list[Approximation]:
    return [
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


@RECORD.entry(SphereLight)
def _sphere_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "sphere-lights",
            "sphere lights",
            "UsdLux.SphereLight of the lamp's radius (float32), normalize on, intensity x color = 4 pi r^2 x "
            "radiance, treatAsPoint off (the exact values in customData); no emissive mesh and no black occluder",
            "a UsdLux light is not geometry: light coming back to the lamp passes through it instead of being "
            "absorbed. Blender 5.0 imports a normalized soft-falloff point light of radius r: Cycles reads the walls "
            "+10% against the Mitsuba reference, EEVEE every wall and patch within 4% of EEVEE on the native "
            "Blender room (docs/blender/README.md); Storm, RealityKit and other UsdLux viewers light from it",
        )
    ]


@RECORD.entry(PointLight)
def _point_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "point-lights",
            "point lights",
            "UsdLux.SphereLight with treatAsPoint, radius 0, normalize on, intensity = 4 x the "
            "IR's intensity (a normalized sphere light's intensity per steradian is intensity/4), exposure 0",
            "values exact (intensity float32); renderers that ignore normalize or treatAsPoint show "
            "no light or a light of another strength",
        )
    ]


@RECORD.entry(DirectionalLight)
def _directional_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "directional-lights",
            "directional lights",
            "UsdLux.DistantLight, angle 0, normalize on, intensity = the IR's irradiance; a "
            "double orient op maps its local -Z onto the direction",
            "direction to float64 rounding; intensity float32; renderers that need a non-zero angle "
            "widen it (soft shadows)",
        )
    ]


@RECORD.entry(Sphere)
def _spheres(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "sphere-tessellation",
            "spheres",
            f"UV sphere mesh, {SPHERE_SEGMENTS[0]}x{SPHERE_SEGMENTS[1]} segments, instead of "
            "UsdGeom.Sphere (whose material binding Blender drops); centre and radius exact in the double "
            "translate and scale ops",
            f"surface up to {sphere_tessellation_error(*SPHERE_SEGMENTS):.3%} of the radius inside the true sphere",
        )
    ]


@RECORD.entry(Disk)
def _disks(scene: Scene, objs: list[Any]) -> list[Approximation]:
    area, gap = disk_tessellation_error(*DISK_SEGMENTS)
    return [
        Approximation(
            "disk-tessellation",
            "disks",
            f"polygon fan mesh of {DISK_SEGMENTS[0]} triangles (rim vertices on the circle; USD has no disk "
            "prim) under a double transform; the exact centre, normal and radius in the prim's customData "
            "scene_ir:disk",
            f"area {area:.3%} short of pi*r^2; the rim's edges up to {gap:.3%} of the radius inside the circle",
        )
    ]


@RECORD.entry(Plastic)
def _plastic(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "plastic",
            "plastic",
            "UsdPreviewSurface roughness 0, ior = int_ior/ext_ior; ext_ior in customData",
            "renderer's dielectric model instead of Mitsuba's plastic",
        )
    ]


@RECORD.entry(Diffuse)
def _one_sided(scene: Scene, objs: list[Any]) -> list[Approximation]:
    if all(o.material.two_sided for o in objs):
        return []
    return [
        Approximation(
            "one-sided",
            "one-sided surfaces",
            "doubleSided false (back faces culled)",
            "seen from behind they vanish instead of showing black",
        )
    ]


@RECORD.entry()
def _diffuse(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "diffuse",
            "diffuse surfaces",
            "UsdPreviewSurface metallic workflow, metallic 0, ior 1 (no specular reflection at "
            "any angle), specularColor 0, roughness 1",
            "none in renderers that follow UsdPreviewSurface; not checked here in Blender (its importer "
            "takes ior 1 as Principled IOR 1, which has no specular)",
        )
    ]


@RECORD.entry()
def _colour(scene: Scene) -> list[Approximation]:
    """Linear Rec. 709 RGB for colour, the exact values in customData (none for a grey scene)."""
    return colour_approximations(scene, "the prims' customData (scene_ir:value, scene_ir:checks)")


@RECORD.entry()
def _reflected_approximation(scene: Scene) -> list[Approximation]:
    """The record's entry for a scene with reflected lighting (none without)."""
    return reflected_approximations(
        scene,
        "USD has no way to say that some objects reflect other lights: kept in the root layer's customLayerData "
        "(scene_ir:meta), read back by `scene-ir import`",
    )


def _matrix(Gf: Any, m: np.ndarray) -> Any:
    # Gf matrices use row vectors: translation in the last row.
    return Gf.Matrix4d(*[float(x) for x in m.T.reshape(-1)])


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


def _quads(tri: np.ndarray) -> np.ndarray:
    """A rectangle mesh's triangle pairs (a, b, c), (a, c, d) as its quads (a, b, c, d), corners in ring order."""
    first, second = tri[0::2], tri[1::2]
    if not (np.array_equal(first[:, 0], second[:, 0]) and np.array_equal(first[:, 2], second[:, 1])):
        raise ValueError("the triangles do not pair into quads")  # pragma: no cover - the shape's mesh always does
    return np.concatenate([first, second[:, 2:]], axis=1)


def _mesh_prim(stage: Any, path: str, m: ShapeMesh, faces: np.ndarray, extent: tuple, two_sided: bool | None) -> Any:
    """A ``UsdGeom.Mesh`` of the shape's local mesh ``m`` (float32 points and vertex normals, ``faces`` (F, k)
    vertex indices, no subdivision); ``two_sided`` None leaves doubleSided unauthored."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(m.positions, dtype=np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([faces.shape[1]] * len(faces)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in faces.reshape(-1)]))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    if two_sided is not None:
        mesh.CreateDoubleSidedAttr(two_sided)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*extent[0]), Gf.Vec3f(*extent[1])]))
    mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(m.normals, dtype=np.float32)))
    mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    return mesh


def _two_sided(obj: Any) -> bool:
    """Whether the shape's material reflects on both faces (materials without the notion are one-sided)."""
    return bool(getattr(obj.material, "two_sided", False))


@_prim.register
def _(obj: Rectangle, stage: Any, pn: str) -> tuple[Any, str]:
    """The shape's mesh as one quad per check, per-face displayColor, placed by an exact double transform."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    m = obj.mesh(1, obj.material.cells)
    faces = _quads(m.triangles)
    mesh = _mesh_prim(stage, f"/World/{pn}", m, faces, ((-1, -1, 0), (1, 1, 0)), _two_sided(obj))
    colours = _base(obj.material, obj).reshape(-1, 3)[m.cells[faces[:, 0]]].astype(np.float32)
    mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform).Set(Vt.Vec3fArray.FromNumpy(colours))
    mesh.AddTransformOp(UsdGeom.XformOp.PrecisionDouble).Set(_matrix(Gf, obj.to_world))
    return mesh.GetPrim(), "displayColor"


def _sphere_mesh(stage: Any, path: str, obj: Sphere) -> Any:
    """The shape's unit UV-sphere mesh under an exact double translate (centre) and scale (radius)."""
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    m = obj.mesh(SPHERE_SEGMENTS)
    sph = _mesh_prim(stage, path, m, m.triangles, ((-1, -1, -1), (1, 1, 1)), None)
    r = float(obj.radius)
    sph.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*obj.center))
    sph.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(r, r, r))
    sph.GetPrim().SetCustomDataByKey("scene_ir:shape", "sphere")
    return sph


def _display_colour(prim: Any, rgb: np.ndarray) -> None:
    Gf, _, _, UsdGeom, _, _, Vt = _pxr()
    UsdGeom.Mesh(prim).CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*(float(c) for c in rgb))]))


@_prim.register
def _(obj: Sphere, stage: Any, pn: str) -> tuple[Any, None]:
    """A sphere mesh (:func:`_sphere_mesh`) with one displayColor."""
    prim = _sphere_mesh(stage, f"/World/{pn}", obj).GetPrim()
    _display_colour(prim, _base(obj.material, obj)[0, 0])
    return prim, None


@_prim.register
def _(obj: Disk, stage: Any, pn: str) -> tuple[Any, None]:
    """The unit disk's fan (USD has no disk prim) under the disk's exact double ``to_world``; the exact disk in
    customData ``scene_ir:disk``."""
    Gf, _, _, UsdGeom, _, _, _ = _pxr()
    m = obj.mesh(*DISK_SEGMENTS)
    mesh = _mesh_prim(stage, f"/World/{pn}", m, m.triangles, ((-1, -1, 0), (1, 1, 0)), _two_sided(obj))
    mesh.AddTransformOp(UsdGeom.XformOp.PrecisionDouble).Set(_matrix(Gf, obj.to_world))
    prim = mesh.GetPrim()
    prim.SetCustomDataByKey("scene_ir:shape", "disk")
    exact = {"center": Gf.Vec3d(*obj.center), "normal": Gf.Vec3d(*obj.normal), "radius": float(obj.radius)}
    prim.SetCustomDataByKey("scene_ir:disk", exact)
    _display_colour(prim, _base(obj.material, obj)[0, 0])
    return prim, None


@_base.register
def _(mat: Diffuse, obj: Any) -> np.ndarray:
    """(rows, cols, 3) linear Rec. 709 RGB of the cells (grey: the value in each channel)."""
    return cell_rgb(mat)


@_base.register
def _(mat: Plastic, obj: Any) -> np.ndarray:
    return written_rgb(mat.diffuse_reflectance, True).reshape(1, 1, 3)


@_look.register
def _(mat: Diffuse, obj: Any, stage: Any, pn: str, prim: Any, varname: str | None) -> Any:
    """Matte: the colour primvar (checks) or the uniform reflectance, roughness 1, no specular."""
    keep_exact(prim, mat)
    rho = None if varname else surface_colour(mat.reflectance, True)
    return _surface(stage, f"/World/Looks/{pn}", varname, diffuse=rho, roughness=1.0)


@_look.register
def _(mat: Plastic, obj: Any, stage: Any, pn: str, prim: Any, varname: str | None) -> Any:
    """Plastic: the base reflectance, roughness 0, ior = η; ext_ior and the kind in the prim's customData."""
    if not is_grey(mat.diffuse_reflectance):
        exact(prim, "value", mat.diffuse_reflectance)
    rho = surface_colour(mat.diffuse_reflectance, True)
    look = _surface(stage, f"/World/Looks/{pn}", None, diffuse=rho, roughness=0.0, ior=mat.eta)
    prim.SetCustomDataByKey("scene_ir:ext_ior", mat.ext_ior)
    prim.SetCustomDataByKey("scene_ir:material", "plastic")
    return look


@_light.register
def _(light: SphereLight, stage: Any, path: str) -> None:
    """A normalized SphereLight of radius r, intensity 4πr²·L, under a double translate; r, L exact in customData."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    lt = UsdLux.SphereLight.Define(stage, path)
    r = float(light.radius)
    lt.CreateTreatAsPointAttr(False)
    lt.CreateRadiusAttr(r)
    lt.CreateExtentAttr([Gf.Vec3f(-r, -r, -r), Gf.Vec3f(r, r, r)])
    value, colour = lux_value(lt, light.radiance)
    lt.CreateIntensityAttr(4.0 * math.pi * r * r * value)  # normalized: radiance = intensity / (4 pi r^2)
    lt.CreateNormalizeAttr(True)  # Blender imports it as its own normalized light (EEVEE: the native room)
    lt.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*light.center))
    prim = lt.GetPrim()
    prim.SetCustomDataByKey("scene_ir:radius", r)
    if is_grey(light.radiance):
        prim.SetCustomDataByKey("scene_ir:radiance", float(light.radiance))
    _lux_common(lt, light, colour)


@_light.register
def _(light: PointLight, stage: Any, path: str) -> None:
    """A normalized point-like SphereLight of intensity 4·I under a double translate."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    lt = UsdLux.SphereLight.Define(stage, path)
    lt.CreateTreatAsPointAttr(True)
    lt.CreateRadiusAttr(0.0)
    value, colour = lux_value(lt, light.intensity)
    lt.CreateIntensityAttr(4.0 * value)
    lt.CreateNormalizeAttr(True)
    lt.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*light.position))
    lt.GetPrim().SetCustomDataByKey("scene_ir:intensity", value)
    _lux_common(lt, light, colour)


@_light.register
def _(light: DirectionalLight, stage: Any, path: str) -> None:
    """A normalized DistantLight (intensity = irradiance) under a double orient op."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    lt = UsdLux.DistantLight.Define(stage, path)
    lt.CreateAngleAttr(0.0)
    value, colour = lux_value(lt, light.irradiance)
    lt.CreateIntensityAttr(value)
    lt.CreateNormalizeAttr(True)
    x, y, z, w = light.rotation_from_minus_z
    lt.AddOrientOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Quatd(w, x, y, z))
    lt.GetPrim().SetCustomDataByKey("scene_ir:irradiance", value)
    lt.GetPrim().SetCustomDataByKey("scene_ir:direction", Gf.Vec3d(*light.unit_direction))
    _lux_common(lt, light, colour)


def _lux_common(lt: Any, light: SphereLight | PointLight | DirectionalLight, colour: list[float] | None = None) -> None:
    """What every UsdLux light gets: exposure 0, white (or its colour), its kind and name in customData."""
    Gf, *_ = _pxr()
    lt.CreateExposureAttr(0.0)
    lt.CreateColorAttr(Gf.Vec3f(*(colour or (1.0, 1.0, 1.0))))
    lt.GetPrim().SetCustomDataByKey("scene_ir:type", light.type)
    _tag(lt.GetPrim(), light)


def _add_lights(stage: Any, scene: Scene, prim_name: _PrimNames) -> None:
    """Every light (registered per kind) and the environment as a texture-less DomeLight."""
    Gf, _, _, UsdGeom, UsdLux, _, _ = _pxr()
    for light in scene.lights:
        _light(light, stage, f"/World/{prim_name(light.name)}")
    if scene.environment is not None:
        dome = UsdLux.DomeLight.Define(stage, "/World/environment")
        value, colour = lux_value(dome, scene.environment.radiance)
        dome.CreateIntensityAttr(value)
        dome.CreateExposureAttr(0.0)
        dome.CreateNormalizeAttr(False)
        # authored: some readers keep their own world colour otherwise
        dome.CreateColorAttr(Gf.Vec3f(*(colour or (1.0, 1.0, 1.0))))
        if colour is None:
            dome.GetPrim().SetCustomDataByKey("scene_ir:radiance", value)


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
    """IR -> an in-memory ``Usd.Stage`` holding ``scene`` (pure: writes no file); a kind USD has no registration
    for is refused in one line."""
    *_, UsdShade, _ = _pxr()
    stage = _new_stage()
    prim_name = _PrimNames()
    for obj in scene.shapes:
        pn = prim_name(obj.name)
        prim, varname = _prim(obj, stage, pn)
        look = _look(obj.material, obj, stage, pn, prim, varname)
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
