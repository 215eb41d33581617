"""The baked glTF: the core light bake as unlit vertex-coloured meshes any glTF viewer can show."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.bake import MONO
from scene_ir.frame import extent
from scene_ir.ir import Plastic, Scene
from scene_ir.records import Approximation, ApproximationRecord
from scene_ir.shade import plastic_base_factor
from scene_ir.tol import tol
from scene_ir.viewer_contract import (
    VIEWER_CONTRACT_VERSION,
    BakedColour,
    BakedDocumentExtras,
    FaceExtras,
    FaceKind,
)

from .common import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, SPHERE_SEGMENTS
from .container import encode_glb, encode_gltf
from .write import _Builder, camera_approximations

__all__ = ["baked_approximations", "baked_rgb", "colour_entry", "light_rgb_of", "to_gltf_baked", "write_baked"]


def baked_rgb(channels: Any, values: Any) -> np.ndarray:
    """Bake values in linear Rec. 709 RGB: grey (N,) as they are; an RGB bake's (N, 3) as they are; a spectral
    bake's (N, bands) as XYZ from the bands' colour-matching integrals, then RGB by the exact inverse Rec. 709
    matrix (float64; negative where a colour lies outside the gamut)."""
    if channels.grey or channels.model == "rgb":
        return np.asarray(values, dtype=np.float64)
    return channels.to_channels(np.atleast_2d(values), "RGB")[0].T.reshape(*np.shape(values)[:-1], 3)


def light_rgb_of(channels: Any, value: Any) -> float | list[float]:
    """A light value (radiance) as the bake draws it: grey a float; colour its linear Rec. 709 [R, G, B]."""
    if channels.grey:
        return value
    return [float(c) for c in baked_rgb(channels, channels.emission(value))]


def _baked_face(b: _Builder, face: Any, name: str, offset: float = 0.0, channels: Any = None) -> None:
    """One face of the light bake: world-space vertices, linear outgoing radiance as COLOR_0, unlit.

    A plastic face carries its base (:func:`_baked_radiance`) and, in its node's extras, what a
    viewer needs to add the coat's mirror reflection: relative index, centre and radius. A colour bake's
    radiance is linear Rec. 709 RGB (:func:`baked_rgb`): ``_RADIANCE`` is then VEC3.
    """
    G = b.G
    grey = channels is None or channels.grey
    radiance_v = _baked_radiance(face, MONO if grey else channels)
    if grey:
        colour = np.repeat(np.clip(radiance_v, 0.0, 1.0)[:, None], 3, axis=1)
    else:
        radiance_v = baked_rgb(channels, radiance_v)
        colour = np.clip(radiance_v, 0.0, 1.0)
    attrs = {
        "POSITION": b.accessor((face.positions + offset * face.normals).astype(np.float32), "VEC3", ARRAY_BUFFER, True),
        "NORMAL": b.accessor(face.normals.astype(np.float32), "VEC3", ARRAY_BUFFER),
        # glTF vertex colours lie in [0, 1]: what a display shows (white at 1); the exact value rides along
        "COLOR_0": b.accessor(colour.astype(np.float32), "VEC3", ARRAY_BUFFER),
    }
    radiance = b.accessor(radiance_v.astype(np.float32), "SCALAR" if grey else "VEC3", ARRAY_BUFFER)
    idx = b.accessor(face.triangles.reshape(-1).astype(np.uint32), "SCALAR", ELEMENT_ARRAY_BUFFER)
    material = G.Material(
        name=name,
        pbrMetallicRoughness=G.PbrMetallicRoughness(
            baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=0.0, roughnessFactor=1.0
        ),
        extensions={"KHR_materials_unlit": {}},
    )
    mesh = b.mesh(name, attrs, idx, material)
    b.custom_attributes.append((mesh, "_RADIANCE", radiance))
    b.node(name=name, mesh=mesh, extras={"scene_ir": _face_extras(face)})


def _face_extras(face: Any) -> dict[str, Any]:
    """The node's ``extras.scene_ir`` (:class:`scene_ir.viewer_contract.FaceExtras`, checked here): object,
    role and face kind; a plastic face adds the coat's relative index and centre, and a sphere's radius or a
    planar shape's unit normal (scene units)."""
    extras: dict[str, Any] = {"object": face.obj.name, "role": getattr(face.obj, "role", None), "face": face.kind.value}
    if face.kind is FaceKind.PLASTIC:
        obj = face.obj
        extras["plastic"] = {"eta": obj.material.eta, "center": list(obj.center)}
        if obj.plane() is None:  # a sphere: what the viewer's coat shader traces
            extras["plastic"]["radius"] = obj.radius
        else:  # a rectangle or a disk: its plane's normal
            extras["plastic"]["normal"] = [float(x) for x in obj.plane()[1]]
    FaceExtras.model_validate(extras)
    return extras


def _baked_radiance(face: Any, channels: Any = MONO) -> np.ndarray:
    """Per-vertex linear radiance of a baked face; for plastic, the base under the coat before its
    view-dependent factor (1 − F(θ_o)): ρ/(1 − F_dr,int)(1 − F_dr,ext)/η² · E/π (as the preview shades it)."""
    if face.kind is not FaceKind.PLASTIC:
        return face.radiance
    return plastic_base_factor(face.obj.material, channels) * (face.direct + face.environment + face.indirect) / math.pi


def sheet_offset(scene: Scene) -> float:
    """How far each sheet of a two-sided surface is moved along its own normal: ``tol.baked_sheet_offset`` of
    the scene's diagonal (scene units), so front and back never share a plane."""
    return tol.baked_sheet_offset * extent(scene)[1]


#: What a baked export shows, and how it differs from the path-traced reference, registered per kind.
RECORD = ApproximationRecord("the baked glTF export")


def baked_approximations(scene: Scene, bake: Any) -> list[Approximation]:
    """What a baked export shows, and how it differs from the path-traced reference (:data:`RECORD`)."""
    return RECORD(scene, bake) + camera_approximations(scene)


@RECORD.entry()
def _baked(scene: Scene, bake: Any) -> list[Approximation]:
    st = bake.settings
    return [
        Approximation(
            "baked-lighting",
            "lighting (baked)",
            "linear outgoing radiance per vertex (COLOR_0) from the scene-ir light bake, drawn unlit "
            f"(KHR_materials_unlit): direct light with soft shadows ({st.light_samples} points per light), the "
            f"environment where it reaches and diffuse interreflection (radiosity, {st.gather_per_check}x"
            f"{st.gather_per_check} patches per check, final gather at the vertices of cells whose patches "
            f"differ by more than {st.refine:.0%}); {st.subdiv}x{st.subdiv} sub-quads per check",
            "within about 0.5% on most walls of the default room, 1-2.5% low where light is mostly "
            "interreflected, shadow edges blurred over one sub-quad (docs/bench)",
        ),
        Approximation(
            "units",
            "units",
            "vertex colours are scene radiance (the room's luminance scale), linear, clamped to "
            "[0, 1] as glTF requires; the exact float32 radiance is the _RADIANCE vertex attribute",
            "surfaces brighter than 1 (the lamps, walls right next to them) show as white",
        ),
        Approximation(
            "one-sided",
            "one-sided surfaces",
            "their black back faces are left out (back faces culled)",
            "seen from behind they vanish instead of showing black",
        ),
        Approximation(
            "two-sided",
            "two-sided surfaces",
            f"front and back are separate sheets, each moved {sheet_offset(scene):.3g} (scene units) "
            "along its own normal, so that viewers with or without back-face culling see the right side",
            "those surfaces sit that far off their place (1e-4 of the scene's size); a path tracer that "
            "ignores culling (Cycles) no longer z-fights the two sheets",
        ),
        Approximation(
            "metadata",
            "roles, render hints, image size",
            "kept in extras.scene_ir; this file cannot be imported back (import the plain export)",
            "not used by viewers",
        ),
    ]


@RECORD.entry(scene=lambda s: s.colour_model != "mono")
def _colour(scene: Scene, bake: Any) -> list[Approximation]:
    """What the baked glTF does with colour: the bake's channels as linear Rec. 709 RGB per vertex."""
    from scene_ir.bake.bands import worst_error

    ch = bake.channels
    if ch.model == "rgb":
        return [
            Approximation(
                "colour-rgb",
                "colour (RGB scene, baked)",
                "light bake in 3 channels, linear Rec. 709 (a grey light as the equal-energy white's RGB, a grey "
                "reflectance as (v, v, v)); per vertex its R, G, B: COLOR_0 clamped to [0, 1], the exact float32 "
                "RGB in _RADIANCE (VEC3)",
                "exact for the RGB scene as given; light reflected more than once differs from a spectral render "
                "of the spectra the RGB stands for",
            )
        ]
    dxy, dy = worst_error(ch.n)
    return [
        Approximation(
            "colour-bands",
            "colour (spectral scene, baked)",
            f"light bake in {ch.n} equal bands over 360-830 nm; per vertex, X, Y, Z from the colour-matching "
            "functions' integral over each band, then linear Rec. 709 RGB by the exact inverse matrix (float64): "
            "COLOR_0 clamped to [0, 1], the exact float32 RGB (negative outside the gamut) in _RADIANCE (VEC3); "
            "the per-vertex spectrum is not kept",
            f"the bands against the 1 nm integral (24 ColorChecker spectra, 3000 K and D65, one and two "
            f"bounces): (x, y) within {dxy:.5f}, Y within {dy:.3%}; RGB to XYZ adds float32 rounding",
        )
    ]


@RECORD.entry(Plastic)
def _coat(scene: Scene, objs: list[Any], bake: Any) -> list[Approximation]:
    return [
        Approximation(
            "plastic-coat",
            "plastic spheres",
            "only the diffuse base is baked: the coat's mirror reflection depends on the view",
            "the dark spheres show no reflections (the scene-ir preview traces them per pixel)",
        )
    ]


def to_gltf_baked(scene: Scene, bake: Any) -> tuple[dict[str, Any], bytes]:
    """The light bake of ``scene`` as a glTF document (dict) and buffer: what any glTF viewer can show of it.

    A colour bake (``bake.channels``) gives linear Rec. 709 RGB per vertex: COLOR_0 clamped to [0, 1], the exact
    float32 RGB in the VEC3 ``_RADIANCE`` attribute, and ``extras.scene_ir.baked.colour`` saying so.
    """
    b = _Builder(SPHERE_SEGMENTS)
    eps = sheet_offset(scene)
    for face in bake.faces:
        if face.kind is FaceKind.BLACK:
            continue
        sides = bake.faces_of(face.index)  # planar shapes: [front, back]; spheres: [face]
        back = len(sides) == 2 and face is sides[1]
        two = len(sides) == 2 and all(f.kind is not FaceKind.BLACK for f in sides)
        name = f"{face.obj.name}.back" if back else face.obj.name
        _baked_face(b, face, name, eps if two else 0.0, bake.channels)
    b.camera(scene)
    g = b.finish(scene)
    meta = g.extras["scene_ir"]
    meta["baked"] = {
        "settings": asdict(bake.settings),
        "quantity": "outgoing radiance, linear, scene units: exact in the _RADIANCE attribute, "
        "clamped to [0, 1] in COLOR_0",
    }
    if not bake.channels.grey:
        meta["baked"].update(_colour_extras(bake.channels))
        BakedColour.model_validate(meta["baked"]["colour"])
    meta["approximations"] = [a.to_json() for a in baked_approximations(scene, bake)]
    meta["viewer_contract"] = VIEWER_CONTRACT_VERSION
    BakedDocumentExtras.model_validate(meta)
    doc = json.loads(g.to_json())
    for mesh, name, acc in b.custom_attributes:  # application-specific attributes (leading underscore)
        doc["meshes"][mesh]["primitives"][0]["attributes"][name] = acc
    return doc, g.binary_blob() or b""


def _colour_extras(channels: Any) -> dict[str, Any]:
    """What a colour bake's document extras add (:class:`scene_ir.viewer_contract.BakedColour`)."""
    return {
        "quantity": "outgoing radiance, linear Rec. 709 R, G, B, scene units: exact in the _RADIANCE attribute "
        "(VEC3), clamped to [0, 1] in COLOR_0",
        "colour": colour_entry(channels),
    }


def colour_entry(channels: Any) -> dict[str, Any]:
    """What a colour bake's channels are (:class:`scene_ir.viewer_contract.ViewerColour`): the scene's model, the
    bake's channel count, R, G, B in linear Rec. 709, and Y per unit of each (colour-science's matrix)."""
    from scene_ir.colour import rgb_to_xyz

    return {
        "model": channels.model,
        "bake_channels": channels.n,
        "channels": ["R", "G", "B"],
        "space": "linear-rec709",
        "luminance": [float(c) for c in rgb_to_xyz("linear-rec709")[1]],
    }


def write_baked(scene: Scene, path: str | Path, bake: Any) -> list[Approximation]:
    """Write the baked ``.glb`` / ``.gltf`` atomically; returns its approximations record."""
    from scene_ir.outputs import atomic_outputs

    path = Path(path)
    doc, binary = to_gltf_baked(scene, bake)
    data = encode_glb(doc, binary) if path.suffix.lower() == ".glb" else encode_gltf(doc, binary)
    with atomic_outputs() as outs:
        outs.write(path, lambda p: p.write_bytes(data))
    return baked_approximations(scene, bake)
