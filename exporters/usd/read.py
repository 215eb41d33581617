"""USD import: a thin reader of the stage; :mod:`scene_ir.recognize` turns what it finds into the IR.

The reader composes the stage (nothing outside the file's folder is read), converts ``upAxis`` Z to the
IR's Y up and ``metersPerUnit`` to metres (lengths × metersPerUnit; radiance unchanged; a point light's
intensity × metersPerUnit², so that the picture is the same), and hands every ``Mesh`` (and the implicit
``Sphere``, ``Cube`` and ``Plane``) in world space with its ``UsdPreviewSurface``, every ``UsdLux`` light and
every ``Camera`` to the recognition. Transforms come from the whole parent chain (``XformCache``).

UsdLux units: emitted radiance = intensity · 2^exposure · colour, divided by the light's world-space area
(in stage units) when ``normalize`` is on. A ``SphereLight`` with ``treatAsPoint`` or radius 0 is a point
light of intensity π r² L (= intensity/4 with ``normalize``). A ``DistantLight`` gives the irradiance
intensity · 2^exposure · colour when normalized or of angle 0, else π sin²(angle/2) times that.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.mesh import unit_sphere
from scene_ir.recognize import (
    ImportOptions,
    ImportReport,
    SourceCamera,
    SourceLight,
    SourceMaterial,
    SourceMesh,
    SourceScene,
    recognize,
)
from scene_ir.recognize.checks_input import check_matrix, check_meta, finite_array, indices_below, number, numbers
from scene_ir.sandbox import inside_folder, silenced_stderr

from .common import SPHERE_SEGMENTS, _pxr
from .shading import material_of, uniform_image

__all__ = ["check_dependencies", "from_usd", "import_usd", "read", "source_of"]

#: Prim types that are geometry the IR has no shape for.
_OTHER_GEOMETRY = ("Cylinder", "Cone", "Capsule", "Points", "BasisCurves", "NurbsCurves", "NurbsPatch", "TetMesh")
_OTHER_LIGHTS = ("RectLight", "DiskLight", "CylinderLight", "GeometryLight", "PortalLight")


class _Stage:
    """The stage with its axis/unit conversion and a transform cache."""

    def __init__(self, stage: Any, source: str, folder: Path) -> None:
        _, _, Usd, UsdGeom, *_ = _pxr()
        self.stage, self.source, self.folder = stage, source, folder
        self.cache = UsdGeom.XformCache(Usd.TimeCode.Default())
        up = UsdGeom.GetStageUpAxis(stage)
        self.k = number(UsdGeom.GetStageMetersPerUnit(stage), "stage", "metersPerUnit", lo=0.0, lo_open=True)
        if up not in ("Y", "Z"):
            raise SceneError("stage", f"upAxis {up!r} is not 'Y' or 'Z'")
        axes = np.eye(3) if up == "Y" else np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
        self.root = np.eye(4)
        self.root[:3, :3] = self.k * axes
        self.notes: list[tuple[str, str]] = []
        if up != "Y":
            self.notes.append(("stage", f"upAxis {up}: rotated to the IR's +y up (exact)"))
        if not stage.HasAuthoredMetadata("metersPerUnit"):
            self.notes.append(("stage", "metersPerUnit not authored: USD's fallback 0.01 (centimetres) applies"))

    def world(self, prim: Any, frame: bool = False) -> np.ndarray:
        """Prim-to-IR-world matrix (column vectors, metres, +y up); finite, and with no axis scaled to zero
        where ``frame`` (a camera's or a light's)."""
        m = self.root @ np.array(self.cache.GetLocalToWorldTransform(prim), dtype=np.float64).T
        where = f"prim <{prim.GetPath()}>"
        return check_matrix(m, where, "world transform") if frame else finite_array(m, where, "world transform")

    def layer_dir(self, prim: Any) -> Path:
        layer = prim.GetPrimStack()[0].layer if prim.GetPrimStack() else self.stage.GetRootLayer()
        return Path(layer.realPath).parent if layer.realPath else self.folder


def _name(prim: Any) -> str:
    """The IR name: scene-ir's own tag, else the prim's name, or its Xform parent's when the prim is that
    parent's only child (DCC tools write /World/floor/floorShape)."""
    tag = prim.GetCustomDataByKey("scene_ir:name")
    if tag:
        return str(tag)
    parent = prim.GetParent()
    if parent and parent.GetTypeName() == "Xform" and len(parent.GetChildren()) == 1 and parent.GetParent():
        return parent.GetName()
    return prim.GetName()


def _role(prim: Any) -> str | None:
    for p in (prim, prim.GetParent()):
        if not p:
            continue
        for key in ("scene_ir:role", "role"):
            v = p.GetCustomDataByKey(key)
            if isinstance(v, str):
                return v
        attr = p.GetAttribute("userProperties:role")
        if attr and isinstance(attr.Get(), str):
            return attr.Get()
    return None


def _primvar(prim: Any, name: str) -> tuple[np.ndarray, str] | None:
    _, _, _, UsdGeom, *_ = _pxr()
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasValue():
        return None
    values = _array(pv.ComputeFlattened(), f"prim <{prim.GetPath()}>", f"primvars:{name}", np.float64, 0)
    return values, str(pv.GetInterpolation())


def _array(value: Any, where: str, field: str, dtype: type, width: int | None = None) -> np.ndarray:
    """An attribute's array value: 1-D (``width`` None), (N, width), or (N, any) (``width`` 0, a 1-D array as
    (N, 1)); finite; SceneError naming the field."""
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError, OverflowError):
        arr = None
    if width == 0 and arr is not None and arr.ndim == 1:
        arr = arr[:, None]
    if value is None or arr is None or arr.ndim != (1 if width is None else 2) or (width and arr.shape[1] != width):
        shape = "numbers" if width is None else (f"{width}-vectors" if width else "vectors")
        raise SceneError(where, f"{field} is not an array of {shape}")
    return finite_array(arr, where, field)


def _per_corner(
    values: np.ndarray, interp: str, counts: np.ndarray, idx: np.ndarray, where: str, n_points: int, width: int
) -> np.ndarray:
    """A primitive variable (``width`` components or more) expanded to one value per face corner."""
    need = {"constant": 1, "uniform": len(counts), "vertex": n_points, "varying": n_points, "faceVarying": len(idx)}
    if values.shape[1] < width or (interp in need and len(values) != need[interp] and interp != "constant"):
        raise SceneError(
            where, f"a {interp} primvar of {values.shape} values, the mesh needs {need.get(interp)}x{width}"
        )
    if interp == "constant" and len(values) < 1:
        raise SceneError(where, "a constant primvar without a value")
    if interp == "constant":
        return np.repeat(values[:1], len(idx), axis=0)
    if interp == "uniform":
        return np.repeat(values, counts, axis=0)
    if interp in ("vertex", "varying"):
        return values[idx]
    if interp == "faceVarying":
        return values
    raise SceneError(where, f"primvar interpolation {interp!r} is not read")


def _topology(prim: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool, list[str]]:
    """(points, face vertex counts, face vertex indices, a local scale matrix applied before the prim's
    transform, left-handed?, notes) of a Mesh or an implicit Sphere/Cube/Plane."""
    _, _, _, UsdGeom, *_ = _pxr()
    t, where = prim.GetTypeName(), f"prim <{prim.GetPath()}>"
    eye = np.eye(4)
    if t == "Sphere":  # the exact sphere: the unit tessellation under a scale of its radius
        pos, tri = unit_sphere(*SPHERE_SEGMENTS)
        r = number(UsdGeom.Sphere(prim).GetRadiusAttr().Get(), where, "radius", lo=0.0, lo_open=True)
        return (
            pos.astype(np.float64),
            np.full(len(tri), 3),
            tri.reshape(-1).astype(np.int64),
            np.diag([r, r, r, 1.0]),
            False,
            [],
        )
    if t == "Cube":
        s = number(UsdGeom.Cube(prim).GetSizeAttr().Get(), where, "size", lo=0.0, lo_open=True) / 2
        pts = np.array([[x, y, z] for x in (-s, s) for y in (-s, s) for z in (-s, s)])
        faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
        return pts, np.full(6, 4), np.array(faces).reshape(-1), eye, False, []
    if t == "Plane":
        pl = UsdGeom.Plane(prim)
        w = number(pl.GetWidthAttr().Get(), where, "width", lo=0.0, lo_open=True) / 2
        h, ax = number(pl.GetLengthAttr().Get(), where, "length", lo=0.0, lo_open=True) / 2, pl.GetAxisAttr().Get()
        if ax not in ("X", "Y", "Z"):
            raise SceneError(where, f"axis {ax!r} is not X, Y or Z")
        quad = {
            "Z": [[-w, -h, 0], [w, -h, 0], [w, h, 0], [-w, h, 0]],
            "Y": [[-w, 0, h], [w, 0, h], [w, 0, -h], [-w, 0, -h]],
            "X": [[0, -w, -h], [0, w, -h], [0, w, h], [0, -w, h]],
        }[ax]
        return np.array(quad, dtype=np.float64), np.array([4]), np.arange(4), eye, False, []
    mesh = UsdGeom.Mesh(prim)
    pts = _array(mesh.GetPointsAttr().Get(), where, "points", np.float64, 3)
    counts = _array(mesh.GetFaceVertexCountsAttr().Get(), where, "faceVertexCounts", np.int64)
    idx = _array(mesh.GetFaceVertexIndicesAttr().Get(), where, "faceVertexIndices", np.int64)
    if counts.sum() != len(idx) or (counts < 0).any():
        raise SceneError(where, f"faceVertexCounts sum to {counts.sum()}, faceVertexIndices has {len(idx)}")
    indices_below(idx, len(pts), where, "faceVertexIndices")
    if mesh.GetHoleIndicesAttr().Get():
        raise SceneError(where, "has holeIndices (faces cut out), not read")
    notes = []
    if (mesh.GetSubdivisionSchemeAttr().Get() or "catmullClark") != "none" and prim.GetCustomDataByKey(
        "scene_ir:shape"
    ) is None:
        notes.append(
            "subdivisionScheme is not 'none': the control mesh is read (a planar quad is its own limit surface; a "
            "curved mesh's limit surface lies inside its control points)"
        )
    return pts, counts, idx, eye, mesh.GetOrientationAttr().Get() == "leftHanded", notes


def _fan(counts: np.ndarray) -> np.ndarray:
    """Triangles over face corners (corner k of the flattened faceVertexIndices), a fan per face."""
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    return np.array(
        [(s, s + j, s + j + 1) for s, n in zip(starts, counts, strict=True) for j in range(1, n - 1)], dtype=np.int64
    ).reshape(-1, 3)


def _mesh(st: _Stage, prim: Any) -> SourceMesh:
    where = f"prim <{prim.GetPath()}>"
    _, _, _, UsdGeom, *_ = _pxr()
    pts, counts, idx, scale, left, notes = _topology(prim)
    if len(counts) == 0 or (counts < 3).any():
        raise SceneError(where, "has no faces, or faces with fewer than 3 vertices")
    m = finite_array(st.world(prim) @ scale, where, "world transform")
    local = pts[idx]
    tri = _fan(counts)
    if left != (np.linalg.det(m[:3, :3]) < 0):
        tri = tri[:, [0, 2, 1]]
    material, sh = material_of(prim, st.folder, st.layer_dir(prim))
    colours = None
    if material is None:
        notes.append("no material bound: its displayColor is read as a Lambertian reflectance")
        material = SourceMaterial(name="(no material)", specular=0.0)
        sh.colour_primvar = "displayColor"
    if sh.colour_primvar:
        pv = _primvar(prim, sh.colour_primvar)
        colours = None if pv is None else _per_corner(*pv, counts, idx, where, len(pts), 3)[:, :3]
    uvs = None
    if material.base_texture is not None:
        pv = _primvar(prim, sh.st_name or "st")
        if pv is None:
            raise SceneError(where, f"its texture is read through primvar '{sh.st_name}', which it does not have")
        st_ = _per_corner(*pv, counts, idx, where, len(pts), 2)
        uvs = np.stack([st_[:, 0], 1.0 - st_[:, 1]], axis=1)  # USD st origin is the image's bottom-left
    two = bool(UsdGeom.Gprim(prim).GetDoubleSidedAttr().Get())
    material = replace(material, double_sided=two)
    tag = prim.GetCustomDataByKey("scene_ir:type") or prim.GetCustomDataByKey("scene_ir:shape")
    tag = "sphere" if prim.GetTypeName() == "Sphere" else tag
    return SourceMesh(
        where,
        _name(prim),
        local @ m[:3, :3].T + m[:3, 3],
        tri,
        material,
        uvs,
        colours,
        _role(prim),
        matrix=m,
        tagged=tag,
        local=local,
        notes=tuple(notes),
        exact=prim.GetCustomDataByKey("scene_ir:disk"),
    )


def _uniform_scale(lin: np.ndarray, where: str) -> float:
    s = float(np.cbrt(abs(np.linalg.det(lin))))
    if s <= 0 or np.abs(lin.T @ lin - s * s * np.eye(3)).max() > 1e-6 * s * s:
        raise SceneError(
            where, "is scaled non-uniformly or sheared (a light or camera needs rotation and uniform scale)"
        )
    return s


def _emission(lt: Any, prim: Any) -> tuple[float, tuple[float, float, float]]:
    """(intensity · 2^exposure, colour); the exact float64 value of a scene-ir file rides along in customData."""
    where = f"prim <{prim.GetPath()}>"
    exposure = number(lt.GetExposureAttr().Get() or 0.0, where, "inputs:exposure", lo=-1000.0, hi=1000.0)
    value = number(lt.GetIntensityAttr().Get(), where, "inputs:intensity", lo=0.0) * 2.0**exposure
    exact = prim.GetCustomDataByKey("scene_ir:radiance")
    if isinstance(exact, (int, float)) and math.isclose(float(exact), value, rel_tol=1e-6):
        value = float(exact)
    colour = lt.GetColorAttr().Get()
    return number(value, where, "intensity · 2^exposure"), (
        (1.0, 1.0, 1.0) if colour is None else numbers(list(colour), 3, where, "inputs:color")
    )


def _sphere_light(st: _Stage, prim: Any, base: dict[str, Any], value: float) -> SourceLight:
    _, _, _, _, UsdLux, *_ = _pxr()
    sl = UsdLux.SphereLight(prim)
    m = st.world(prim, frame=True)
    radius = number(sl.GetRadiusAttr().Get(), base["label"], "inputs:radius", lo=0.0)
    r_stage = radius * _uniform_scale(m[:3, :3] / st.k, base["label"])
    normalize = bool(sl.GetNormalizeAttr().Get())
    if sl.GetTreatAsPointAttr().Get() or r_stage == 0.0:
        j = value / 4.0 if normalize else math.pi * r_stage**2 * value
        notes = base.pop("notes", ()) + (
            (f"sphere light of radius {r_stage * st.k:g} read as a point (treatAsPoint)",) if r_stage else ()
        )
        if j == 0.0 and not normalize:
            return SourceLight(
                **base,
                kind="point",
                value=0.0,
                refusal="a zero-radius SphereLight without normalize emits nothing (UsdLux)",
            )
        return SourceLight(**base, kind="point", value=j * st.k**2, position=tuple(m[:3, 3]), notes=notes)
    notes = base.pop("notes", ())
    exact = prim.GetCustomDataByKey("scene_ir:radius")  # scene-ir's float64 radius (inputs:radius is float32)
    if st.k == 1.0 and isinstance(exact, (int, float)) and math.isclose(float(exact), r_stage, rel_tol=1e-6):
        r_stage = float(exact)
    L = value / (4 * math.pi * r_stage**2) if normalize else value
    exact = prim.GetCustomDataByKey("scene_ir:radiance")
    if isinstance(exact, (int, float)) and math.isclose(float(exact), L, rel_tol=1e-6):
        L = float(exact)
    if prim.GetCustomDataByKey("scene_ir:type") != "sphere_light":
        notes += (
            "a UsdLux SphereLight is not geometry; the IR's sphere light is also an opaque black sphere that "
            "absorbs the light reaching it (in the Snyder room about 6-12% on the walls)",
        )
    return SourceLight(**base, kind="sphere", value=L, position=tuple(m[:3, 3]), radius=r_stage * st.k, notes=notes)


def _light_refusal(prim: Any, lt: Any) -> str | None:
    """Why a UsdLux light cannot be modelled (shaping into a spot, light filters, non-physical multipliers)."""
    _, _, _, _, UsdLux, *_ = _pxr()
    if prim.HasAPI(UsdLux.ShapingAPI):
        cone = UsdLux.ShapingAPI(prim).GetShapingConeAngleAttr().Get()
        if cone is not None and number(cone, f"prim <{prim.GetPath()}>", "inputs:shaping:cone:angle") < 180.0:
            return f"a shaped (spot) light, cone angle {float(cone):g}° (scene-ir lights are isotropic)"
    if lt.GetFiltersRel().GetTargets():
        return "has light filters (not modelled)"
    for name in ("diffuse", "specular"):
        attr = prim.GetAttribute(f"inputs:{name}")
        if attr and attr.HasAuthoredValue() and number(attr.Get(), f"prim <{prim.GetPath()}>", f"inputs:{name}") != 1.0:
            return (
                f"inputs:{name} = {float(attr.Get()):g}: a light that lights some surfaces differently is not physical"
            )
    return None


def _light(st: _Stage, prim: Any) -> SourceLight:
    _, _, _, _, UsdLux, *_ = _pxr()
    where, t = f"prim <{prim.GetPath()}>", prim.GetTypeName()
    base = {"label": where, "name": _name(prim), "role": _role(prim)}
    if t in _OTHER_LIGHTS or t not in ("SphereLight", "DistantLight", "DomeLight"):
        return SourceLight(
            **base,
            kind="point",
            value=0.0,
            refusal=f"a {t} (scene-ir has sphere, point and directional lights and a uniform dome)",
        )
    lt = UsdLux.LightAPI(prim)
    value, colour = _emission(lt, prim)
    base["colour"] = colour
    base["exact"] = _json_value(prim)
    base["notes"] = ()
    if lt.GetEnableColorTemperatureAttr().Get():
        kelvin = number(lt.GetColorTemperatureAttr().Get(), where, "inputs:colorTemperature", lo=500.0, hi=1e5)
        base["colour_value"] = {"blackbody": kelvin}
        base["notes"] = (_colour_temperature_note(kelvin, UsdLux.BlackbodyTemperatureAsRgb(kelvin)),)
    refusal = _light_refusal(prim, lt)
    if refusal:
        return SourceLight(**base, kind="point", value=0.0, refusal=refusal)
    if t == "SphereLight":
        return _sphere_light(st, prim, base, value)
    if t == "DomeLight":
        tex = UsdLux.DomeLight(prim).GetTextureFileAttr().Get()
        if tex and getattr(tex, "path", str(tex)):
            try:
                rgb = uniform_image(tex, st.folder, st.layer_dir(prim), where)
            except SceneError as exc:
                return SourceLight(**base, kind="environment", value=0.0, refusal=exc.what)
            base["colour"] = tuple(c * x for c, x in zip(colour, rgb, strict=True))
        return SourceLight(**base, kind="environment", value=value)
    angle = number(UsdLux.DistantLight(prim).GetAngleAttr().Get() or 0.0, where, "inputs:angle")
    half = math.radians(min(max(angle, 0.0), 360.0)) / 2
    size = 1.0 if angle == 0.0 or lt.GetNormalizeAttr().Get() else math.pi * math.sin(min(half, math.pi / 2)) ** 2
    m = st.world(prim, frame=True)
    d = m[:3, :3] @ np.array([0.0, 0.0, -1.0])
    if angle > 0:
        base["notes"] += (f"angular diameter {angle:g}° read as collimated (its penumbra dropped)",)
    return SourceLight(**base, kind="directional", value=value * size, direction=tuple(d / np.linalg.norm(d)))


def _json_value(prim: Any) -> Any:
    """The exact IR value scene-ir kept in a light's customData ``scene_ir:value`` (a JSON string), or None."""
    text = prim.GetCustomDataByKey("scene_ir:value")
    try:
        return json.loads(text) if isinstance(text, str) else None
    except ValueError:
        return None


def _colour_temperature_note(kelvin: float, usd_rgb: Any) -> str:
    """What a colour temperature becomes, against UsdLux's own definition of it."""
    from scene_ir.colour import Blackbody
    from scene_ir.colour_io import rec709

    ours = rec709(Blackbody(blackbody=kelvin))
    return (
        f"colour temperature {kelvin:g} K read as Planck's blackbody of the light's luminance (UsdLux defines its "
        "colour as BlackbodyTemperatureAsRgb: linear Rec. 709 of luminance 1, no adaptation to the D65 white, "
        f"multiplying inputs:color): UsdLux's rgb ({usd_rgb[0]:.4g}, {usd_rgb[1]:.4g}, {usd_rgb[2]:.4g}), "
        f"Planck's ({ours[0]:.4g}, {ours[1]:.4g}, {ours[2]:.4g})"
    )


#: A field of view, degrees: open interval (0, 180).
_FOV = {"lo": 0.0, "hi": 180.0, "lo_open": True, "hi_open": True}


def _camera(st: _Stage, prim: Any) -> SourceCamera:
    _, _, _, UsdGeom, *_ = _pxr()
    where = f"prim <{prim.GetPath()}>"
    cam = UsdGeom.Camera(prim)
    m = st.world(prim, frame=True)
    m[:3, :3] /= np.linalg.norm(m[:3, :3], axis=0)
    if cam.GetProjectionAttr().Get() != "perspective":
        return SourceCamera(where, m, refusal="an orthographic camera (scene-ir has perspective cameras)")
    off_v = number(cam.GetVerticalApertureOffsetAttr().Get() or 0.0, where, "verticalApertureOffset")
    if off_v:
        return SourceCamera(
            where, m, refusal=f"a vertical aperture offset ({off_v:g}); scene-ir windows shift only horizontally"
        )
    f = number(cam.GetFocalLengthAttr().Get(), where, "focalLength", lo=0.0, lo_open=True)
    ha = number(cam.GetHorizontalApertureAttr().Get(), where, "horizontalAperture", lo=0.0, lo_open=True)
    va = number(cam.GetVerticalApertureAttr().Get(), where, "verticalAperture", lo=0.0, lo_open=True)
    off_h = number(cam.GetHorizontalApertureOffsetAttr().Get() or 0.0, where, "horizontalApertureOffset")
    clip = cam.GetClippingRangeAttr().Get()
    if clip is not None:
        near, far = numbers(list(clip), 2, where, "clippingRange")
        if not 0.0 <= near < far:
            raise SceneError(where, f"clippingRange ({near:g}, {far:g}) is not 0 <= near < far")
    eye = prim.GetCustomDataByKey("scene_ir:eye")
    return SourceCamera(
        where,
        m,
        yfov_deg=number(math.degrees(2 * math.atan(va / (2 * f))), where, "vertical fov (degrees)", **_FOV),
        xfov_deg=number(math.degrees(2 * math.atan(ha / (2 * f))), where, "horizontal fov (degrees)", **_FOV),
        aspect=ha / va,
        near=None if clip is None else float(clip[0]) * st.k,
        far=None if clip is None else float(clip[1]) * st.k,
        # horizontalApertureOffset is in aperture units: the window shift as a fraction of the width
        shift_x=off_h / ha,
        eye=eye if eye in ("left", "right") else None,
    )


def _classify_prim(st: _Stage, prim: Any, out: dict[str, list]) -> None:
    _, _, _, UsdGeom, UsdLux, *_ = _pxr()
    where, t = f"prim <{prim.GetPath()}>", prim.GetTypeName()
    if prim.IsA(UsdGeom.Imageable):
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility() == UsdGeom.Tokens.invisible and t not in ("Xform", "Scope"):
            out["ignored"].append((where, "invisible"))
            return
        if img.ComputePurpose() in (UsdGeom.Tokens.guide, UsdGeom.Tokens.proxy):
            out["ignored"].append((where, f"purpose {img.ComputePurpose()} (not rendered)"))
            return
    try:
        if t in ("Mesh", "Sphere", "Cube", "Plane"):
            if prim.HasAPI(UsdLux.MeshLightAPI):
                raise SceneError(
                    where, "is a mesh light (MeshLightAPI); scene-ir lights are spheres, points, directions"
                )
            out["meshes"].append(_mesh(st, prim))
        elif prim.HasAPI(UsdLux.LightAPI) or t in _OTHER_LIGHTS:
            out["lights"].append(_light(st, prim))
        elif t == "Camera":
            out["cameras"].append(_camera(st, prim))
        elif t in _OTHER_GEOMETRY or t == "PointInstancer":
            out["refused"].append((where, f"a {t} (scene-ir models rectangles and spheres)"))
        elif t == "GeomSubset" and prim.HasAPI(__import__("pxr").UsdShade.MaterialBindingAPI):
            out["refused"].append((where, "a per-face material subset (one material per mesh is read)"))
    except SceneError as exc:
        out["refused"].append((exc.where, exc.what))


def source_of(stage: Any, source: str = "usd", folder: Path | None = None) -> SourceScene:
    """What the stage holds, in IR world space, for :func:`scene_ir.recognize.recognize`."""
    st = _Stage(stage, source, folder or Path("."))
    text = stage.GetRootLayer().customLayerData.get("scene_ir:meta", "{}")
    try:
        meta = check_meta(json.loads(text), "customLayerData scene_ir:meta")
    except (TypeError, ValueError):
        raise SceneError("customLayerData scene_ir:meta", "is not a JSON string") from None
    out: dict[str, list] = {"meshes": [], "lights": [], "cameras": [], "refused": [], "ignored": []}
    _, _, Usd, *_ = _pxr()
    for prim in stage.Traverse(Usd.TraverseInstanceProxies()):  # instanced geometry too
        _classify_prim(st, prim, out)
    return SourceScene(
        source,
        tuple(out["meshes"]),
        tuple(out["lights"]),
        tuple(out["cameras"]),
        meta=meta,
        refused=tuple(out["refused"]),
        notes=(),
        info=tuple(st.notes),
        ignored=tuple(out["ignored"]),
    )


def from_usd(stage: Any, source: str = "usd", **kw: Any) -> Scene:
    """Rebuild the IR from a stage: :func:`import_usd` without the report."""
    return import_usd(stage, source, **kw)[0]


def import_usd(
    stage: Any, source: str = "usd", options: ImportOptions | None = None, folder: Path | None = None
) -> tuple[Scene, ImportReport]:
    """The IR scene and the import report; one-line :class:`SceneError` for what cannot be read."""
    try:
        src = source_of(stage, source, folder)
    except SceneError as exc:
        raise SceneError(source, str(exc)) from None
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, ArithmeticError) as exc:
        raise SceneError(source, f"unexpected USD content ({type(exc).__name__}: {exc})") from None
    return recognize(src, options)


#: Longest chain of layers (sublayers, references, payloads) followed when checking a file's dependencies.
MAX_LAYERS = 256


def check_dependencies(path: Path) -> None:
    """Refuse a USD file whose sublayers, references or payloads (followed through every layer) leave its folder.

    Only the layers themselves are opened (nothing is composed), with USD's diagnostics kept off the terminal.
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


def read(path: str | Path, options: ImportOptions | None = None, report: bool = False):
    """Read a ``.usda``/``.usdc``/``.usdz`` file into the IR (with the import report when ``report``)."""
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
    scene, rep = import_usd(stage, str(p), options, p.parent)
    return (scene, rep) if report else scene
