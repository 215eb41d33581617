"""glTF 2.0 import: document -> IR."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.geometry import grid_from_cells
from scene_ir.ir import Camera, Diffuse, Plastic, Rectangle, RenderHints, Scene, Sphere, SphereLight, UniformEnvironment
from scene_ir.tol import tol

from .common import _snap
from .container import accessor, decode

__all__ = ["from_gltf", "read"]


def _node_matrix(node: dict[str, Any]) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T
    m = np.eye(4)
    if "rotation" in node:
        x, y, z, w = node["rotation"]
        m[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    m[:3, :3] = m[:3, :3] * np.asarray(node.get("scale", [1.0, 1.0, 1.0]))[None, :]
    m[:3, 3] = node.get("translation", [0.0, 0.0, 0.0])
    return m


def _vec(a: np.ndarray) -> tuple[float, float, float]:
    return tuple(_snap(float(x)) for x in a)  # type: ignore[return-value]


def _grid_from_mesh(doc: dict[str, Any], binary: bytes, prim: dict[str, Any]) -> tuple[tuple[float, ...], ...]:
    pos = accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
    col = accessor(doc, binary, prim["attributes"]["COLOR_0"]).astype(np.float64)
    tri = accessor(doc, binary, prim["indices"]).reshape(-1, 3)
    grid = grid_from_cells(pos, pos[tri].mean(axis=1), col[tri[:, 0], 0], f"mesh '{prim.get('name', '?')}'")
    return tuple(tuple(float(x) for x in row) for row in grid)


def from_gltf(doc: dict[str, Any], binary: bytes, source: str = "glTF") -> Scene:
    """Rebuild the IR from a glTF document written by :func:`to_gltf` (or one shaped like it).

    Geometry, materials, lights and the camera come from the glTF content;
    ``extras.scene_ir`` supplies only what glTF cannot hold (roles, the
    environment, render hints, image size, camera target distance).
    """
    try:
        return _from_gltf(doc, binary)
    except SceneError as exc:
        raise SceneError(source, str(exc)) from None
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise SceneError(source, f"unexpected glTF content ({type(exc).__name__}: {exc})") from None


def _walk(doc: dict[str, Any]):
    """(index, node, world matrix, owner) for every node with a mesh or camera, depth first.

    ``owner`` is the outermost node on the path: it carries the object's
    name and extras (a rectangle is a frame node with a scaled mesh child).
    """
    stack = [(ni, np.eye(4), None) for ni in reversed(doc["scenes"][doc.get("scene", 0)]["nodes"])]
    seen = set()
    while stack:
        ni, parent, owner = stack.pop()
        if ni in seen:
            raise SceneError(f"nodes[{ni}]", "node graph has a cycle or a shared node")
        seen.add(ni)
        node = doc["nodes"][ni]
        m = parent @ _node_matrix(node)
        own = owner if owner is not None else node
        if "mesh" in node or "camera" in node:
            yield ni, node, m, own
        for child in reversed(node.get("children", [])):
            stack.append((child, m, own))


def _read_camera(doc: dict[str, Any], node: dict[str, Any], m: np.ndarray, meta: dict[str, Any]) -> Camera:
    """The IR camera from a glTF perspective camera node (image size, axis, up, target distance from extras)."""
    cdoc = doc["cameras"][node["camera"]]["perspective"]
    cm = meta.get("camera", {})
    aspect = cdoc.get("aspectRatio", 1.0)
    width = int(cm.get("width", 512))
    height = int(cm.get("height", round(width / aspect)))
    axis = cm.get("fov_axis", "y")
    fov_y = math.degrees(cdoc["yfov"])
    fov = fov_y if axis == "y" else math.degrees(2 * math.atan(math.tan(cdoc["yfov"] / 2) * aspect))
    origin = m[:3, 3]
    fwd = -m[:3, 2] / np.linalg.norm(m[:3, 2])
    dist = float(cm.get("target_distance", 1.0))
    up = cm.get("up", list(m[:3, 1]))
    return Camera(
        origin=_vec(origin),
        target=_vec(origin + dist * fwd),
        up=tuple(up),
        fov_deg=fov,
        fov_axis=axis,
        width=width,
        height=height,
    )


def _read_light(
    doc: dict[str, Any], node: dict[str, Any], m: np.ndarray, mat: dict[str, Any], name: str, role
) -> SphereLight:
    """A sphere light from its emissive sphere; its point light must carry π r² L."""
    lights_ext = doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    ext = mat.get("extensions", {})
    strength = ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    radiance = float(mat.get("emissiveFactor", [0, 0, 0])[0]) * strength
    lt = lights_ext[node["extensions"]["KHR_lights_punctual"]["light"]]
    radius = float(m[0, 0]) if "scale" not in node else float(node["scale"][0])
    light = SphereLight(name=name, role=role or "light", center=_vec(m[:3, 3]), radius=radius, radiance=radiance)
    expect = math.pi * radius**2 * radiance
    if not math.isclose(lt.get("intensity", 1.0), expect, rel_tol=tol.readback_f64, abs_tol=tol.tiny):
        raise SceneError(f"light '{name}'", f"point intensity {lt.get('intensity')} is not pi*r^2*L = {expect}")
    return light


def _read_shape(doc, binary, node, m, prim, mat, name, role) -> Rectangle | Sphere:
    """A rectangle (a unit square in z = 0, checks from COLOR_0) or a sphere (matte, or plastic by its ior)."""
    pbr = mat.get("pbrMetallicRoughness", {})
    ext = mat.get("extensions", {})
    pos = accessor(doc, binary, prim["attributes"]["POSITION"])
    if np.all(pos[:, 2] == 0.0):
        two = bool(mat.get("doubleSided", False))
        if "COLOR_0" in prim["attributes"]:
            material: Diffuse | Plastic = Diffuse(checks=_grid_from_mesh(doc, binary, prim), two_sided=two)
        else:
            material = Diffuse(reflectance=float(pbr.get("baseColorFactor", [1.0])[0]), two_sided=two)
        c, u, v = _vec(m[:3, 3]), _vec(m[:3, 0]), _vec(m[:3, 1])
        return Rectangle(name=name, role=role, center=c, u=u, v=v, material=material)
    if "KHR_materials_ior" in ext:
        ext_ior = float(mat.get("extras", {}).get("scene_ir", {}).get("ext_ior", 1.0))
        material = Plastic(
            diffuse_reflectance=float(pbr.get("baseColorFactor", [0.0])[0]),
            int_ior=float(ext["KHR_materials_ior"]["ior"]) * ext_ior,
            ext_ior=ext_ior,
        )
    else:
        material = Diffuse(reflectance=float(pbr.get("baseColorFactor", [1.0])[0]))
    radius = float(node["scale"][0]) if "scale" in node else float(np.linalg.norm(m[:3, 0]))
    return Sphere(name=name, role=role, center=_vec(m[:3, 3]), radius=radius, material=material)


def _from_gltf(doc: dict[str, Any], binary: bytes) -> Scene:
    meta = doc.get("extras", {}).get("scene_ir", {})
    if meta.get("baked"):
        raise SceneError(
            "extras.scene_ir.baked",
            "a baked export (lighting in vertex colours) is not a scene: import the plain export",
        )
    shapes: list[Rectangle | Sphere] = []
    lights: list[SphereLight] = []
    camera = None
    for ni, node, m, owner in _walk(doc):
        role = owner.get("extras", {}).get("scene_ir", {}).get("role")
        name = owner.get("name") or f"node{ni}"
        if "camera" in node:
            camera = _read_camera(doc, node, m, meta)
            continue
        prim = doc["meshes"][node["mesh"]]["primitives"][0]
        mat = doc["materials"][prim["material"]] if "material" in prim else {}
        if "KHR_lights_punctual" in node.get("extensions", {}):
            lights.append(_read_light(doc, node, m, mat, name, role))
        else:
            shapes.append(_read_shape(doc, binary, node, m, prim, mat, name, role))
    if camera is None:
        raise SceneError("cameras", "the file has no camera node")
    env = meta.get("environment")
    return Scene(
        name=meta.get("name", "scene"),
        shapes=tuple(shapes),
        lights=tuple(lights),
        environment=None if env is None else UniformEnvironment(radiance=env["radiance"]),
        camera=camera,
        render=RenderHints(**meta["render"]) if "render" in meta else RenderHints(),
    )


def read(path: str | Path) -> Scene:
    """Read a ``.glb`` or ``.gltf`` file into the IR."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise SceneError(str(p), exc.strerror or str(exc)) from None
    doc, binary = decode(data, str(p), p.parent)
    return from_gltf(doc, binary, str(p))
