"""glTF 2.0 export: IR -> document (:func:`to_gltf_document`), and the file write.

Exactness:

* Rectangles are unit squares ([−1, 1]² in z = 0) placed by a node ``matrix``
  whose columns are u, v, normalize(u × v) and the centre: JSON numbers, so
  the IR's float64 geometry is kept exactly.
* Check reflectances are per-vertex ``COLOR_0`` (linear float32, one quad per
  check) — glTF's base-colour textures are 8-bit sRGB and could not hold
  k/255 linear values exactly. Uniform reflectances are ``baseColorFactor``
  (float64 JSON).
* Spheres and sphere lights share one unit UV-sphere mesh, placed by node
  ``translation`` (centre) and ``scale`` (radius): exact values, tessellated
  surface (the error is recorded).
* Point lights are ``KHR_lights_punctual`` point lights (intensity = the IR's
  intensity, candela) on a mesh-less node whose ``translation`` is the
  position; directional lights are ``KHR_lights_punctual`` directional lights
  (intensity = irradiance, lux) on a mesh-less node whose ``rotation``
  quaternion maps the light's local −Z (where glTF directional lights shine)
  onto the IR's unit direction, to float64 rounding.

The document, its buffers, accessors and the GLB container are pygltflib
objects (:func:`to_gltf_document` is the pure IR -> ``pygltflib.GLTF2``
step). What glTF cannot express goes to ``extras.scene_ir`` and is listed in the
document's approximations record (``extras.scene_ir.approximations``),
which the CLI prints.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.geometry import camera_matrix, grid_quads, rect_matrix, sphere_tessellation_error, unit_sphere
from scene_ir.ir import EYES, Diffuse, DirectionalLight, Plastic, PointLight, Rectangle, Scene, Sphere, SphereLight
from scene_ir.raycast import clip_range
from scene_ir.records import Approximation
from scene_ir.scenefile import format_record
from scene_ir.views import reflected_approximations

from .common import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, SPHERE_SEGMENTS, UINT32, _col_major, _gltf
from .container import encode_glb, encode_gltf

__all__ = ["approximations", "to_gltf", "to_gltf_document", "write"]


def approximations(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> list[Approximation]:
    """What the glTF file cannot hold exactly, and what was done instead."""
    out: list[Approximation] = []
    if any(
        isinstance(s, Rectangle) and not s.material.is_uniform for s in scene.shapes if isinstance(s.material, Diffuse)
    ):
        out.append(
            Approximation(
                "check-grids",
                "check grids",
                "linear reflectances as float32 COLOR_0 (one quad per check)",
                "float32 rounding, relative error < 6e-8",
            )
        )
    if any(isinstance(o, (Sphere, SphereLight)) for o in scene.objects):
        err = sphere_tessellation_error(*segments)
        out.append(
            Approximation(
                "sphere-tessellation",
                "spheres",
                f"UV sphere mesh, {segments[0]}x{segments[1]} segments; "
                "centre and radius exact in node translation/scale",
                f"surface up to {err:.3%} of the radius inside the true sphere",
            )
        )
    out += _light_approximations(scene)
    if scene.environment is not None:
        out.append(
            Approximation(
                "environment",
                "environment",
                "glTF has no ambient or environment light: uniform radiance "
                f"{scene.environment.radiance} kept in extras.scene_ir.environment only",
                "viewers show no ambient light",
            )
        )
    if any(isinstance(getattr(s, "material", None), Plastic) for s in scene.shapes):
        out.append(
            Approximation(
                "plastic",
                "plastic",
                "metallic 0, roughness 0, KHR_materials_ior = int_ior/ext_ior; ext_ior in extras",
                "viewers' dielectric model (GGX at roughness 0) instead of Mitsuba's plastic",
            )
        )
    if any(isinstance(getattr(s, "material", None), Diffuse) and not s.material.two_sided for s in scene.shapes):
        out.append(
            Approximation(
                "one-sided",
                "one-sided surfaces",
                "doubleSided false: back faces are culled",
                "seen from behind they vanish in rasterizers instead of showing black; path tracers that "
                "ignore doubleSided (Blender Cycles) shade the back like the front, e.g. the back of the standard "
                "patch white instead of black",
            )
        )
    out.append(
        Approximation(
            "diffuse",
            "diffuse surfaces",
            "metallic 0, roughness 1, KHR_materials_specular specularFactor 0",
            "viewers without that extension add about 4% specular",
        )
    )
    out.append(
        Approximation(
            "metadata",
            "roles, render hints, image size, camera target distance",
            "kept in extras.scene_ir",
            "not used by viewers",
        )
    )
    out.extend(_reflected_approximation(scene))
    return out + camera_approximations(scene)


def camera_approximations(scene: Scene) -> list[Approximation]:
    """The off-axis windows glTF's symmetric perspective cameras cannot hold: a stereo rig's eyes, a shifted camera."""
    cam = scene.camera
    out = []
    if cam.shift_x != 0.0:
        out.append(
            Approximation(
                "camera-off-axis",
                "camera window shift",
                f"shift_x {cam.shift_x:.6g} of the width kept in extras.scene_ir.camera; the glTF camera is centred",
                f"glTF viewers show the image shifted by {cam.shift_x * cam.width:.3g} px at {cam.width} px wide",
            )
        )
    if cam.stereo is not None:
        px = abs(cam.eye("left").shift_x - cam.shift_x) * cam.width
        out.append(
            Approximation(
                "stereo-off-axis",
                "stereo pair",
                "each eye's pose as a camera node (camera_left, camera_right) with a symmetric frustum; the rig "
                "(extras.scene_ir.camera.stereo) and each eye's shift_x (the node's extras) kept in extras",
                f"glTF viewers show each eye centred, {px:.3g} px (at {cam.width} px wide) off its off-axis window, "
                "so zero disparity falls at infinity instead of the screen plane",
            )
        )
    return out


def _light_approximations(scene: Scene) -> list[Approximation]:
    """Record entries for the scene's lights, one per kind present, and the units they are written in."""
    out: list[Approximation] = []
    no_shadows = "viewers cast no shadows unless enabled, so lights hidden behind walls may light through them"
    if any(isinstance(lt, SphereLight) for lt in scene.lights):
        out.append(
            Approximation(
                "sphere-lights",
                "sphere lights",
                "emissive sphere (emissiveStrength = radiance, nits) plus "
                "a KHR_lights_punctual point light of intensity pi*r^2*L (candela) at the centre",
                f"exact at distances where the whole sphere is visible; {no_shadows}",
            )
        )
    if any(isinstance(lt, PointLight) for lt in scene.lights):
        out.append(
            Approximation(
                "point-lights",
                "point lights",
                "KHR_lights_punctual point light, intensity = the IR's intensity (candela), node "
                "translation = position, no mesh (nothing sees it, as in the IR)",
                f"values exact; {no_shadows}",
            )
        )
    if any(isinstance(lt, DirectionalLight) for lt in scene.lights):
        out.append(
            Approximation(
                "directional-lights",
                "directional lights",
                "KHR_lights_punctual directional light, intensity = the IR's irradiance (lux); "
                "the node's rotation quaternion maps its local -Z onto the unit direction; no mesh",
                f"direction to float64 rounding (~1e-16); {no_shadows}",
            )
        )
    if scene.lights:
        out.append(
            Approximation(
                "light-units",
                "light units",
                "the scene's radiance units are written 1:1 as glTF's: emissiveStrength in nits, "
                "point-light intensity in candela (pi*r^2*L for sphere lights), directional-light intensity in lux; "
                "no 683 lm/W conversion is implied",
                "a reader that converts candela or lux to watts (Blender's glTF importer in its default "
                "'Standard' lighting mode) makes the punctual lights about 683x dimmer than the emissive spheres; "
                "import without that conversion (Blender: lighting mode 'Unitless' or 'Raw') or drop the point "
                "lights and path-trace the emissive spheres",
            )
        )
    return out


def _diffuse_material(G: Any, name: str, mat: Diffuse) -> Any:
    rho = 1.0 if not mat.is_uniform else float(mat.reflectance)
    return G.Material(
        name=name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=[rho, rho, rho, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
        doubleSided=bool(mat.two_sided),
        extensions={"KHR_materials_specular": {"specularFactor": 0.0}},
    )


def _plastic_material(G: Any, name: str, mat: Plastic) -> Any:
    rho = float(mat.diffuse_reflectance)
    return G.Material(
        name=name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=[rho, rho, rho, 1.0], metallicFactor=0.0, roughnessFactor=0.0
        ),
        extensions={"KHR_materials_ior": {"ior": mat.eta}},
        extras={"scene_ir": {"material": "plastic", "ext_ior": mat.ext_ior}},
    )


def _emitter_material(G: Any, light: SphereLight) -> Any:
    ext: dict[str, Any] = {"KHR_materials_specular": {"specularFactor": 0.0}}
    if light.radiance > 0:
        ext["KHR_materials_emissive_strength"] = {"emissiveStrength": float(light.radiance)}
    return G.Material(
        name=light.name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=[0.0, 0.0, 0.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
        emissiveFactor=[1.0, 1.0, 1.0] if light.radiance > 0 else [0.0, 0.0, 0.0],
        extensions=ext,
    )


class _Builder:
    """Accumulates one glTF document (pygltflib objects) and its binary buffer."""

    def __init__(self, segments: tuple[int, int]) -> None:
        self.G = _gltf()
        self.doc = self.G.GLTF2(asset=self.G.Asset(version="2.0", generator="scene-ir"), scene=0)
        self.data = bytearray()
        self.segments = segments
        self.roots: list[int] = []
        self.lights: list[dict[str, Any]] = []
        self._sphere: tuple[int, int, int] | None = None
        self.custom_attributes: list[tuple[int, str, int]] = []  # (mesh, attribute name, accessor)

    def accessor(self, arr: np.ndarray, type_: str, target: int, minmax: bool = False) -> int:
        """Append ``arr`` to the buffer (4-byte aligned) with a buffer view and an accessor; returns its index."""
        G = self.G
        raw = np.ascontiguousarray(arr).tobytes()
        self.data += b"\0" * (-len(self.data) % 4)
        self.doc.bufferViews.append(
            G.BufferView(buffer=0, byteOffset=len(self.data), byteLength=len(raw), target=target)
        )
        self.data += raw
        acc = G.Accessor(
            bufferView=len(self.doc.bufferViews) - 1,
            componentType=UINT32 if arr.dtype == np.uint32 else FLOAT,
            count=int(arr.shape[0]),
            type=type_,
        )
        if minmax:
            acc.min, acc.max = [float(x) for x in arr.min(axis=0)], [float(x) for x in arr.max(axis=0)]
        self.doc.accessors.append(acc)
        return len(self.doc.accessors) - 1

    def mesh(self, name: str, attributes: dict[str, int], indices: int, material: Any) -> int:
        G = self.G
        self.doc.materials.append(material)
        prim = G.Primitive(
            attributes=G.Attributes(**attributes), indices=indices, material=len(self.doc.materials) - 1, mode=4
        )
        self.doc.meshes.append(G.Mesh(name=name, primitives=[prim]))
        return len(self.doc.meshes) - 1

    def node(self, root: bool = True, **fields: Any) -> int:
        self.doc.nodes.append(self.G.Node(**fields))
        if root:
            self.roots.append(len(self.doc.nodes) - 1)
        return len(self.doc.nodes) - 1

    def sphere_mesh(self, name: str, material: Any) -> int:
        """A mesh on the shared unit UV sphere (its accessors written once)."""
        if self._sphere is None:
            pos, tri = unit_sphere(*self.segments)
            nrm = (pos / np.linalg.norm(pos, axis=1, keepdims=True)).astype(np.float32)
            self._sphere = (
                self.accessor(pos, "VEC3", ARRAY_BUFFER, True),
                self.accessor(nrm, "VEC3", ARRAY_BUFFER),
                self.accessor(tri.reshape(-1), "SCALAR", ELEMENT_ARRAY_BUFFER),
            )
        p, n, i = self._sphere
        return self.mesh(name, {"POSITION": p, "NORMAL": n}, i, material)

    def rectangle(self, obj: Rectangle) -> None:
        """Unit-square quads (one per check, linear COLOR_0) under an orthonormal frame node and a scale child."""
        mat = obj.material
        rows, cols = mat.grid.shape
        pos, cell, tri = grid_quads(rows, cols)
        nrm = np.tile(np.array([0, 0, 1], dtype=np.float32), (len(pos), 1))
        attrs = {
            "POSITION": self.accessor(pos, "VEC3", ARRAY_BUFFER, True),
            "NORMAL": self.accessor(nrm, "VEC3", ARRAY_BUFFER),
        }
        if not mat.is_uniform:
            col = np.repeat(mat.grid[cell[:, 0], cell[:, 1]][:, None], 3, axis=1).astype(np.float32)
            attrs["COLOR_0"] = self.accessor(col, "VEC3", ARRAY_BUFFER)
        idx = self.accessor(tri.reshape(-1), "SCALAR", ELEMENT_ARRAY_BUFFER)
        mesh = self.mesh(obj.name, attrs, idx, _diffuse_material(self.G, obj.name, mat))
        # Parent: rotation + translation (orthonormal, so every validator decomposes it
        # into TRS); child: the half-edge lengths as an exact scale.
        frame = rect_matrix(obj)
        lu, lv = float(np.linalg.norm(obj.u)), float(np.linalg.norm(obj.v))
        frame[:3, 0] /= lu
        frame[:3, 1] /= lv
        child = len(self.doc.nodes) + 1
        self.node(name=obj.name, matrix=_col_major(frame), children=[child], extras=_object_extras(obj))
        self.node(root=False, name=f"{obj.name}.quads", mesh=mesh, scale=[lu, lv, 1.0])

    def sphere(self, obj: Sphere) -> None:
        mat = obj.material
        material = (
            _plastic_material(self.G, obj.name, mat)
            if isinstance(mat, Plastic)
            else _diffuse_material(self.G, obj.name, mat)
        )
        mesh = self.sphere_mesh(obj.name, material)
        t, r = [float(x) for x in obj.center], float(obj.radius)
        self.node(name=obj.name, mesh=mesh, translation=t, scale=[r] * 3, extras=_object_extras(obj))

    def light(self, light: SphereLight | PointLight | DirectionalLight) -> None:
        """A light: a sphere light (:meth:`sphere_light`), a point light or a directional light (mesh-less nodes)."""
        if isinstance(light, SphereLight):
            self.sphere_light(light)
        elif isinstance(light, PointLight):
            self.punctual(light, "point", light.intensity, translation=[float(x) for x in light.position])
        elif isinstance(light, DirectionalLight):
            self.punctual(light, "directional", light.irradiance, rotation=list(light.rotation_from_minus_z))
        else:
            raise SceneError(light.label, f"{type(light).__name__} is not supported here")

    def punctual(self, light: PointLight | DirectionalLight, kind: str, intensity: float, **place: Any) -> None:
        """A KHR_lights_punctual light of ``kind`` ('point': candela, 'directional': lux) on a node without a mesh."""
        self.lights.append({"name": light.name, "type": kind, "color": [1.0, 1.0, 1.0], "intensity": float(intensity)})
        self.node(
            name=light.name,
            extensions={"KHR_lights_punctual": {"light": len(self.lights) - 1}},
            extras={"scene_ir": {"type": light.type, "role": light.role}},
            **place,
        )

    def sphere_light(self, light: SphereLight) -> None:
        """An emissive sphere plus a KHR_lights_punctual point light of intensity π r² L at its centre."""
        mesh = self.sphere_mesh(light.name, _emitter_material(self.G, light))
        self.lights.append(
            {"name": light.name, "type": "point", "color": [1.0, 1.0, 1.0], "intensity": light.intensity}
        )
        t, r = [float(x) for x in light.center], float(light.radius)
        self.node(
            name=light.name,
            mesh=mesh,
            translation=t,
            scale=[r] * 3,
            extensions={"KHR_lights_punctual": {"light": len(self.lights) - 1}},
            extras={"scene_ir": {"type": "sphere_light", "role": light.role}},
        )

    def camera(self, scene: Scene) -> None:
        cam = scene.camera
        near, far = clip_range(scene)
        persp = self.G.Perspective(
            yfov=math.radians(cam.fov_y_deg), aspectRatio=cam.width / cam.height, znear=near, zfar=far
        )
        self.doc.cameras.append(self.G.Camera(name="camera", type="perspective", perspective=persp))
        self.node(name="camera", camera=len(self.doc.cameras) - 1, matrix=_col_major(camera_matrix(cam)))
        if cam.stereo is None:
            return
        for eye in EYES:  # the eyes' poses; their window shifts glTF cannot hold (camera_approximations)
            e = cam.eye(eye)
            self.doc.cameras.append(self.G.Camera(name=f"camera_{eye}", type="perspective", perspective=persp))
            self.node(
                name=f"camera_{eye}",
                camera=len(self.doc.cameras) - 1,
                matrix=_col_major(camera_matrix(e)),
                extras={"scene_ir": {"eye": eye, "shift_x": e.shift_x}},
            )

    def finish(self, scene: Scene) -> Any:
        doc = self.doc
        doc.scenes = [self.G.Scene(name=scene.name, nodes=self.roots)]
        used: set[str] = set()
        for m in doc.materials:
            used |= set(m.extensions or {})
        if self.lights:
            doc.extensions = {"KHR_lights_punctual": {"lights": self.lights}}
            used.add("KHR_lights_punctual")
        doc.extensionsUsed = sorted(used)
        doc.extras = {"scene_ir": _document_extras(scene, self.segments)}
        if self.data:
            doc.buffers = [self.G.Buffer(byteLength=len(self.data))]
            doc.set_binary_blob(bytes(self.data))
        return doc


def _object_extras(obj: Rectangle | Sphere) -> dict[str, Any]:
    return {"scene_ir": {"type": obj.type, "role": obj.role}}


def _document_extras(scene: Scene, segments: tuple[int, int]) -> dict[str, Any]:
    """What glTF cannot hold, for the importer and the user: roles, environment, hints, image size, the record."""
    return {
        **format_record(scene),
        "environment": None if scene.environment is None else {"radiance": scene.environment.radiance},
        "units": "lengths in scene units (metres); radiance in nits; point-light intensity in candela; "
        "directional-light intensity in lux",
        "approximations": [a.to_json() for a in approximations(scene, segments)],
    }


def to_gltf_document(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> Any:
    """IR -> ``pygltflib.GLTF2`` (pure; its binary blob holds the buffer)."""
    b = _Builder(segments)
    for obj in scene.shapes:
        if isinstance(obj, Rectangle):
            b.rectangle(obj)
        elif isinstance(obj, Sphere):
            b.sphere(obj)
        else:
            raise SceneError(obj.label, f"{type(obj).__name__} is not supported here")
    for light in scene.lights:
        b.light(light)
    b.camera(scene)
    return b.finish(scene)


def to_gltf(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> tuple[dict[str, Any], bytes]:
    """The glTF document as a JSON-ready dict (without the buffer's ``uri``) and its binary buffer."""
    g = to_gltf_document(scene, segments)
    return json.loads(g.to_json()), g.binary_blob() or b""


def write(scene: Scene, path: str | Path) -> list[Approximation]:
    """Write ``.glb`` or ``.gltf`` (by extension) atomically; returns the approximations record."""
    from scene_ir.outputs import atomic_outputs

    path = Path(path)
    doc, binary = to_gltf(scene)
    data = encode_glb(doc, binary) if path.suffix.lower() == ".glb" else encode_gltf(doc, binary)
    with atomic_outputs() as outs:
        outs.write(path, lambda p: p.write_bytes(data))
    return approximations(scene)


def _reflected_approximation(scene: Scene) -> list[Approximation]:
    """The record's entry for a scene with reflected lighting (none without)."""
    return reflected_approximations(
        scene,
        "glTF has no way to say that some objects reflect other lights: kept in the document extras "
        "(scene_ir.reflected_lighting), read back by `scene-ir import`",
    )
