"""glTF 2.0 import: a thin reader of the format; :mod:`scene_ir.recognize` turns what it finds into the IR.

The reader walks the node hierarchy (matrices or TRS, to any depth), reads every triangle primitive's
positions, indices, TEXCOORD and COLOR_0 through their accessors (any component type, stride,
normalisation), decodes base-colour images (PNG, JPEG; sRGB as the format says) with their samplers and
``KHR_texture_transform``, maps materials (metallic-roughness, ``KHR_materials_ior``, ``_specular``,
``_emissive_strength``, ``_unlit``), ``KHR_lights_punctual`` lights and perspective cameras, all into
world space. It does not decide what anything *is*.

trimesh (a design-card dependency) reads glTF scenes too, but it drops what this importer must see:
samplers' filters, ``KHR_lights_punctual``, the material extensions and cameras, and it flips texture v
(see RENDERER_NOTES). So the document is read with pygltflib's container decoder (``container.decode``)
and this small accessor walk.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.ir import Scene
from scene_ir.recognize import (
    ImportOptions,
    ImportReport,
    SourceCamera,
    SourceLight,
    SourceMaterial,
    SourceMesh,
    SourceScene,
    Texture,
    recognize,
)
from scene_ir.recognize.checks_input import check_matrix, finite_array, indices_below
from scene_ir.sandbox import inside_folder

from .check import COMPONENTS as _COMP
from .check import NUM as _NUM
from .check import WRAP as _WRAP
from .check import as_list, check_document
from .container import decode

__all__ = ["from_gltf", "read", "source_of"]

#: Material extensions that change the look and that the IR has no model for.
_UNSUPPORTED = (
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_pbrSpecularGlossiness",
)


def _data_uri(uri: str, where: str) -> bytes:
    try:
        return base64.b64decode(uri.split(",", 1)[1], validate=True)
    except (IndexError, ValueError):
        raise SceneError(where, "uri is not a base64 data URI") from None


class _Doc:
    """The document with its buffers resolved (buffer 0 from the GLB, others by URI beside the file)."""

    def __init__(self, doc: dict[str, Any], binary: bytes, base_dir: Path, source: str) -> None:
        self.doc, self.source, self.base_dir = doc, source, base_dir
        self.buffers = [self._buffer(i, b, binary) for i, b in enumerate(as_list(doc, "buffers"))]
        self.images: dict[int, np.ndarray] = {}
        check_document(doc, self.buffers)

    def _buffer(self, i: int, b: dict[str, Any], binary: bytes) -> bytes:
        uri = b.get("uri")
        if not uri:
            return binary
        if not isinstance(uri, str):
            raise SceneError(f"buffers[{i}]", f"uri {uri!r} is not a string")
        if uri.startswith("data:"):
            return _data_uri(uri, f"buffers[{i}]")
        try:
            return inside_folder(uri, self.base_dir, f"{self.source}: buffers[{i}].uri").read_bytes()
        except OSError as exc:
            raise SceneError(f"buffers[{i}]", f"uri {uri!r}: {exc.strerror or exc}") from None

    def view_bytes(self, index: int) -> bytes:
        v = self.doc["bufferViews"][index]
        start = v.get("byteOffset", 0)
        return self.buffers[v.get("buffer", 0)][start : start + v["byteLength"]]

    def accessor(self, index: int) -> np.ndarray:
        """The accessor's values, (count, components); checked by :func:`_check_accessor` beforehand."""
        acc = self.doc["accessors"][index]
        if "sparse" in acc:
            raise SceneError(f"accessors[{index}]", "sparse accessors are not read")
        dt, n, count = np.dtype(_COMP[acc["componentType"]]), _NUM[acc["type"]], acc["count"]
        if "bufferView" not in acc:
            return np.zeros((count, n))
        view = self.doc["bufferViews"][acc["bufferView"]]
        buf = self.buffers[view.get("buffer", 0)]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        stride = view.get("byteStride") or dt.itemsize * n
        arr = np.ndarray((count, n), dtype=dt, buffer=buf, offset=start, strides=(stride, dt.itemsize)).copy()
        if acc.get("normalized") and dt.kind in "iu":
            arr = np.maximum(arr / float(np.iinfo(dt).max), -1.0)
        return finite_array(arr, f"accessors[{index}]", "its data") if dt.kind == "f" else arr

    def image(self, index: int) -> np.ndarray:
        if index not in self.images:
            import imageio.v3 as iio

            img = self.doc["images"][index]
            uri = img.get("uri")
            if "bufferView" in img:
                data = self.view_bytes(img["bufferView"])
            elif not isinstance(uri, str) or not uri:
                raise SceneError(f"images[{index}]", "has neither a bufferView nor a uri")
            elif uri.startswith("data:"):
                data = _data_uri(uri, f"images[{index}]")
            else:
                try:
                    data = inside_folder(uri, self.base_dir, f"{self.source}: images[{index}].uri").read_bytes()
                except OSError as exc:
                    raise SceneError(f"images[{index}]", f"uri {uri!r}: {exc.strerror or exc}") from None
            try:
                codes = np.asarray(iio.imread(data))
            except Exception as exc:  # imageio raises many types for undecodable data
                raise SceneError(f"images[{index}]", f"cannot be decoded ({type(exc).__name__})") from None
            self.images[index] = codes[..., None] if codes.ndim == 2 else codes
        return self.images[index]


def _node_matrix(node: dict[str, Any]) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T
    m = np.eye(4)
    x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, :3] = m[:3, :3] * np.asarray(node.get("scale", [1.0, 1.0, 1.0]))[None, :]
    m[:3, 3] = node.get("translation", [0.0, 0.0, 0.0])
    return m


def _walk(doc: dict[str, Any]):
    """(index, node, world matrix, parent index) for every node of the default scene, depth first."""
    scenes = doc.get("scenes") or [{"nodes": []}]
    stack = [(ni, np.eye(4), None) for ni in reversed(scenes[doc.get("scene", 0)].get("nodes", []))]
    seen: set[int] = set()
    while stack:
        ni, parent, up = stack.pop()
        if ni in seen:
            raise SceneError(f"nodes[{ni}]", "node graph has a cycle or a shared node")
        seen.add(ni)
        node = doc["nodes"][ni]
        m = finite_array(parent @ _node_matrix(node), f"nodes[{ni}]", "world transform")
        yield ni, node, m, up
        for child in reversed(node.get("children", [])):
            stack.append((child, m, ni))


def _texture(d: _Doc, ref: dict[str, Any]) -> tuple[Texture, int, np.ndarray | None]:
    """The base-colour texture of a material: (texture, texCoord set, KHR_texture_transform 3×3 or None)."""
    tex = d.doc["textures"][ref["index"]]
    src = tex.get("source")
    if src is None:
        raise SceneError(f"textures[{ref['index']}]", "has no image source that glTF 2.0 core can read")
    sampler = d.doc["samplers"][tex["sampler"]] if "sampler" in tex else {}
    codes = d.image(src)
    name = d.doc["images"][src].get("name") or f"image{src}"
    wrap = (_WRAP[sampler.get("wrapS", 10497)], _WRAP[sampler.get("wrapT", 10497)])
    texture = Texture(name, codes, int(np.iinfo(codes.dtype).max), "srgb", sampler.get("magFilter") == 9728, wrap)
    tt = ref.get("extensions", {}).get("KHR_texture_transform")
    xf = None
    if tt:
        (ox, oy), r, (sx, sy) = tt.get("offset", [0, 0]), tt.get("rotation", 0.0), tt.get("scale", [1, 1])
        c, s = math.cos(r), math.sin(r)
        xf = np.array([[1, 0, ox], [0, 1, oy], [0, 0, 1]]) @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
        xf = xf @ np.diag([sx, sy, 1.0])
    return texture, int((tt or {}).get("texCoord", ref.get("texCoord", 0))), xf


def _material(d: _Doc, index: int | None) -> tuple[SourceMaterial, int, np.ndarray | None]:
    mat = d.doc["materials"][index] if index is not None else {}
    name = mat.get("name") or (f"material{index}" if index is not None else "default material")
    pbr = mat.get("pbrMetallicRoughness", {})
    ext = mat.get("extensions", {})
    base = pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])
    texture, uv_set, xf = _texture(d, pbr["baseColorTexture"]) if "baseColorTexture" in pbr else (None, 0, None)
    unsupported = [k for k in _UNSUPPORTED if k in ext]
    unsupported += [f"{k} (a texture)" for k in ("normalTexture", "emissiveTexture") if k in mat]
    if "metallicRoughnessTexture" in pbr:
        unsupported.append("metallicRoughnessTexture (a texture)")
    alpha = texture is not None and texture.codes.shape[-1] in (2, 4)
    if mat.get("alphaMode", "OPAQUE") != "OPAQUE" and alpha and (texture.codes[..., -1] < texture.max_code).any():
        unsupported.append(f"texture alpha under alphaMode {mat['alphaMode']} (cut-outs or transparency)")
    spec = ext.get("KHR_materials_specular", {})
    colour = spec.get("specularColorFactor", [1.0, 1.0, 1.0])
    strength = ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    scene_ir = mat.get("extras", {}).get("scene_ir", {})
    scene_ir = scene_ir if isinstance(scene_ir, dict) else {}
    exact = [("ext_ior", float(scene_ir["ext_ior"]))] if "ext_ior" in scene_ir else []
    exact += [("plastic", 1.0)] if scene_ir.get("material") == "plastic" else []
    out = SourceMaterial(
        name=name,
        base_color=tuple(float(x) for x in base[:3]),
        base_texture=texture,
        metallic=float(pbr.get("metallicFactor", 1.0)),
        roughness=float(pbr.get("roughnessFactor", 1.0)),
        ior=float(ext.get("KHR_materials_ior", {}).get("ior", 1.5)),
        specular=float(spec.get("specularFactor", 1.0)) * float(max(colour)),
        emission=tuple(float(x) * strength for x in mat.get("emissiveFactor", [0.0, 0.0, 0.0])),
        double_sided=bool(mat.get("doubleSided", False)),
        unlit="KHR_materials_unlit" in ext,
        opacity=float(base[3]) if mat.get("alphaMode") == "BLEND" else 1.0,
        unsupported=tuple(unsupported),
        exact=tuple(exact),
        exact_value=scene_ir.get("value"),
        exact_checks=scene_ir.get("checks"),
    )
    return out, uv_set, xf


def _triangles(d: _Doc, prim: dict[str, Any], count: int, where: str) -> np.ndarray:
    idx = d.accessor(prim["indices"]).reshape(-1).astype(np.int64) if "indices" in prim else np.arange(count)
    indices_below(idx, count, f"accessors[{prim.get('indices')}]" if "indices" in prim else where, "indices")
    mode = prim.get("mode", 4)
    if mode in (4, 5, 6) and (len(idx) < 3 or (mode == 4 and len(idx) % 3)):
        raise SceneError(where, f"{len(idx)} vertex indices do not make triangles (mode {mode})")
    if mode == 4:
        return idx.reshape(-1, 3)
    if mode == 5:  # strip: every other triangle flips
        tri = np.stack([idx[:-2], idx[1:-1], idx[2:]], axis=1)
        tri[1::2] = tri[1::2, [1, 0, 2]]
        return tri
    if mode == 6:  # fan
        return np.stack([np.full(len(idx) - 2, idx[0]), idx[1:-1], idx[2:]], axis=1)
    raise SceneError(where, f"primitive mode {mode} (points or lines) has no surface")


def _names(doc: dict[str, Any], ni: int, node: dict[str, Any], parent: int | None) -> tuple[str, dict[str, Any]]:
    """A node's IR name and its extras. scene-ir's own rectangles are a frame node with a '<name>.quads' child."""
    name = node.get("name") or (doc["meshes"][node["mesh"]].get("name") if "mesh" in node else None)
    name = name or f"node{ni}"
    extras = node.get("extras") if isinstance(node.get("extras"), dict) else {}
    if parent is not None:
        up = doc["nodes"][parent]
        if up.get("name") and name == f"{up['name']}.quads":
            return up["name"], up.get("extras") or {}
    return name, extras


def _role(extras: dict[str, Any]) -> str | None:
    role = extras.get("scene_ir", {}).get("role") if isinstance(extras.get("scene_ir"), dict) else None
    return role or (extras.get("role") if isinstance(extras.get("role"), str) else None)


def _meshes(d: _Doc, ni: int, node: dict[str, Any], m: np.ndarray, parent: int | None) -> list[SourceMesh]:
    name, extras = _names(d.doc, ni, node, parent)
    mesh = d.doc["meshes"][node["mesh"]]
    prims = mesh["primitives"]
    if "skin" in node:
        raise SceneError(f"node '{name}'", "is a skinned mesh (scene-ir reads rigid geometry)")
    weights = node.get("weights", mesh.get("weights", []))
    if any(w != 0 for w in weights) and any("targets" in p for p in prims):
        raise SceneError(
            f"node '{name}'", f"has morph targets with weights {weights} (scene-ir reads the base mesh only)"
        )
    flip = np.linalg.det(m[:3, :3]) < 0
    out = []
    for k, prim in enumerate(prims):
        label = f"node '{name}'" + (f" primitive {k}" if len(prims) > 1 else "")
        attrs = prim["attributes"]
        local = d.accessor(attrs["POSITION"]).astype(np.float64)
        pos = finite_array(local @ m[:3, :3].T + m[:3, 3], label, "world positions")
        tri = _triangles(d, prim, len(pos), label)
        tri = tri[:, [0, 2, 1]] if flip else tri
        material, uv_set, xf = _material(d, prim.get("material"))
        uvs = d.accessor(attrs[f"TEXCOORD_{uv_set}"]).astype(np.float64) if f"TEXCOORD_{uv_set}" in attrs else None
        if uvs is not None and xf is not None:
            uvs = (np.c_[uvs, np.ones(len(uvs))] @ xf.T)[:, :2]
        colors = d.accessor(attrs["COLOR_0"]).astype(np.float64)[:, :3] if "COLOR_0" in attrs else None
        mat = d.doc["materials"][prim["material"]] if "material" in prim else {}
        notes = (
            ("occlusionTexture dropped (it darkens only a rasterizer's ambient light)",)
            if "occlusionTexture" in mat
            else ()
        )
        out.append(
            SourceMesh(
                label,
                name if len(prims) == 1 else f"{name}.{k}",
                pos,
                tri,
                material,
                uvs,
                colors,
                _role(extras),
                matrix=m,
                tagged=extras.get("scene_ir", {}).get("type") if isinstance(extras.get("scene_ir"), dict) else None,
                local=local,
                notes=notes,
                exact=extras.get("scene_ir", {}).get("disk") if isinstance(extras.get("scene_ir"), dict) else None,
            )
        )
    return out


def _light(d: _Doc, ni: int, node: dict[str, Any], m: np.ndarray) -> SourceLight:
    lt = d.doc["extensions"]["KHR_lights_punctual"]["lights"][node["extensions"]["KHR_lights_punctual"]["light"]]
    name = lt.get("name") or node.get("name") or f"light{ni}"
    node_label = f"node '{node.get('name') or ni}'"
    label = node_label if lt.get("name") in (None, node.get("name")) else f"{node_label} light '{lt['name']}'"
    kind, notes, refusal = lt.get("type"), [], None
    if kind == "spot":
        refusal = "a spot light (scene-ir has point, directional and sphere lights)"
    elif kind not in ("point", "directional"):
        refusal = f"light type {kind!r} is not glTF 2.0's"
    if "range" in lt:
        notes.append(f"range {lt['range']:g} ignored (a physical light has no cut-off)")
    fwd = -check_matrix(m, node_label, "world transform")[:3, 2] / np.linalg.norm(m[:3, 2])
    extras = node.get("extras") if isinstance(node.get("extras"), dict) else {}
    ours = extras.get("scene_ir") if isinstance(extras.get("scene_ir"), dict) else {}
    return SourceLight(
        label,
        name,
        "point" if kind != "directional" else "directional",
        float(lt.get("intensity", 1.0)),
        tuple(lt.get("color", [1.0, 1.0, 1.0])),
        tuple(m[:3, 3]),
        tuple(fwd),
        role=_role(extras),
        notes=tuple(notes),
        refusal=refusal,
        exact=ours.get("value"),
    )


def _camera(d: _Doc, node: dict[str, Any], ni: int, m: np.ndarray) -> SourceCamera:
    cam = d.doc["cameras"][node["camera"]]
    label = f"node '{node.get('name') or ni}' camera"
    if cam.get("type") != "perspective":
        return SourceCamera(label, m, refusal=f"a {cam.get('type')} camera (scene-ir has perspective cameras)")
    p = cam["perspective"]
    mm = m.copy()
    mm[:3, :3] /= np.linalg.norm(check_matrix(mm, label, "world transform")[:3, :3], axis=0)
    extras = node.get("extras") if isinstance(node.get("extras"), dict) else {}
    eye = (extras.get("scene_ir") or {}).get("eye") if isinstance(extras.get("scene_ir"), dict) else None
    return SourceCamera(
        label,
        mm,
        yfov_deg=math.degrees(p["yfov"]),
        aspect=p.get("aspectRatio"),
        near=p.get("znear"),
        far=p.get("zfar"),
        eye=eye if eye in ("left", "right") else None,
    )


def source_of(doc: dict[str, Any], binary: bytes, source: str = "glTF", base_dir: Path | None = None) -> SourceScene:
    """What the glTF document holds, in world space, for :func:`scene_ir.recognize.recognize`."""
    meta = doc.get("extras", {}).get("scene_ir", {}) if isinstance(doc.get("extras"), dict) else {}
    if meta.get("baked"):
        raise SceneError(
            "extras.scene_ir.baked",
            "a baked export (lighting in vertex colours) is not a scene: import the plain export",
        )
    d = _Doc(doc, binary, base_dir or Path("."), source)
    meshes, lights, cameras, refused = [], [], [], []
    for ni, node, m, parent in _walk(doc):
        if "mesh" in node:
            meshes += _meshes(d, ni, node, m, parent)
        if "KHR_lights_punctual" in node.get("extensions", {}):
            lights.append(_light(d, ni, node, m))
        if "camera" in node:
            cameras.append(_camera(d, node, ni, m))
    notes, info = [], []
    if doc.get("animations"):
        notes.append(("animations", f"{len(doc['animations'])} animation(s) ignored: the nodes' rest pose is read"))
    if len(doc.get("scenes") or []) > 1:
        info.append(("scenes", f"scene {doc.get('scene', 0)} of {len(doc['scenes'])} is read (the default)"))
    if doc.get("extensionsRequired"):
        known = {"KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_lights_punctual"}
        for e in set(doc["extensionsRequired"]) - known:
            refused.append((f"extensionsRequired '{e}'", "an extension this importer cannot read"))
    return SourceScene(
        source,
        tuple(meshes),
        tuple(lights),
        tuple(cameras),
        has_environment_slot=False,
        meta=meta,
        refused=tuple(refused),
        notes=tuple(notes),
        info=tuple(info),
    )


def from_gltf(doc: dict[str, Any], binary: bytes, source: str = "glTF", **kw: Any) -> Scene:
    """Rebuild the IR from a glTF document: :func:`import_gltf` without the report."""
    return import_gltf(doc, binary, source, **kw)[0]


def import_gltf(
    doc: dict[str, Any],
    binary: bytes,
    source: str = "glTF",
    options: ImportOptions | None = None,
    base_dir: Path | None = None,
) -> tuple[Scene, ImportReport]:
    """The IR scene and the import report; one-line :class:`SceneError` for what cannot be read."""
    try:
        src = source_of(doc, binary, source, base_dir)
    except SceneError as exc:
        raise SceneError(source, str(exc)) from None
    except (KeyError, IndexError, TypeError, ValueError, ArithmeticError) as exc:
        raise SceneError(source, f"unexpected glTF content ({type(exc).__name__}: {exc})") from None
    return recognize(src, options)


def read(path: str | Path, options: ImportOptions | None = None, report: bool = False):
    """Read a ``.glb`` or ``.gltf`` file into the IR (with the import report when ``report``)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise SceneError(str(p), exc.strerror or str(exc)) from None
    try:
        doc, binary = decode(data, str(p), p.parent)
    except (OverflowError, AttributeError, RecursionError) as exc:  # pygltflib's and the document's own types
        raise SceneError(str(p), f"not a readable glTF 2.0 file ({type(exc).__name__}: {exc})") from None
    scene, rep = import_gltf(doc, binary, str(p), options, p.parent)
    return (scene, rep) if report else scene
