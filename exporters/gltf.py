"""glTF 2.0 (``.glb`` / ``.gltf``): IR -> document, document -> IR.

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

The document, its buffers, accessors and the GLB container are pygltflib
objects (:func:`to_gltf_document` is the pure IR -> ``pygltflib.GLTF2``
step). What glTF cannot express goes to ``extras.scene_ir`` and is listed in the
document's approximations record (``extras.scene_ir.approximations``),
which the CLI prints.
"""

from __future__ import annotations

import base64
import json
import math
import struct
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.geometry import (
    camera_matrix,
    grid_from_cells,
    grid_quads,
    rect_matrix,
    sphere_tessellation_error,
    unit_sphere,
)
from scene_ir.ir import (
    Camera,
    Diffuse,
    Plastic,
    Rectangle,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    UniformEnvironment,
)
from scene_ir.raycast import clip_range
from scene_ir.sandbox import inside_folder
from scene_ir.scenefile import format_record
from scene_ir.shade import plastic_base_factor
from scene_ir.tol import tol

__all__ = [
    "to_gltf",
    "to_gltf_document",
    "to_gltf_baked",
    "write_baked",
    "from_gltf",
    "write",
    "read",
    "encode_glb",
    "decode",
    "SPHERE_SEGMENTS",
]

#: UV-sphere tessellation (longitude segments, latitude rings) for spheres and lights.
SPHERE_SEGMENTS = (64, 32)

FLOAT, UINT32 = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


# --------------------------------------------------------------------------- geometry


def _snap(x: float) -> float:
    """Clear float noise around zero (|x| < tol.snap_zero -> 0)."""
    return 0.0 if abs(x) < tol.snap_zero else float(x)


def _col_major(m: np.ndarray) -> list[float]:
    return [_snap(x) for x in m.T.reshape(-1)]


# --------------------------------------------------------------------------- approximations


def approximations(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> list[dict[str, str]]:
    """What the glTF file cannot hold exactly, and what was done instead."""
    out: list[dict[str, str]] = []
    if any(
        isinstance(s, Rectangle) and not s.material.is_uniform for s in scene.shapes if isinstance(s.material, Diffuse)
    ):
        out.append(
            {
                "item": "check grids",
                "approximation": "linear reflectances as float32 COLOR_0 (one quad per check)",
                "error": "float32 rounding, relative error < 6e-8",
            }
        )
    if any(isinstance(o, (Sphere, SphereLight)) for o in scene.objects):
        err = sphere_tessellation_error(*segments)
        out.append(
            {
                "item": "spheres",
                "approximation": f"UV sphere mesh, {segments[0]}x{segments[1]} segments; "
                "centre and radius exact in node translation/scale",
                "error": f"surface up to {err:.3%} of the radius inside the true sphere",
            }
        )
    if scene.lights:
        out.append(
            {
                "item": "sphere lights",
                "approximation": "emissive sphere (emissiveStrength = radiance, nits) plus "
                "a KHR_lights_punctual point light of intensity pi*r^2*L (candela) at the centre",
                "error": "exact at distances where the whole sphere is visible; viewers cast no shadows unless "
                "enabled, so lights hidden behind walls may light through them",
            }
        )
        out.append(
            {
                "item": "light units",
                "approximation": "the scene's radiance units are written 1:1 as glTF's: emissiveStrength in nits, "
                "point-light intensity in candela (pi*r^2*L); no 683 lm/W conversion is implied",
                "error": "a reader that converts candela to watts (Blender's glTF importer in its default "
                "'Standard' lighting mode) makes the point lights about 683x dimmer than the emissive spheres; "
                "import without that conversion (Blender: lighting mode 'Unitless' or 'Raw') or drop the point "
                "lights and path-trace the emissive spheres",
            }
        )
    if scene.environment is not None:
        out.append(
            {
                "item": "environment",
                "approximation": "glTF has no ambient or environment light: uniform radiance "
                f"{scene.environment.radiance} kept in extras.scene_ir.environment only",
                "error": "viewers show no ambient light",
            }
        )
    if any(isinstance(getattr(s, "material", None), Plastic) for s in scene.shapes):
        out.append(
            {
                "item": "plastic",
                "approximation": "metallic 0, roughness 0, KHR_materials_ior = int_ior/ext_ior; ext_ior in extras",
                "error": "viewers' dielectric model (GGX at roughness 0) instead of Mitsuba's plastic",
            }
        )
    if any(isinstance(getattr(s, "material", None), Diffuse) and not s.material.two_sided for s in scene.shapes):
        out.append(
            {
                "item": "one-sided surfaces",
                "approximation": "doubleSided false: back faces are culled",
                "error": "seen from behind they vanish in rasterizers instead of showing black; path tracers that "
                "ignore doubleSided (Blender Cycles) shade the back like the front, e.g. the back of the standard "
                "patch white instead of black",
            }
        )
    out.append(
        {
            "item": "diffuse surfaces",
            "approximation": "metallic 0, roughness 1, KHR_materials_specular specularFactor 0",
            "error": "viewers without that extension add about 4% specular",
        }
    )
    out.append(
        {
            "item": "roles, render hints, image size, camera target distance",
            "approximation": "kept in extras.scene_ir",
            "error": "not used by viewers",
        }
    )
    return out


# --------------------------------------------------------------------------- export


def _gltf():
    try:
        import pygltflib
    except ImportError:  # pragma: no cover
        raise SceneError("glTF", "pygltflib is not installed; run: pip install pygltflib") from None
    return pygltflib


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

    def light(self, light: SphereLight) -> None:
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
        self.node(name="camera", camera=0, matrix=_col_major(camera_matrix(cam)))

    def baked_face(self, face: Any, name: str) -> None:
        """One face of the light bake: world-space vertices, linear outgoing radiance as COLOR_0, unlit.

        A plastic face carries its base (:func:`_baked_radiance`) and, in its node's extras, what a
        viewer needs to add the coat's mirror reflection: relative index, centre and radius.
        """
        G = self.G
        radiance_v = _baked_radiance(face)
        attrs = {
            "POSITION": self.accessor(face.positions.astype(np.float32), "VEC3", ARRAY_BUFFER, True),
            "NORMAL": self.accessor(face.normals.astype(np.float32), "VEC3", ARRAY_BUFFER),
            # glTF vertex colours lie in [0, 1]: what a display shows (white at 1); the exact value rides along
            "COLOR_0": self.accessor(
                np.repeat(np.clip(radiance_v, 0.0, 1.0)[:, None], 3, axis=1).astype(np.float32), "VEC3", ARRAY_BUFFER
            ),
        }
        radiance = self.accessor(radiance_v.astype(np.float32), "SCALAR", ARRAY_BUFFER)
        idx = self.accessor(face.triangles.reshape(-1).astype(np.uint32), "SCALAR", ELEMENT_ARRAY_BUFFER)
        material = G.Material(
            name=name,
            pbrMetallicRoughness=G.PbrMetallicRoughness(
                baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
            ),
            extensions={"KHR_materials_unlit": {}},
        )
        mesh = self.mesh(name, attrs, idx, material)
        self.custom_attributes.append((mesh, "_RADIANCE", radiance))
        extras: dict[str, Any] = {"object": face.obj.name, "role": getattr(face.obj, "role", None), "face": face.kind}
        if face.kind == "plastic":
            obj = face.obj
            extras["plastic"] = {"eta": obj.material.eta, "center": list(obj.center), "radius": obj.radius}
        self.node(name=name, mesh=mesh, extras={"scene_ir": extras})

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


def _baked_radiance(face: Any) -> np.ndarray:
    """Per-vertex linear radiance of a baked face; for plastic, the base under the coat before its
    view-dependent factor (1 − F(θ_o)): ρ/(1 − F_dr,int)(1 − F_dr,ext)/η² · E/π (as the preview shades it)."""
    if face.kind != "plastic":
        return face.radiance
    return plastic_base_factor(face.obj.material) * (face.direct + face.environment + face.indirect) / math.pi


def _object_extras(obj: Rectangle | Sphere) -> dict[str, Any]:
    return {"scene_ir": {"type": obj.type, "role": obj.role}}


def _document_extras(scene: Scene, segments: tuple[int, int]) -> dict[str, Any]:
    """What glTF cannot hold, for the importer and the user: roles, environment, hints, image size, the record."""
    return {
        **format_record(scene),
        "environment": None if scene.environment is None else {"radiance": scene.environment.radiance},
        "units": "lengths in scene units (metres); radiance in nits; point-light intensity in candela",
        "approximations": approximations(scene, segments),
    }


def to_gltf_document(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> Any:
    """IR -> ``pygltflib.GLTF2`` (pure; its binary blob holds the buffer)."""
    b = _Builder(segments)
    for obj in scene.shapes:
        if isinstance(obj, Rectangle):
            b.rectangle(obj)
        else:
            b.sphere(obj)
    for light in scene.lights:
        b.light(light)
    b.camera(scene)
    return b.finish(scene)


def to_gltf(scene: Scene, segments: tuple[int, int] = SPHERE_SEGMENTS) -> tuple[dict[str, Any], bytes]:
    """The glTF document as a JSON-ready dict (without the buffer's ``uri``) and its binary buffer."""
    g = to_gltf_document(scene, segments)
    return json.loads(g.to_json()), g.binary_blob() or b""


def baked_approximations(scene: Scene, bake: Any) -> list[dict[str, str]]:
    """What a baked export shows, and how it differs from the path-traced reference."""
    st = bake.settings
    out = [
        {
            "item": "lighting (baked)",
            "approximation": "linear outgoing radiance per vertex (COLOR_0) from the scene-ir light bake, drawn unlit "
            f"(KHR_materials_unlit): direct light with soft shadows ({st.light_samples} points per light), the "
            f"environment where it reaches and diffuse interreflection (radiosity, {st.gather_per_check}x"
            f"{st.gather_per_check} patches per check, final gather at the vertices of cells whose patches "
            f"differ by more than {st.refine:.0%}); {st.subdiv}x{st.subdiv} sub-quads per check",
            "error": "within about 0.5% on most walls of the default room, 1-2.5% low where light is mostly "
            "interreflected, shadow edges blurred over one sub-quad (docs/bench)",
        },
        {
            "item": "units",
            "approximation": "vertex colours are scene radiance (the room's luminance scale), linear, clamped to "
            "[0, 1] as glTF requires; the exact float32 radiance is the _RADIANCE vertex attribute",
            "error": "surfaces brighter than 1 (the lamps, walls right next to them) show as white",
        },
        {
            "item": "one-sided surfaces",
            "approximation": "their black back faces are left out (back faces culled)",
            "error": "seen from behind they vanish instead of showing black",
        },
        {
            "item": "roles, render hints, image size",
            "approximation": "kept in extras.scene_ir; this file cannot be imported back (import the plain export)",
            "error": "not used by viewers",
        },
    ]
    if any(isinstance(getattr(o, "material", None), Plastic) for o in scene.shapes):
        out.append(
            {
                "item": "plastic spheres",
                "approximation": "only the diffuse base is baked: the coat's mirror reflection depends on the view",
                "error": "the dark spheres show no reflections (the scene-ir preview traces them per pixel)",
            }
        )
    return out


def to_gltf_baked(scene: Scene, bake: Any) -> tuple[dict[str, Any], bytes]:
    """The light bake of ``scene`` as a glTF document (dict) and buffer: what any glTF viewer can show of it."""
    b = _Builder(SPHERE_SEGMENTS)
    for face in bake.faces:
        if face.kind == "black":
            continue
        back = isinstance(face.obj, Rectangle) and face is bake.faces_of(face.index)[1]
        b.baked_face(face, f"{face.obj.name}.back" if back else face.obj.name)
    b.camera(scene)
    g = b.finish(scene)
    meta = g.extras["scene_ir"]
    meta["baked"] = {
        "settings": asdict(bake.settings),
        "quantity": "outgoing radiance, linear, scene units: exact in the _RADIANCE attribute, "
        "clamped to [0, 1] in COLOR_0",
    }
    meta["approximations"] = baked_approximations(scene, bake)
    doc = json.loads(g.to_json())
    for mesh, name, acc in b.custom_attributes:  # application-specific attributes (leading underscore)
        doc["meshes"][mesh]["primitives"][0]["attributes"][name] = acc
    return doc, g.binary_blob() or b""


def write_baked(scene: Scene, path: str | Path, bake: Any) -> list[dict[str, str]]:
    """Write the baked ``.glb`` / ``.gltf`` atomically; returns its approximations record."""
    from scene_ir.outputs import atomic_outputs

    path = Path(path)
    doc, binary = to_gltf_baked(scene, bake)
    data = encode_glb(doc, binary) if path.suffix.lower() == ".glb" else encode_gltf(doc, binary)
    with atomic_outputs() as outs:
        outs.write(path, lambda p: p.write_bytes(data))
    return doc["extras"]["scene_ir"]["approximations"]


def encode_glb(doc: dict[str, Any], binary: bytes) -> bytes:
    """Pack a document and its buffer as GLB bytes (pygltflib's container writer)."""
    if not binary:
        # A scene with no shapes or lights has no buffer; pygltflib would still write an empty
        # BIN chunk and a zero-length buffer, which glTF forbids: pack the JSON chunk alone.
        js = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
        js += b" " * (-len(js) % 4)
        return struct.pack("<4sII", b"glTF", 2, 20 + len(js)) + struct.pack("<I4s", len(js), b"JSON") + js
    G = _gltf()
    g = G.GLTF2().from_dict(json.loads(json.dumps(doc)))
    g.set_binary_blob(binary)
    return b"".join(g.save_to_bytes())


def encode_gltf(doc: dict[str, Any], binary: bytes) -> bytes:
    """A self-contained ``.gltf``: JSON with the buffer as a base64 data URI."""
    d = json.loads(json.dumps(doc))
    if binary:
        d["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
    return (json.dumps(d, indent=1, allow_nan=False) + "\n").encode()


def write(scene: Scene, path: str | Path) -> list[dict[str, str]]:
    """Write ``.glb`` or ``.gltf`` (by extension) atomically; returns the approximations record."""
    from scene_ir.outputs import atomic_outputs

    path = Path(path)
    doc, binary = to_gltf(scene)
    data = encode_glb(doc, binary) if path.suffix.lower() == ".glb" else encode_gltf(doc, binary)
    with atomic_outputs() as outs:
        outs.write(path, lambda p: p.write_bytes(data))
    return doc["extras"]["scene_ir"]["approximations"]


# --------------------------------------------------------------------------- import


def decode(data: bytes, source: str = "glTF", base_dir: Path | None = None) -> tuple[dict[str, Any], bytes]:
    """Parse GLB or glTF bytes into (document, buffer 0 bytes)."""
    try:
        if data[:4] == b"glTF":
            _, version, _ = struct.unpack_from("<4sII", data, 0)
            if version != 2:
                raise SceneError(source, f"GLB version {version}; only glTF 2.0 is read")
            g = _gltf().GLTF2.load_from_bytes(data)
            doc, binary = json.loads(g.to_json()), g.binary_blob() or b""
        else:
            doc = json.loads(data)
            binary = b""
            _check_uris(doc, base_dir or Path("."), source)
            uri = (doc.get("buffers") or [{}])[0].get("uri", "")
            if uri.startswith("data:"):
                binary = base64.b64decode(uri.split(",", 1)[1])
            elif uri:
                binary = inside_folder(uri, base_dir or Path("."), source).read_bytes()
    except SceneError:
        raise
    except (
        ValueError,
        struct.error,
        IndexError,
        KeyError,
        OSError,
        UnicodeDecodeError,
        TypeError,
        AttributeError,
    ) as exc:
        raise SceneError(source, f"not a readable glTF 2.0 file ({type(exc).__name__}: {exc})") from None
    if not isinstance(doc, dict) or doc.get("asset", {}).get("version") != "2.0":
        raise SceneError(source, "not a glTF 2.0 document (asset.version is not '2.0')")
    return doc, binary


def _check_uris(doc: Any, folder: Path, source: str) -> None:
    """Every buffer and image URI is a data URI or a file beside the document (see :mod:`scene_ir.sandbox`)."""
    if not isinstance(doc, dict):
        return
    for key in ("buffers", "images"):
        for i, item in enumerate(doc.get(key) or []):
            uri = item.get("uri") if isinstance(item, dict) else None
            if isinstance(uri, str) and uri and not uri.startswith("data:"):
                inside_folder(uri, folder, f"{source}: {key}[{i}].uri")


def _accessor(doc: dict[str, Any], binary: bytes, index: int) -> np.ndarray:
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc["type"]]
    dtype = {FLOAT: np.float32, UINT32: np.uint32, 5123: np.uint16, 5121: np.uint8}[acc["componentType"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    arr = np.frombuffer(binary, dtype=dtype, count=acc["count"] * n, offset=start)
    return arr.reshape(acc["count"], n) if n > 1 else arr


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
    pos = _accessor(doc, binary, prim["attributes"]["POSITION"]).astype(np.float64)
    col = _accessor(doc, binary, prim["attributes"]["COLOR_0"]).astype(np.float64)
    tri = _accessor(doc, binary, prim["indices"]).reshape(-1, 3)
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
    pos = _accessor(doc, binary, prim["attributes"]["POSITION"])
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
