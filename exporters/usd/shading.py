"""USD materials: a bound ``UsdPreviewSurface`` network → :class:`scene_ir.recognize.SourceMaterial` (import), and
the export's looks (:func:`preview_surface`).

UsdPreviewSurface's own defaults apply to unauthored inputs (diffuseColor 0.18, roughness 0.5, metallic 0,
ior 1.5, useSpecularWorkflow 0, specularColor 0, opacity 1). ``diffuseColor`` may be a value, a
``UsdPrimvarReader_float3`` (the mesh's colour primvar) or a ``UsdUVTexture`` (its image is read from beside
the file, decoded as ``sourceColorSpace`` says, with its ``scale`` and ``bias``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.recognize import SourceMaterial, Texture
from scene_ir.sandbox import inside_folder

from .common import _pxr

__all__ = ["Shading", "material_of", "preview_surface", "uniform_image"]

_DEFAULTS = {
    "diffuseColor": (0.18, 0.18, 0.18),
    "emissiveColor": (0.0, 0.0, 0.0),
    "useSpecularWorkflow": 0,
    "specularColor": (0.0, 0.0, 0.0),
    "metallic": 0.0,
    "roughness": 0.5,
    "clearcoat": 0.0,
    "opacity": 1.0,
    "ior": 1.5,
}


class Shading:
    """What a mesh's material needs from the mesh: the texture's primvar name and a colour primvar's name."""

    def __init__(self) -> None:
        self.st_name: str | None = None
        self.colour_primvar: str | None = None
        self.texture: Texture | None = None


def _value(shader: Any, name: str) -> Any:
    inp = shader.GetInput(name)
    if inp and inp.HasConnectedSource():
        return None
    if inp and inp.Get() is not None:
        return inp.Get()
    return _DEFAULTS.get(name)


def _source(shader: Any, name: str) -> tuple[Any, str] | None:
    _, _, _, _, _, UsdShade, _ = _pxr()
    inp = shader.GetInput(name)
    if not inp or not inp.HasConnectedSource():
        return None
    src, out, _ = inp.GetConnectedSource()
    return UsdShade.Shader(src.GetPrim()), str(out)


def _image(asset: Any, folder: Path, where: str, layer_dir: Path) -> tuple[str, np.ndarray]:
    import imageio.v3 as iio

    path = asset.path if hasattr(asset, "path") else str(asset)
    if not path:
        raise SceneError(where, "inputs:file is empty")
    target = inside_folder(path, layer_dir, where, root=folder, decode=False)
    try:
        codes = np.asarray(iio.imread(target.read_bytes()))
    except OSError as exc:
        raise SceneError(where, f"{path}: {exc.strerror or exc}") from None
    except Exception as exc:  # imageio raises many types for undecodable data
        raise SceneError(where, f"{path} cannot be decoded ({type(exc).__name__})") from None
    return Path(path).name, codes[..., None] if codes.ndim == 2 else codes


def uniform_image(asset: Any, folder: Path, layer_dir: Path, where: str) -> tuple[float, float, float]:
    """The one linear colour of an image whose texels are all equal (a DCC tool's constant world colour as a
    1×1 EXR or PNG), or :class:`SceneError`."""
    path = asset.path if hasattr(asset, "path") else str(asset)
    target = inside_folder(path, layer_dir, where, root=folder, decode=False)
    if target.suffix.lower() == ".exr":
        from scene_ir.images import read_exr_channels

        ch = read_exr_channels(target)
        if "RGBA" in ch or "RGB" in ch:
            texels = (ch.get("RGBA") if "RGBA" in ch else ch["RGB"])[..., :3]
        elif all(k in ch for k in "RGB"):
            texels = np.stack([ch[k] for k in "RGB"], axis=-1)
        else:
            texels = next(iter(ch.values()))[..., None]
    else:
        from scene_ir.images import srgb_decode

        _, codes = _image(asset, folder, where, layer_dir)
        texels = srgb_decode(codes[..., :3] / float(np.iinfo(codes.dtype).max))
    flat = texels.reshape(-1, texels.shape[-1]).astype(np.float64)
    if np.any(flat != flat[0]):
        raise SceneError(where, f"texture {path} is not uniform (scene-ir's environment is uniform)")
    rgb = flat[0] if len(flat[0]) >= 3 else np.repeat(flat[0][:1], 3)
    return tuple(float(x) for x in rgb[:3])


def _texture(tex: Any, sh: Shading, folder: Path, layer_dir: Path) -> Texture:
    where = f"shader <{tex.GetPath()}>"
    name, codes = _image(tex.GetInput("file").Get(), folder, where, layer_dir)
    space = str(_value(tex, "sourceColorSpace") or "auto")
    if space == "auto":
        space = "sRGB" if codes.dtype == np.uint8 and codes.shape[-1] in (3, 4) else "raw"
    st = _source(tex, "st")
    if st is not None:
        varname = st[0].GetInput("varname").Get()
        sh.st_name = str(varname) if varname is not None else "st"
    else:
        sh.st_name = "st"
    scale = _value(tex, "scale") or (1.0, 1.0, 1.0, 1.0)
    bias = _value(tex, "bias") or (0.0, 0.0, 0.0, 0.0)

    def wrap(name: str) -> str:
        w = str(_value(tex, name) or "useMetadata")
        return {"clamp": "clamp", "mirror": "mirror", "black": "clamp"}.get(w, "repeat")

    return Texture(
        name,
        codes,
        int(np.iinfo(codes.dtype).max),
        "srgb" if space == "sRGB" else "linear",
        True,
        (wrap("wrapS"), wrap("wrapT")),
        tuple(float(x) for x in scale[:3]),
        tuple(float(x) for x in bias[:3]),
    )


def _diffuse(shader: Any, sh: Shading, folder: Path, layer_dir: Path) -> tuple[float, float, float]:
    src = _source(shader, "diffuseColor")
    if src is None:
        return tuple(float(x) for x in _value(shader, "diffuseColor"))
    node, output = src
    kind = node.GetIdAttr().Get()
    if kind == "UsdUVTexture" and output == "rgb":
        sh.texture = _texture(node, sh, folder, layer_dir)
        return (1.0, 1.0, 1.0)
    if kind and str(kind).startswith("UsdPrimvarReader"):
        sh.colour_primvar = str(node.GetInput("varname").Get() or "displayColor")
        return (1.0, 1.0, 1.0)
    raise SceneError(f"shader <{shader.GetPath()}>", f"diffuseColor comes from {kind} output {output!r}, not read")


def _blender_specular(surface: Any) -> float:
    """Blender writes a non-standard ``inputs:specular`` (its Specular IOR Level: 0 none, 0.5 the ior's own F0);
    0 is read as no specular layer, anything else leaves UsdPreviewSurface's own specular as it is."""
    inp = surface.GetInput("specular")
    return 0.0 if inp and inp.Get() is not None and float(inp.Get()) == 0.0 else 1.0


def material_of(prim: Any, folder: Path, layer_dir: Path) -> tuple[SourceMaterial | None, Shading]:
    """The material bound to ``prim`` (None when nothing is bound), and what it needs from the mesh."""
    _, _, _, _, _, UsdShade, _ = _pxr()
    sh = Shading()
    mat = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
    if not mat:
        return None, sh
    surface = mat.ComputeSurfaceSource()[0]
    if not surface or surface.GetIdAttr().Get() != "UsdPreviewSurface":
        raise SceneError(f"material <{mat.GetPath()}>", "has no UsdPreviewSurface surface (the one shader read)")
    base = _diffuse(surface, sh, folder, layer_dir)
    unsupported = [
        f"{n} (connected)" for n in ("normal", "displacement", "roughness", "metallic") if _source(surface, n)
    ]
    if float(_value(surface, "clearcoat") or 0.0) > 0.0:
        unsupported.append("clearcoat")
    spec = None
    if int(_value(surface, "useSpecularWorkflow") or 0) == 1:
        spec = tuple(float(x) for x in _value(surface, "specularColor"))
    ext = prim.GetCustomDataByKey("scene_ir:ext_ior")
    exact = [("ext_ior", float(ext))] if ext is not None else []
    exact += [("plastic", 1.0)] if prim.GetCustomDataByKey("scene_ir:material") == "plastic" else []
    radiance = prim.GetCustomDataByKey("scene_ir:radiance")
    exact += [("radiance", float(radiance))] if isinstance(radiance, (int, float)) else []
    emissive = _value(surface, "emissiveColor") or (0.0, 0.0, 0.0)
    out = SourceMaterial(
        name=mat.GetPrim().GetName(),
        base_color=base,
        base_texture=sh.texture,
        metallic=float(_value(surface, "metallic") or 0.0),
        roughness=float(_value(surface, "roughness")),
        ior=float(_value(surface, "ior")),
        specular=_blender_specular(surface),
        specular_color=spec,
        emission=tuple(float(x) for x in emissive),
        opacity=float(_value(surface, "opacity")),
        unsupported=tuple(unsupported),
        exact=tuple(exact),
        exact_value=_json_data(prim, "scene_ir:value"),
        exact_checks=_json_data(prim, "scene_ir:checks"),
    )
    return out, sh


def _json_data(prim: Any, key: str) -> Any:
    """A JSON string scene-ir kept in the prim's customData, decoded; None when absent or not JSON."""
    import json

    text = prim.GetCustomDataByKey(key)
    try:
        return json.loads(text) if isinstance(text, str) else None
    except ValueError:
        return None


def _triple(c: float | tuple[float, float, float]) -> tuple[float, float, float]:
    """A colour input's three channels: a grey number in each, or the RGB as given."""
    return (c, c, c) if isinstance(c, (int, float)) else tuple(c)


def preview_surface(
    stage: Any,
    path: str,
    reader_varname: str | None,
    *,
    diffuse: float | tuple[float, float, float] | None,
    roughness: float,
    ior: float | None = None,
    emissive: float | tuple[float, float, float] | None = None,
) -> Any:
    """A ``UsdShade.Material`` at ``path`` whose UsdPreviewSurface has ``diffuse`` (or reads the colour primvar
    ``reader_varname``), ``roughness``, metallic 0 and ``ior`` (None: matte, ior 1 and no specular colour), and
    ``emissive`` radiance where given (float32 inputs; ``diffuse`` and ``emissive`` a grey number or linear RGB). Used by the USD export (:mod:`.write`)."""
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
        diff.Set(Gf.Vec3f(*_triple(diffuse)))
    sh.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(roughness)
    sh.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
    sh.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(0)
    # Matte: ior 1 gives F0 = ((ior - 1) / (ior + 1))^2 = 0, the spec's way of saying "no specular";
    # specularColor 0 says the same to readers that use the specular workflow anyway.
    sh.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(1.0 if ior is None else ior)
    if ior is None:
        sh.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0.0, 0.0, 0.0))
    if emissive is not None:
        sh.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*_triple(emissive)))
    mat.CreateSurfaceOutput().ConnectToSource(sh.ConnectableAPI(), "surface")
    return mat
