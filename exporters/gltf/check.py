"""The glTF document checked before it is read: every index in range, every accessor inside its buffer.

:func:`check_document` walks what :mod:`exporters.gltf.read` will use (buffers, buffer views, accessors, meshes
and their primitives, nodes, scenes, cameras, materials, textures, samplers, images, ``KHR_lights_punctual``
lights and scene-ir's own ``extras.scene_ir`` record) and raises a one-line :class:`SceneError` naming the
object and field of the first problem, e.g. ``accessors[2]: count 40 needs 480 bytes, buffer view 1 has 96``.
Numbers and ranges are checked by :mod:`scene_ir.recognize.checks_input`, shared with the USD reader; the
values inside the buffers (finite floats, indices below the vertex count) by the reader as it reads them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.recognize.checks_input import check_meta, index, integer, number, numbers

__all__ = ["COMPONENTS", "NUM", "WRAP", "check_document", "as_list"]

#: componentType → numpy type; accessor type → components.
COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
NUM = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
WRAP = {10497: "repeat", 33071: "clamp", 33648: "mirror"}
#: Accessor types an attribute must have (TEXCOORD_n: VEC2).
_ATTRIBUTE_TYPES = {"POSITION": ("VEC3",), "NORMAL": ("VEC3",), "COLOR_0": ("VEC3", "VEC4")}
_INDEX_TYPES = (5121, 5123, 5125)


def as_list(doc: dict[str, Any], key: str) -> list[dict[str, Any]]:
    """The document's top-level array ``key`` (empty when absent); SceneError when it is not a list of objects."""
    value = doc.get(key, [])
    if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
        raise SceneError(key, "is not a list of objects")
    return value


def _dict(obj: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    value = obj.get(key, {})
    if not isinstance(value, dict):
        raise SceneError(where, f"{key} is not an object")
    return value


def _views(doc: dict[str, Any], buffers: list[bytes]) -> None:
    declared = []
    for i, b in enumerate(as_list(doc, "buffers")):
        n = integer(b.get("byteLength"), f"buffers[{i}]", "byteLength", lo=1)
        if len(buffers[i]) < n:
            raise SceneError(f"buffers[{i}]", f"byteLength {n}, the file holds {len(buffers[i])} bytes")
        declared.append(n)
    for i, v in enumerate(as_list(doc, "bufferViews")):
        where = f"bufferViews[{i}]"
        b = index(v.get("buffer"), len(declared), where, "buffer", "buffers")
        start = integer(v.get("byteOffset", 0), where, "byteOffset")
        length = integer(v.get("byteLength"), where, "byteLength", lo=1)
        if start + length > declared[b]:
            raise SceneError(where, f"bytes {start}..{start + length} lie outside buffer {b} of {declared[b]} bytes")
        if "byteStride" in v:
            integer(v["byteStride"], where, "byteStride", lo=4, hi=252)


def _accessor(doc: dict[str, Any], i: int, acc: dict[str, Any]) -> None:
    where = f"accessors[{i}]"
    if acc.get("componentType") not in COMPONENTS:
        raise SceneError(where, f"componentType {acc.get('componentType')!r} is not one glTF 2.0 defines")
    if acc.get("type") not in NUM:
        raise SceneError(where, f"type {acc.get('type')!r} is not read (SCALAR, VEC2, VEC3, VEC4, MAT4)")
    count = integer(acc.get("count"), where, "count", lo=1)
    offset = integer(acc.get("byteOffset", 0), where, "byteOffset")
    if "sparse" in acc or "bufferView" not in acc:
        return
    views = doc.get("bufferViews") or []
    vi = index(acc["bufferView"], len(views), where, "bufferView", "buffer views")
    view = views[vi]
    element = np.dtype(COMPONENTS[acc["componentType"]]).itemsize * NUM[acc["type"]]
    stride = view.get("byteStride") or element
    if stride < element:
        raise SceneError(where, f"elements of {element} bytes do not fit buffer view {vi}'s byteStride {stride}")
    need = offset + stride * (count - 1) + element
    if need > view["byteLength"]:
        raise SceneError(where, f"count {count} needs {need} bytes, buffer view {vi} has {view['byteLength']}")


def _primitive(doc: dict[str, Any], where: str, prim: Any) -> None:
    if not isinstance(prim, dict):
        raise SceneError(where, "is not an object")
    accessors = doc.get("accessors") or []
    attrs = _dict(prim, "attributes", where)
    if "POSITION" not in attrs:
        raise SceneError(where, "has no POSITION attribute")
    count = None
    for name, ai in sorted(attrs.items()):
        acc = accessors[index(ai, len(accessors), where, f"attributes.{name}", "accessors")]
        wanted = ("VEC2",) if name.startswith("TEXCOORD_") else _ATTRIBUTE_TYPES.get(name)
        if wanted and acc["type"] not in wanted:
            raise SceneError(where, f"attributes.{name}: accessor {ai} is {acc['type']}, not {' or '.join(wanted)}")
        if count is not None and acc["count"] != count:
            raise SceneError(where, f"attributes.{name}: accessor {ai} has {acc['count']} values, POSITION {count}")
        count = acc["count"] if count is None else count
    if "indices" in prim:
        acc = accessors[index(prim["indices"], len(accessors), where, "indices", "accessors")]
        if acc["type"] != "SCALAR" or acc["componentType"] not in _INDEX_TYPES:
            raise SceneError(where, f"indices: accessor {prim['indices']} is not unsigned-integer SCALAR")
    integer(prim.get("mode", 4), where, "mode", hi=6)
    if "material" in prim:
        index(prim["material"], len(doc.get("materials") or []), where, "material", "materials")


def _node(doc: dict[str, Any], i: int, node: dict[str, Any], n_lights: int) -> None:
    where = f"nodes[{i}]"
    for key, what in (("mesh", "meshes"), ("camera", "cameras")):
        if key in node:
            index(node[key], len(doc.get(what) or []), where, key, what)
    children = node.get("children", [])
    if not isinstance(children, list):
        raise SceneError(where, "children is not a list")
    for k, c in enumerate(children):
        index(c, len(doc["nodes"]), where, f"children[{k}]", "nodes")
    for key, n in (("matrix", 16), ("translation", 3), ("rotation", 4), ("scale", 3)):
        if key in node:
            numbers(node[key], n, where, key)
    ext = _dict(node, "extensions", where)
    if "KHR_lights_punctual" in ext:
        ref = ext["KHR_lights_punctual"]
        light = ref.get("light") if isinstance(ref, dict) else None
        index(light, n_lights, where, "extensions.KHR_lights_punctual.light", "lights")
    if not isinstance(node.get("name", ""), str):
        raise SceneError(where, "name is not a string")


def _scenes(doc: dict[str, Any]) -> None:
    scenes = as_list(doc, "scenes")
    if scenes or "scene" in doc:
        index(doc.get("scene", 0), len(scenes), "scene", "scene", "scenes")
    for i, sc in enumerate(scenes):
        nodes = sc.get("nodes", [])
        if not isinstance(nodes, list):
            raise SceneError(f"scenes[{i}]", "nodes is not a list")
        for k, ni in enumerate(nodes):
            index(ni, len(doc.get("nodes") or []), f"scenes[{i}]", f"nodes[{k}]", "nodes")


def _camera(i: int, cam: dict[str, Any]) -> None:
    if cam.get("type") != "perspective":
        return  # the reader refuses it in one line
    where = f"cameras[{i}]"
    p = cam.get("perspective")
    if not isinstance(p, dict):
        raise SceneError(where, "a perspective camera without its 'perspective' object")
    number(p.get("yfov"), where, "perspective.yfov", lo=0.0, hi=math.pi, lo_open=True, hi_open=True)
    if "aspectRatio" in p:
        number(p["aspectRatio"], where, "perspective.aspectRatio", lo=0.0, lo_open=True)
    near = number(p.get("znear"), where, "perspective.znear", lo=0.0, lo_open=True)
    if "zfar" in p:
        number(p["zfar"], where, "perspective.zfar", lo=near, lo_open=True)


def _texture_ref(doc: dict[str, Any], where: str, ref: Any) -> None:
    if not isinstance(ref, dict):
        raise SceneError(where, "baseColorTexture is not an object")
    ti = index(ref.get("index"), len(doc.get("textures") or []), where, "baseColorTexture.index", "textures")
    integer(ref.get("texCoord", 0), where, "baseColorTexture.texCoord")
    tt = _dict(ref, "extensions", where).get("KHR_texture_transform")
    if tt is not None:
        if not isinstance(tt, dict):
            raise SceneError(where, "KHR_texture_transform is not an object")
        for key in ("offset", "scale"):
            if key in tt:
                numbers(tt[key], 2, where, f"KHR_texture_transform.{key}")
        number(tt.get("rotation", 0.0), where, "KHR_texture_transform.rotation")
        integer(tt.get("texCoord", 0), where, "KHR_texture_transform.texCoord")
    tex = doc["textures"][ti]
    if "source" in tex:
        index(tex["source"], len(doc.get("images") or []), f"textures[{ti}]", "source", "images")
    if "sampler" in tex:
        si = index(tex["sampler"], len(doc.get("samplers") or []), f"textures[{ti}]", "sampler", "samplers")
        for key in ("wrapS", "wrapT"):
            if doc["samplers"][si].get(key, 10497) not in WRAP:
                raise SceneError(f"samplers[{si}]", f"{key} {doc['samplers'][si][key]!r} is not a glTF wrap mode")
    if "source" in tex and "bufferView" in doc["images"][tex["source"]]:
        img = doc["images"][tex["source"]]
        index(
            img["bufferView"],
            len(doc.get("bufferViews") or []),
            f"images[{tex['source']}]",
            "bufferView",
            "buffer views",
        )


def _material(doc: dict[str, Any], i: int, mat: dict[str, Any]) -> None:
    where = f"materials[{i}]"
    pbr = _dict(mat, "pbrMetallicRoughness", where)
    numbers(pbr.get("baseColorFactor", [1.0] * 4), 4, where, "pbrMetallicRoughness.baseColorFactor")
    for key in ("metallicFactor", "roughnessFactor"):
        number(pbr.get(key, 1.0), where, f"pbrMetallicRoughness.{key}")
    numbers(mat.get("emissiveFactor", [0.0] * 3), 3, where, "emissiveFactor")
    if not isinstance(mat.get("name", ""), str) or not isinstance(mat.get("alphaMode", ""), str):
        raise SceneError(where, "name or alphaMode is not a string")
    if "baseColorTexture" in pbr:
        _texture_ref(doc, where, pbr["baseColorTexture"])
    ext = _dict(mat, "extensions", where)
    for name, key in (
        ("KHR_materials_ior", "ior"),
        ("KHR_materials_specular", "specularFactor"),
        ("KHR_materials_emissive_strength", "emissiveStrength"),
    ):
        e = _dict(ext, name, where)
        if key in e:
            number(e[key], where, f"extensions.{name}.{key}")
    spec = _dict(ext, "KHR_materials_specular", where)
    if "specularColorFactor" in spec:
        numbers(spec["specularColorFactor"], 3, where, "extensions.KHR_materials_specular.specularColorFactor")
    own = _dict(_dict(mat, "extras", where), "scene_ir", where)
    if "ext_ior" in own:
        number(own["ext_ior"], where, "extras.scene_ir.ext_ior", lo=0.0, lo_open=True)


def _lights(doc: dict[str, Any]) -> list[dict[str, Any]]:
    ext = _dict(doc, "extensions", "document")
    punctual = _dict(ext, "KHR_lights_punctual", "extensions")
    lights = as_list(punctual, "lights")
    for i, lt in enumerate(lights):
        where = f"KHR_lights_punctual.lights[{i}]"
        number(lt.get("intensity", 1.0), where, "intensity", lo=0.0)
        numbers(lt.get("color", [1.0] * 3), 3, where, "color")
        if "range" in lt:
            number(lt["range"], where, "range", lo=0.0, lo_open=True)
        if not isinstance(lt.get("name", ""), str):
            raise SceneError(where, "name is not a string")
    return lights


def check_document(doc: dict[str, Any], buffers: list[bytes]) -> None:
    """Raise a one-line :class:`SceneError` for the first thing in ``doc`` that the reader could not read
    safely; ``buffers`` are the resolved bytes of ``doc['buffers']``."""
    for key in ("accessors", "bufferViews", "nodes", "meshes", "materials", "cameras", "textures", "images"):
        as_list(doc, key)
    as_list(doc, "samplers")
    _views(doc, buffers)
    for i, acc in enumerate(doc.get("accessors") or []):
        _accessor(doc, i, acc)
    for i, mesh in enumerate(doc.get("meshes") or []):
        prims = mesh.get("primitives")
        if not isinstance(prims, list) or not prims:
            raise SceneError(f"meshes[{i}]", "primitives is not a non-empty list")
        for k, prim in enumerate(prims):
            _primitive(doc, f"meshes[{i}].primitives[{k}]", prim)
    n_lights = len(_lights(doc))
    for i, node in enumerate(doc.get("nodes") or []):
        _node(doc, i, node, n_lights)
    _scenes(doc)
    for i, cam in enumerate(doc.get("cameras") or []):
        _camera(i, cam)
    for i, mat in enumerate(doc.get("materials") or []):
        _material(doc, i, mat)
    extras = doc.get("extras")
    if isinstance(extras, dict) and "scene_ir" in extras:
        check_meta(extras["scene_ir"], "extras.scene_ir")
