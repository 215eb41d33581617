"""What a reader hands to the recognition: a format-neutral description of a foreign scene.

A reader (glTF, USD) fills these records from its file and knows nothing of the IR's shapes;
the recognition (:func:`scene_ir.recognize.recognize`) knows nothing of the file formats.

Conventions, for every record here:

* Positions and directions are **world** coordinates of the IR: right-handed, +y up, lengths in
  scene units (metres). The reader applies the node hierarchy, the file's up axis and its unit scale.
* Triangles are counter-clockwise seen from the front (the reader reverses them under a mirroring
  transform).
* Texture coordinates are in *image* convention: (0, 0) is the image's top-left corner, x runs right
  and y runs down, both in [0, 1] across the image (glTF's convention; a USD reader uses (s, 1 − t)).
* Colours are linear. Image texels stay as the file's integer codes, with how to decode them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = [
    "ImportOptions",
    "SourceCamera",
    "SourceLight",
    "SourceMaterial",
    "SourceMesh",
    "SourceScene",
    "Texture",
]

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Texture:
    """A base-colour image as stored: integer ``codes`` of shape (H, W, C), C = 1…4 (alpha ignored).

    ``encoding`` says how codes become linear values: ``"srgb"`` (the sRGB transfer curve, glTF
    base-colour textures, USD ``sourceColorSpace = sRGB``) or ``"linear"`` (code / max). ``nearest``
    is True when the sampler magnifies without interpolation. ``wrap`` is the (x, y) wrap mode.
    """

    name: str
    codes: np.ndarray
    max_code: int = 255
    encoding: Literal["srgb", "linear"] = "srgb"
    nearest: bool = True
    wrap: tuple[str, str] = ("repeat", "repeat")
    #: Linear value = scale · decoded + bias, per channel (USD ``UsdUVTexture`` scale/bias; glTF: 1, 0).
    scale: Vec3 = (1.0, 1.0, 1.0)
    bias: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SourceMaterial:
    """A physically based surface as glTF metallic-roughness or UsdPreviewSurface describe it.

    ``base_color`` is the linear factor (multiplied with the texture and vertex colours).
    ``specular`` is the weight of the dielectric specular layer (glTF ``KHR_materials_specular``
    factor; 1 when absent); ``ior`` its index (glTF default 1.5). ``specular_color`` is set for
    UsdPreviewSurface's specular workflow (``useSpecularWorkflow = 1``): the normal-incidence
    reflectance. ``emission`` is linear emitted radiance (factor × strength). ``unsupported`` lists
    features present in the file that change the look and that the IR has no model for (by name,
    e.g. ``KHR_materials_transmission``).
    """

    name: str
    base_color: Vec3 = (1.0, 1.0, 1.0)
    base_texture: Texture | None = None
    metallic: float = 0.0
    roughness: float = 1.0
    ior: float = 1.5
    specular: float = 1.0
    specular_color: Vec3 | None = None
    emission: Vec3 = (0.0, 0.0, 0.0)
    double_sided: bool = False
    unlit: bool = False
    opacity: float = 1.0
    unsupported: tuple[str, ...] = ()
    #: (what, exact value) pairs that let a file written by scene-ir itself round-trip exactly
    #: (e.g. ("ext_ior", 1.000277), ("plastic", 1.0)); ignored in files that do not carry them.
    exact: tuple[tuple[str, float], ...] = ()
    #: The exact IR colour value (its scene-file record) a scene-ir writer kept beside the file's RGB: of the base
    #: colour (a uniform reflectance) or the emission (``value``), or of every cell of a check grid (``checks``,
    #: rows of records). Used only where the file's RGB is still what that value is written as.
    exact_value: object = None
    exact_checks: object = None


@dataclass(frozen=True)
class SourceMesh:
    """One mesh primitive in world space (see the module docstring).

    ``label`` names it in messages (``node 'floor'``, ``prim </World/floor>``); ``name`` is what the IR
    object will be called. ``positions`` (N, 3) float64, ``triangles`` (M, 3) int, ``uvs`` (N, 2) in
    image convention or None, ``colors`` (N, 3) linear vertex colours or None.
    """

    label: str
    name: str
    positions: np.ndarray
    triangles: np.ndarray
    material: SourceMaterial
    uvs: np.ndarray | None = None
    colors: np.ndarray | None = None
    role: str | None = None
    #: Local-to-world matrix (4×4, float64) of the node or prim holding the mesh, when the reader has one:
    #: a rectangle takes its u axis along the local x axis when no texture orients it, and a tessellated
    #: unit sphere about the local origin takes its centre and radius exactly from the matrix.
    matrix: np.ndarray | None = None
    #: The object type a scene-ir writer tagged it with ("rectangle", "sphere", "sphere_light"), if any: such a
    #: sphere mesh is the exact sphere of its node's matrix, written tessellated for other readers.
    tagged: str | None = None
    #: The positions in the node's own frame (before ``matrix``), when the reader has them: a sphere far from the
    #: origin is fitted there, where float64 still resolves it.
    local: np.ndarray | None = None
    #: Notes of what the reader did to the surface that the user should know (e.g. "subdivision surface
    #: read as its control mesh"); recorded as approximations of this mesh.
    notes: tuple[str, ...] = ()
    #: The exact shape a scene-ir writer kept beside a tessellated one, as the file holds it (for a disk:
    #: ``{"center", "normal", "radius"}`` from the node's ``extras.scene_ir.disk`` or the prim's customData
    #: ``scene_ir:disk``); checked against the mesh before it is used, ignored when malformed.
    exact: dict | None = None


@dataclass(frozen=True)
class SourceLight:
    """A light as the file has it, with its value already in the IR's units.

    ``kind``: ``"point"`` (``value`` = intensity per steradian, like candela, at ``position``),
    ``"directional"`` (``value`` = irradiance, like lux, travelling along ``direction``), ``"sphere"``
    (``value`` = radiance of a sphere of ``radius`` around ``position``) or ``"environment"``
    (``value`` = uniform radiance). ``colour`` is the linear Rec. 709 colour it multiplies. ``exact`` is the exact
    IR value (its scene-file record) a scene-ir writer kept beside value × colour; ``colour_value`` a colour the
    file defines otherwise (USD's colour temperature: a ``Blackbody`` record of luminance 1) that multiplies
    ``value`` instead of ``colour``.
    ``notes`` are approximations the reader made (e.g. a distant light's angular size dropped);
    ``refusal`` is set when the reader found the light cannot be modelled (e.g. a spot light).
    """

    label: str
    name: str
    kind: Literal["point", "directional", "sphere", "environment"]
    value: float
    colour: Vec3 = (1.0, 1.0, 1.0)
    position: Vec3 = (0.0, 0.0, 0.0)
    direction: Vec3 = (0.0, 0.0, -1.0)
    radius: float = 0.0
    role: str | None = None
    notes: tuple[str, ...] = ()
    refusal: str | None = None
    exact: object = None
    colour_value: object = None


@dataclass(frozen=True)
class SourceCamera:
    """A perspective camera: ``matrix`` is camera-to-world (4×4, looks down its −Z, +Y up).

    Give the vertical field of view ``yfov_deg`` and/or the horizontal ``xfov_deg`` (degrees), the
    image ``aspect`` (width / height) if the file has one, and the clipping range (scene units).
    ``shift_x``: the window's horizontal shift (fraction of the width, :attr:`scene_ir.ir.Camera.shift_x`)
    where the format has one (USD's aperture offset), None where it has none (glTF). ``eye``: ``'left'``
    or ``'right'`` for an eye camera of a stereo pair scene-ir wrote (the rig itself is in ``meta``).
    """

    label: str
    matrix: np.ndarray
    yfov_deg: float | None = None
    xfov_deg: float | None = None
    aspect: float | None = None
    near: float | None = None
    far: float | None = None
    refusal: str | None = None
    shift_x: float | None = None
    eye: str | None = None


@dataclass(frozen=True)
class SourceScene:
    """Everything a reader found. ``meta`` is the ``scene_ir`` record of a file scene-ir wrote (roles,
    render hints, image size, environment); empty for other files. ``skipped`` lists (label, reason) of
    content the reader refused itself (unknown prim types, spot lights, …), ``notes`` approximations it made."""

    source: str
    meshes: tuple[SourceMesh, ...] = ()
    lights: tuple[SourceLight, ...] = ()
    cameras: tuple[SourceCamera, ...] = ()
    has_environment_slot: bool = True
    meta: dict = field(default_factory=dict)
    refused: tuple[tuple[str, str], ...] = ()
    notes: tuple[tuple[str, str], ...] = ()
    #: (label, what) facts of the conversion the user should see (up axis, units), and content left out on
    #: purpose (invisible prims, guides) with the reason.
    info: tuple[tuple[str, str], ...] = ()
    ignored: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class ImportOptions:
    """What the user adds on the command line.

    ``environment``: uniform radiance for files that carry none (glTF). ``camera``: an IR camera
    replacing the file's (``--camera-from``, ``--look-from``). ``width``/``height``: image size in
    pixels. ``strict``: refuse any approximation. ``approximate``: map metals and intermediate
    roughness to the nearest IR material instead of refusing. ``roles``: IR name → role. ``light_scale``:
    a factor on every light of the file (Blender's glTF writes candela as 683 × W/sr: 1/683 undoes it).
    """

    environment: float | None = None
    camera: object | None = None
    width: int | None = None
    height: int | None = None
    strict: bool = False
    approximate: bool = False
    roles: tuple[tuple[str, str], ...] = ()
    #: Every light of the file (its emission, intensities, irradiances, radiances and environment) × this.
    light_scale: float = 1.0
