"""USD import: stage -> IR (nothing outside the file's folder is read)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.geometry import grid_from_cells
from scene_ir.ir import Camera, Diffuse, Plastic, Rectangle, RenderHints, Scene, Sphere, SphereLight, UniformEnvironment
from scene_ir.sandbox import inside_folder, silenced_stderr
from scene_ir.tol import tol

from .common import _pxr

__all__ = ["check_dependencies", "from_usd", "read"]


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
