"""The viewer's contract: what ``viewer.json`` and a baked glTF's ``extras`` hold for the three.js page.

Three parties read or write these: :func:`exporters.gltf.to_gltf_baked` (the glb's extras),
``scene_ir_app.view`` (the page's ``viewer.json``) and ``scene_ir_app/viewer/contract.js`` (the page, which
checks both before it uses them). The models here are the one definition; :func:`contract_schema` is
their JSON schema, written beside every site as :data:`SCHEMA_FILE`, and the page validates against that
file. Change a field: bump :data:`VIEWER_CONTRACT_VERSION` and ``CONTRACT_VERSION`` in ``contract.js``
(tests/test_viewer_contract.py checks they agree).

Units: lengths in scene units, radiance in the scene's radiance units, angles nowhere (the page gets
clip planes and window shifts, not fields of view).

Colour scenes add to version 1, and grey files are exactly as they were: a colour ``viewer.json`` has a
``colour`` entry (:class:`ViewerColour`) and its lamps' radiance and the environment are linear Rec. 709
[R, G, B] instead of numbers; a colour bake's ``extras.scene_ir.baked`` has a ``colour`` entry
(:class:`BakedColour`) and its ``_RADIANCE`` attribute is VEC3 (R, G, B) instead of SCALAR.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, SerializerFunctionWrapHandler, model_serializer, model_validator

from .bake.faces import FaceKind

__all__ = [
    "MODE_NAMES",
    "SCHEMA_FILE",
    "VIEWER_CONTRACT_VERSION",
    "BakedColour",
    "BakedDocumentExtras",
    "FaceExtras",
    "FaceKind",
    "ViewerColour",
    "ViewerConfig",
    "contract_schema",
]

#: The contract's version: ``viewer.json``'s ``contract_version`` and the baked glb's
#: ``extras.scene_ir.viewer_contract``. The page refuses any other.
VIEWER_CONTRACT_VERSION = 1
#: The schema's file name in a site (beside ``viewer.json``).
SCHEMA_FILE = "viewer-contract.schema.json"
#: The page's display modes (see ``scene_ir_app.view.MODES``).
Mode = Literal["mono", "left", "right", "side-by-side", "cross-eyed", "anaglyph"]
MODE_NAMES: tuple[str, ...] = Mode.__args__  # type: ignore[attr-defined]
Vec3 = tuple[float, float, float]
#: A radiance: a number (grey scene) or linear Rec. 709 [R, G, B] (colour scene).
Radiance = float | Vec3


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ViewGeometry(_Strict):
    """One view's camera relative to the head camera: offset along its right axis (scene units), window
    shift (fraction of the width) and the IR's clip planes for it (scene units)."""

    offset: float
    shift_x: float
    near: float
    far: float


class Lamp(_Strict):
    """A sphere light the mirror spheres trace exactly: centre, radius (scene units) and radiance (a number, or
    linear Rec. 709 [R, G, B] in a colour scene)."""

    center: Vec3
    radius: float = Field(ge=0)
    radiance: Radiance


class Reflected(_Strict):
    """The second baked room of a scene with reflected lighting."""

    glb: str
    name: str
    objects: list[str]
    lamps: list[Lamp]


class ReferenceFiles(_Strict):
    """One view's reference: raw little-endian float32 files (row 0 at the top) of luminance and 1 SE."""

    luminance: str
    stderr: str


class Reference(_Strict):
    """The reference images given with ``--ref``, per view (``mono``, or ``left`` and ``right``)."""

    name: str
    views: dict[str, ReferenceFiles]


class ApproximationEntry(_Strict):
    """One entry of the approximations record, as :meth:`scene_ir.records.Approximation.to_json` writes it."""

    item: str
    approximation: str
    error: str | None = None  # left out of the JSON when None

    @model_serializer(mode="wrap")
    def _drop_no_error(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        out = handler(self)
        if out.get("error") is None:
            out.pop("error", None)
        return out


class ViewerColour(_Strict):
    """A colour scene's ``viewer.json`` entry: the page draws, reads out and snapshots these channels (linear,
    scene units) and shows them on the canvas as display sRGB. ``model`` is the scene's colour model, and
    ``bake_channels`` how many channels its bake solved (3 for RGB, the bands of a spectral scene), ``luminance``
    Y per unit of R, G and B (the Y row of colour-science's Rec. 709 matrix, ``scene_ir.colour.rgb_to_xyz``)."""

    model: Literal["rgb", "spectral"]
    bake_channels: int = Field(gt=0)
    channels: tuple[Literal["R"], Literal["G"], Literal["B"]]
    space: Literal["linear-rec709"]
    luminance: Vec3


class BakedColour(ViewerColour):
    """A colour bake's ``extras.scene_ir.baked.colour``: what the VEC3 ``_RADIANCE`` attribute holds."""


class ViewerConfig(_Strict):
    """``viewer.json``: everything the page is told besides the glb (sizes in pixels, lengths in scene units)."""

    contract_version: Literal[VIEWER_CONTRACT_VERSION]
    glb: str
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    camera_target: Vec3
    cube_size: int = Field(gt=0)  # texels per cube-map face
    bounces: int = Field(ge=0)  # mirror bounces between spheres
    environment: Radiance  # uniform environment radiance (0: none)
    views: dict[str, ViewGeometry]
    snapshot_views: list[str]
    modes: list[Mode]
    default_mode: Mode
    lamps: list[Lamp]
    reflected: Reflected | None
    approximations: list[ApproximationEntry]
    reference: Reference | None
    colour: ViewerColour | None = None  # colour scenes only: left out of the file for grey ones

    @model_serializer(mode="wrap")
    def _drop_grey(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        out = handler(self)
        if out.get("colour") is None:
            out.pop("colour", None)
        return out


class PlasticExtras(_Strict):
    """A plastic face's coat: relative index and centre, and a sphere's ``radius`` or a planar shape's unit
    ``normal`` (scene units; exactly one). The page draws the coat of spheres only: ``scene-ir site`` and
    ``view`` refuse planar plastic shapes in one line before a page is made."""

    eta: float = Field(gt=0)
    center: Vec3
    radius: float | None = Field(None, gt=0)
    normal: Vec3 | None = None

    @model_validator(mode="after")
    def _one_of(self) -> PlasticExtras:
        if (self.radius is None) == (self.normal is None):
            raise ValueError("give exactly one of 'radius' (a sphere) or 'normal' (a planar shape)")
        return self


class FaceExtras(_Strict):
    """A baked mesh node's ``extras.scene_ir``: its object, role and :class:`FaceKind` (plastic: the coat)."""

    object: str
    role: str | None = None  # left out of the file when None (glTF writers drop null values)
    face: FaceKind
    plastic: PlasticExtras | None = None


class BakedDocumentExtras(BaseModel):
    """The baked document's ``extras.scene_ir``: the contract version, the bake and the approximations
    record (the plain export's other keys ride along unchecked)."""

    model_config = ConfigDict(extra="allow", frozen=True)

    viewer_contract: Literal[VIEWER_CONTRACT_VERSION]
    baked: dict[str, Any]
    approximations: list[ApproximationEntry]


def contract_schema() -> dict[str, Any]:
    """The JSON schema (draft 2020-12) of the contract: ``$defs`` holds every model, and ``properties``
    names the three documents: ``config`` (viewer.json), ``face_extras`` (each baked mesh node's
    ``extras.scene_ir``) and ``document_extras`` (the baked document's ``extras.scene_ir``)."""
    from pydantic.json_schema import models_json_schema

    roots = {"config": ViewerConfig, "face_extras": FaceExtras, "document_extras": BakedDocumentExtras}
    refs, top = models_json_schema([(m, "validation") for m in roots.values()], ref_template="#/$defs/{model}")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "scene-ir viewer contract",
        "contract_version": VIEWER_CONTRACT_VERSION,
        "type": "object",
        "properties": {k: refs[(m, "validation")] for k, m in roots.items()},
        "$defs": top["$defs"],
    }
