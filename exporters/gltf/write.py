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
* Disks are the unit disk's polygon fan (``DISK_SEGMENTS``) under a node ``matrix`` with columns
  radius·e1, radius·e2, the unit normal and the centre; the exact disk (centre, normal, radius) is in the
  node's ``extras.scene_ir.disk`` (the polygon's area is short of πr², recorded).
* Every mesh is the shape's own (``shape.mesh(...)`` at the resolutions of :mod:`.common`); which glTF
  objects a shape, material or light becomes is registered per IR kind (:func:`scene_ir.kinds.dispatch`),
  and an unregistered kind is refused in one line naming the object, its kind and the glTF export.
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

from scene_ir.colour import is_grey
from scene_ir.colour_io import colour_approximations, to_json, written_rgb
from scene_ir.geometry import camera_matrix
from scene_ir.ir import (
    EYES,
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

from .colours import base_colour as _base_colour
from .colours import emission
from .colours import punctual as _punctual
from .common import (
    ARRAY_BUFFER,
    ELEMENT_ARRAY_BUFFER,
    FLOAT,
    SPHERE_SEGMENTS,
    UINT32,
    _col_major,
    _gltf,
)
from .container import encode_glb, encode_gltf

__all__ = ["RECORD", "TIER", "approximations", "to_gltf", "to_gltf_document", "write"]

#: The tier's name in refusals and in its approximations record.
TIER = "the glTF export"
#: Disk tessellation (rim segments, rings): one fan of 64 triangles, the rim's vertices on the circle.
DISK_SEGMENTS = (64, 1)
#: What the glTF file cannot hold exactly, registered per IR kind (:func:`approximations` collects it).
RECORD = ApproximationRecord(TIER)
_node = dispatch(TIER)  # shape, builder -> its nodes and mesh
_material = dispatch(TIER, owner=1)  # material, shape, pygltflib -> its glTF material
_light = dispatch(TIER)  # light, builder -> its nodes and KHR_lights_punctual light


def approximations(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> list[Approximation]:
    """What the glTF file cannot hold exactly, and what was done instead (:data:`RECORD`, in its order)."""
    out = RECORD(scene)
    if segments == SPHERE_SEGMENTS:
        return out
    return [_sphere_tessellation(segments) if a.key == "sphere-tessellation" else a for a in out]


@RECORD.entry(Diffuse)
def _check_grids(scene: Scene, objs: list[Any]) -> list[Approximation]:
    if all(o.material.is_uniform for o in objs):
        return []
    return [
        Approximation(
            "check-grids",
            "check grids",
            "linear reflectances as float32 COLOR_0 (one quad per check)",
            "float32 rounding, relative error < 6e-8",
        )
    ]


def _sphere_tessellation(segments: tuple[int, int]) -> Approximation:
    return Approximation(
        "sphere-tessellation",
        "spheres",
        f"UV sphere mesh, {segments[0]}x{segments[1]} segments; centre and radius exact in node translation/scale",
        f"surface up to {sphere_tessellation_error(*segments):.3%} of the radius inside the true sphere",
    )


@RECORD.entry(Sphere, SphereLight)
def _spheres(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [_sphere_tessellation(SPHERE_SEGMENTS)]


@RECORD.entry(Disk)
def _disks(scene: Scene, objs: list[Any]) -> list[Approximation]:
    area, gap = disk_tessellation_error(*DISK_SEGMENTS)
    return [
        Approximation(
            "disk-tessellation",
            "disks",
            f"polygon fan of {DISK_SEGMENTS[0]} triangles (rim vertices on the circle) under a node matrix; the "
            "exact centre, normal and radius in the node's extras.scene_ir.disk",
            f"area {area:.3%} short of pi*r^2; the rim's edges up to {gap:.3%} of the radius inside the circle",
        )
    ]


_NO_SHADOWS = "viewers cast no shadows unless enabled, so lights hidden behind walls may light through them"


@RECORD.entry(SphereLight)
def _sphere_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "sphere-lights",
            "sphere lights",
            "emissive sphere (emissiveStrength = radiance, nits) plus "
            "a KHR_lights_punctual point light of intensity pi*r^2*L (candela) at the centre",
            f"exact at distances where the whole sphere is visible; {_NO_SHADOWS}",
        )
    ]


@RECORD.entry(PointLight)
def _point_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "point-lights",
            "point lights",
            "KHR_lights_punctual point light, intensity = the IR's intensity (candela), node "
            "translation = position, no mesh (nothing sees it, as in the IR)",
            f"values exact; {_NO_SHADOWS}",
        )
    ]


@RECORD.entry(DirectionalLight)
def _directional_lights(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "directional-lights",
            "directional lights",
            "KHR_lights_punctual directional light, intensity = the IR's irradiance (lux); "
            "the node's rotation quaternion maps its local -Z onto the unit direction; no mesh",
            f"direction to float64 rounding (~1e-16); {_NO_SHADOWS}",
        )
    ]


@RECORD.entry(scene=lambda s: bool(s.lights))
def _light_units(scene: Scene) -> list[Approximation]:
    return [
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
    ]


@RECORD.entry(scene=lambda s: s.environment is not None)
def _environment(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "environment",
            "environment",
            "glTF has no ambient or environment light: uniform radiance "
            f"{to_json(scene.environment.radiance)} kept in extras.scene_ir.environment only",
            "viewers show no ambient light",
        )
    ]


@RECORD.entry(Plastic)
def _plastic(scene: Scene, objs: list[Any]) -> list[Approximation]:
    return [
        Approximation(
            "plastic",
            "plastic",
            "metallic 0, roughness 0, KHR_materials_ior = int_ior/ext_ior; ext_ior in extras",
            "viewers' dielectric model (GGX at roughness 0) instead of Mitsuba's plastic",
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
            "doubleSided false: back faces are culled",
            "seen from behind they vanish in rasterizers instead of showing black; path tracers that "
            "ignore doubleSided (Blender Cycles) shade the back like the front, e.g. the back of the standard "
            "patch white instead of black",
        )
    ]


@RECORD.entry()
def _diffuse_and_metadata(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "diffuse",
            "diffuse surfaces",
            "metallic 0, roughness 1, KHR_materials_specular specularFactor 0",
            "viewers without that extension add about 4% specular",
        ),
        Approximation(
            "metadata",
            "roles, render hints, image size, camera target distance",
            "kept in extras.scene_ir",
            "not used by viewers",
        ),
    ]


@RECORD.entry()
def _colour(scene: Scene) -> list[Approximation]:
    """Linear Rec. 709 RGB for colour, the exact values in extras (none for a grey scene)."""
    return colour_approximations(scene, "extras.scene_ir (materials' and light nodes' 'value')")


@RECORD.entry()
def _reflected_approximation(scene: Scene) -> list[Approximation]:
    """The record's entry for a scene with reflected lighting (none without)."""
    return reflected_approximations(
        scene,
        "glTF has no way to say that some objects reflect other lights: kept in the document extras "
        "(scene_ir.reflected_lighting), read back by `scene-ir import`",
    )


@RECORD.entry()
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


@_material.register
def _diffuse_material(mat: Diffuse, obj: Any, G: Any) -> Any:
    """Matte: metallic 0, roughness 1, no specular; checks multiply a white base (their COLOR_0). Colour: the
    exact values in the material's ``extras.scene_ir.value`` (uniform) or ``.checks``."""
    rho = 1.0 if not mat.is_uniform else mat.reflectance
    extras = {}
    if not mat.is_grey:
        key, val = (
            ("value", to_json(rho)) if mat.is_uniform else ("checks", [[to_json(x) for x in r] for r in mat.values])
        )
        extras = {"scene_ir": {key: val}}
    return G.Material(
        name=obj.name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=_base_colour(rho), metallicFactor=0.0, roughnessFactor=1.0
        ),
        doubleSided=bool(mat.two_sided),
        extensions={"KHR_materials_specular": {"specularFactor": 0.0}},
        extras=extras,
    )


@_material.register
def _plastic_material(mat: Plastic, obj: Any, G: Any) -> Any:
    """A dark dielectric: base = the diffuse reflectance, metallic 0, roughness 0, KHR_materials_ior = η."""
    rho = mat.diffuse_reflectance
    extras = {"material": "plastic", "ext_ior": mat.ext_ior}
    if not is_grey(rho):
        extras["value"] = to_json(rho)
    return G.Material(
        name=obj.name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=_base_colour(rho), metallicFactor=0.0, roughnessFactor=0.0
        ),
        extensions={"KHR_materials_ior": {"ior": mat.eta}},
        extras={"scene_ir": extras},
    )


def _emitter_material(G: Any, light: SphereLight) -> Any:
    """Black, no specular; emissiveFactor x emissiveStrength = the radiance (colour: :func:`light_split`)."""
    ext: dict[str, Any] = {"KHR_materials_specular": {"specularFactor": 0.0}}
    strength, colour, extras = emission(light.radiance)
    if strength > 0:
        ext["KHR_materials_emissive_strength"] = {"emissiveStrength": strength}
    return G.Material(
        name=light.name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=[0.0, 0.0, 0.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
        emissiveFactor=colour if strength > 0 else [0.0, 0.0, 0.0],
        extensions=ext,
        extras=extras,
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

    def shape_mesh(self, m: ShapeMesh, colours: np.ndarray | None = None) -> tuple[dict[str, int], int]:
        """Accessors of a shape's local mesh (float32 POSITION with min/max, NORMAL, optional COLOR_0) and its
        indices."""
        attrs = {
            "POSITION": self.accessor(m.positions.astype(np.float32), "VEC3", ARRAY_BUFFER, True),
            "NORMAL": self.accessor(m.normals.astype(np.float32), "VEC3", ARRAY_BUFFER),
        }
        if colours is not None:
            attrs["COLOR_0"] = self.accessor(colours.astype(np.float32), "VEC3", ARRAY_BUFFER)
        return attrs, self.accessor(m.triangles.reshape(-1).astype(np.uint32), "SCALAR", ELEMENT_ARRAY_BUFFER)

    def sphere_mesh(self, obj: Sphere | SphereLight, material: Any) -> int:
        """A mesh on the shared unit UV sphere (the shape's own mesh at ``segments``, its accessors written once)."""
        if self._sphere is None:
            attrs, idx = self.shape_mesh(obj.mesh(self.segments))
            self._sphere = (attrs["POSITION"], attrs["NORMAL"], idx)
        p, n, i = self._sphere
        return self.mesh(obj.name, {"POSITION": p, "NORMAL": n}, i, material)

    def punctual(self, light: PointLight | DirectionalLight, kind: str, intensity: Any, **place: Any) -> None:
        """A KHR_lights_punctual light of ``kind`` ('point': candela, 'directional': lux) on a node without a mesh."""
        extras = {"type": light.type, "role": light.role}
        self.lights.append(_punctual(light.name, kind, intensity, extras))
        self.node(
            name=light.name,
            extensions={"KHR_lights_punctual": {"light": len(self.lights) - 1}},
            extras={"scene_ir": extras},
            **place,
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


@_node.register
def _(obj: Rectangle, b: _Builder) -> None:
    """The shape's mesh (one quad per check, linear COLOR_0 for checks) under an orthonormal frame node and a
    scale child."""
    mat = obj.material
    m = obj.mesh(1, mat.cells)
    if mat.is_uniform:
        colours = None
    elif mat.is_grey:
        colours = np.repeat(mat.grid.reshape(-1)[m.cells][:, None], 3, axis=1)
    else:  # linear Rec. 709 RGB per cell (float32); the exact values in the material's extras
        cells = np.array([written_rgb(x, True) for row in mat.values for x in row])
        colours = cells[m.cells]
    attrs, idx = b.shape_mesh(m, colours)
    mesh = b.mesh(obj.name, attrs, idx, _material(mat, obj, b.G))
    # Parent: rotation + translation (orthonormal, so every validator decomposes it
    # into TRS); child: the half-edge lengths as an exact scale.
    frame = obj.to_world.copy()
    lu, lv = float(np.linalg.norm(obj.u)), float(np.linalg.norm(obj.v))
    frame[:3, 0] /= lu
    frame[:3, 1] /= lv
    child = len(b.doc.nodes) + 1
    b.node(name=obj.name, matrix=_col_major(frame), children=[child], extras=_object_extras(obj))
    b.node(root=False, name=f"{obj.name}.quads", mesh=mesh, scale=[lu, lv, 1.0])


@_node.register
def _(obj: Sphere, b: _Builder) -> None:
    mesh = b.sphere_mesh(obj, _material(obj.material, obj, b.G))
    t, r = [float(x) for x in obj.center], float(obj.radius)
    b.node(name=obj.name, mesh=mesh, translation=t, scale=[r] * 3, extras=_object_extras(obj))


@_node.register
def _(obj: Disk, b: _Builder) -> None:
    """The unit disk's fan under the disk's ``to_world`` (rotation × scale (r, r, 1) + centre); the exact disk in
    the node's extras."""
    attrs, idx = b.shape_mesh(obj.mesh(*DISK_SEGMENTS))
    mesh = b.mesh(obj.name, attrs, idx, _material(obj.material, obj, b.G))
    extras = _object_extras(obj)
    extras["scene_ir"]["disk"] = {
        "center": [float(x) for x in obj.center],
        "normal": [float(x) for x in obj.normal],
        "radius": float(obj.radius),
    }
    b.node(name=obj.name, mesh=mesh, matrix=_col_major(obj.to_world), extras=extras)


@_light.register
def _(light: SphereLight, b: _Builder) -> None:
    """An emissive sphere plus a KHR_lights_punctual point light of intensity π r² L at its centre."""
    mesh = b.sphere_mesh(light, _emitter_material(b.G, light))
    b.lights.append(_punctual(light.name, "point", light.intensity, {}))
    t, r = [float(x) for x in light.center], float(light.radius)
    b.node(
        name=light.name,
        mesh=mesh,
        translation=t,
        scale=[r] * 3,
        extensions={"KHR_lights_punctual": {"light": len(b.lights) - 1}},
        extras={"scene_ir": {"type": "sphere_light", "role": light.role}},
    )


@_light.register
def _(light: PointLight, b: _Builder) -> None:
    b.punctual(light, "point", light.intensity, translation=[float(x) for x in light.position])


@_light.register
def _(light: DirectionalLight, b: _Builder) -> None:
    b.punctual(light, "directional", light.irradiance, rotation=list(light.rotation_from_minus_z))


def _object_extras(obj: Rectangle | Sphere | Disk) -> dict[str, Any]:
    return {"scene_ir": {"type": obj.type, "role": obj.role}}


def _document_extras(scene: Scene, segments: tuple[int, int]) -> dict[str, Any]:
    """What glTF cannot hold, for the importer and the user: roles, environment, hints, image size, the record."""
    return {
        **format_record(scene),
        "environment": None if scene.environment is None else {"radiance": to_json(scene.environment.radiance)},
        "units": "lengths in scene units (metres); radiance in nits; point-light intensity in candela; "
        "directional-light intensity in lux",
        "approximations": [a.to_json() for a in approximations(scene, segments)],
    }


def to_gltf_document(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> Any:
    """IR -> ``pygltflib.GLTF2`` (pure; its binary blob holds the buffer); a kind glTF has no registration for is
    refused in one line."""
    b = _Builder(segments)
    for obj in scene.shapes:
        _node(obj, b)
    for light in scene.lights:
        _light(light, b)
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
