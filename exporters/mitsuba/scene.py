"""IR -> Mitsuba scene dict (plain data), and loading that dict into Mitsuba.

:func:`to_mitsuba_dict` is a pure function of the IR and the options: it
imports no renderer and returns the dict ``mitsuba.load_dict`` takes, with
plain data where Mitsuba wants its own objects:

* a ``to_world`` is ``{"matrix": 4×4 nested lists}`` or ``{"look_at": {"origin", "target", "up"}}``;
* a ``bitmap`` texture's ``bitmap`` is a numpy array (rows, cols) or (rows, cols, 1): one channel ``Y``.

:func:`load` (and :func:`to_live`, used by the XML writer) turn those into
``mi.ScalarTransform4f`` and ``mi.Bitmap`` of the active variant.

Lights: a sphere light is an emitting ``sphere`` (``area`` emitter, black
diffuse BSDF); a point light is Mitsuba's ``point`` emitter (``position``,
``intensity``: radiant intensity, W/sr up to the scene's scale); a directional
light is Mitsuba's ``directional`` emitter (``direction``, ``irradiance``).
Neither of the last two has a surface, as in the IR.

A scene with reflected lighting (:class:`scene_ir.ir.ReflectedLighting`) gets the ``stimuluspath``
integrator (:mod:`.stimulus`) with the reflected scene nested in it as plain data (its shapes and
lights, no sensor): the one estimator that renders it exactly. Other integrators refuse such a scene.

Check grids reach Mitsuba exactly: the (rows, cols) array itself, as a
``bitmap`` texture with nearest filtering and ``raw`` (no gamma), mapped with
the rectangle's uv — never an upsampled image. Mitsuba stores it as float32,
its working precision.

Colour: the dict is for the kind of variant that renders (mono, rgb or spectral: :mod:`.spectra`, from the
options' variant, or for ``auto`` the kind the scene and its channels need); every value goes through that
kind's function of :data:`.spectra.VALUE`, and the film records what :class:`.channels.ChannelPlan` says. A grey
scene's dict is the one it always had.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from scene_ir.colour import luminance
from scene_ir.errors import SceneError
from scene_ir.frame import extent as scene_extent
from scene_ir.ir import Diffuse, DirectionalLight, Disk, Plastic, PointLight, Rectangle, Scene, Sphere, SphereLight
from scene_ir.kinds import dispatch
from scene_ir.views import reflected_scene

from .channels import ChannelPlan, channel_plan
from .options import MitsubaOptions
from .spectra import VALUE, grid_texture, light_values
from .variant import import_mitsuba

__all__ = ["NEAR_CLIP", "STIMULUS_INTEGRATOR", "integrator_for", "to_mitsuba_dict", "load", "to_live", "lamp_power"]

#: Our Python/Dr.Jit path tracer (:mod:`.stimulus`): the comparison response and reflected lighting.
STIMULUS_INTEGRATOR = "stimuluspath"
#: Our Python/Dr.Jit integrators: plugin name -> the module of this package that registers it.
PYTHON_INTEGRATORS = {STIMULUS_INTEGRATOR: "stimulus", "guidedpath": "guided"}
#: Integrators whose estimate is ``path``'s, so a reflected-lighting scene may ask for them by name.
_PATH_LIKE = ("path", STIMULUS_INTEGRATOR)

#: Near clip of the perspective sensor (scene units).
NEAR_CLIP = 1e-3

Light = SphereLight | PointLight | DirectionalLight


def to_mitsuba_dict(
    scene: Scene,
    options: MitsubaOptions | None = None,
    *,
    spp: int | None = None,
    textures: dict[str, str] | None = None,
    **overrides: Any,
) -> dict[str, Any]:
    """The Mitsuba scene dict for ``scene``, as plain data (see the module docstring).

    Parameters
    ----------
    scene
        The scene.
    options
        How to render (:class:`MitsubaOptions`; default: the reference's
        defaults). ``variant`` and ``threads`` do not enter the dict.
    spp
        Samples per pixel of the sampler (default: the scene's render hint).
    textures
        Rectangle name -> file path for check grids (used by
        :func:`exporters.mitsuba.write_xml`); absent names get in-memory arrays.
    **overrides
        Fields of :class:`MitsubaOptions` to change, e.g. ``rfilter="box"``,
        ``light_weights="power"``, ``integrator="prb"``.
    """
    opts = (options or MitsubaOptions()).overridden(**overrides)
    plan = channel_plan(scene, opts.variant, opts.channels)
    hints = scene.render
    d: dict[str, Any] = {
        "type": "scene",
        "integrator": {
            "type": opts.integrator,
            "max_depth": int(hints.max_depth if opts.max_depth is None else opts.max_depth),
            "rr_depth": int(opts.rr_depth),
            **dict(opts.integrator_props),
        },
        "sensor": _sensor(scene, opts, int(hints.spp if spp is None else spp), plan),
    }
    d.update(_emitters_and_shapes(scene, opts, textures or {}, plan.kind))
    if scene.reflected_lighting is not None:
        d["integrator"].update(_reflected_props(scene, opts, textures or {}, plan.kind))
    if not plan.plain and d["integrator"]["type"] == STIMULUS_INTEGRATOR:
        d["integrator"]["colour"] = True  # return the path's spectrum, not its luminance
    return d


def _sensor(scene: Scene, opts: MitsubaOptions, spp: int, plan: ChannelPlan) -> dict[str, Any]:
    """The perspective sensor of the scene's camera, with its film and sampler."""
    cam = scene.camera
    sensor: dict[str, Any] = {
        "type": "perspective",
        "fov": float(cam.fov_deg),
        "fov_axis": cam.fov_axis,
        "near_clip": NEAR_CLIP,
        "to_world": {
            "look_at": {
                "origin": [float(x) for x in cam.origin],
                "target": [float(x) for x in cam.target],
                "up": [float(x) for x in cam.up],
            }
        },
        "film": plan.film(cam.width, cam.height, opts.rfilter),
        "sampler": {"type": opts.sampler, "sample_count": spp},
    }
    if cam.shift_x != 0.0:  # an off-axis eye: the same fraction of the film width (left out when 0)
        sensor["principal_point_offset_x"] = float(cam.shift_x)
    return sensor


def _emitters_and_shapes(scene: Scene, opts: MitsubaOptions, textures: dict[str, str], kind: str) -> dict[str, Any]:
    """The environment, shapes and lights of the scene dict (keys: Mitsuba ids), values for a ``kind`` variant."""
    d: dict[str, Any] = {}
    light_value = light_values(kind, scene.colour_model)
    if scene.environment is not None:
        d["environment"] = {
            "type": "constant",
            "radiance": light_value(scene.environment.radiance),
            # weight 0 needs another emitter to sample (Mitsuba refuses a scene with no emitter mass)
            "sampling_weight": float(opts.env_sampling_weight)
            if any(lamp_power(scene, lt) > 0 for lt in scene.lights)
            else 1.0,
        }
    for obj in scene.shapes:
        d[obj.name] = _shape_entry(obj, textures.get(obj.name), kind)
    powers = [lamp_power(scene, lt) for lt in scene.lights]
    top = max(powers, default=0.0)
    for light, power in zip(scene.lights, powers, strict=True):
        weight = power / top if opts.light_weights == "power" and top > 0 else None
        d[light.name] = _light_entry(light, weight, light_value)
    return d


def integrator_for(scene: Scene, options: MitsubaOptions) -> MitsubaOptions:
    """``options`` with the integrator that renders ``scene``: ``path`` becomes ``stimuluspath`` for a scene with
    reflected lighting (the same estimator, exact for it); anything else is kept as asked."""
    if scene.reflected_lighting is not None and options.integrator == "path":
        return options.overridden(integrator=STIMULUS_INTEGRATOR)
    return options


def _reflected_props(scene: Scene, opts: MitsubaOptions, textures: dict[str, str], kind: str) -> dict[str, Any]:
    """``stimuluspath``'s properties for the scene's reflected lighting: the nested scene and the reflectors."""
    alt = scene.reflected_lighting
    if opts.integrator not in _PATH_LIKE:
        raise SceneError(
            alt.label, f"is rendered by the {STIMULUS_INTEGRATOR} integrator only (asked for {opts.integrator!r})"
        )
    rscene = reflected_scene(scene)
    if rscene.environment is None and not any(lamp_power(rscene, lt) > 0 for lt in rscene.lights):
        raise SceneError(alt.label, "has no light: give it lights or an environment")
    return {
        "type": STIMULUS_INTEGRATOR,
        "reflected": {"type": "scene", **_emitters_and_shapes(rscene, opts, textures, kind)},
        "reflectors": ",".join(alt.objects),
    }


#: The tier's name in refusals.
TIER = "the Mitsuba reference"
_bsdf = dispatch(TIER, owner=1)
_shape_geometry = dispatch(TIER)
_light_object = dispatch(TIER)
_lamp_power = dispatch(TIER)


@_bsdf.register
def _(mat: Plastic, obj: Any, texture: str | None, kind: str) -> dict[str, Any]:
    return {
        "type": "plastic",
        "diffuse_reflectance": VALUE[kind](mat.diffuse_reflectance),
        "int_ior": float(mat.int_ior),
        "ext_ior": float(mat.ext_ior),
    }


@_bsdf.register
def _(mat: Diffuse, obj: Any, texture: str | None, kind: str) -> dict[str, Any]:
    if mat.is_uniform:
        refl: Any = VALUE[kind](mat.reflectance)
    elif texture is not None:  # the XML writer's file of a grey grid
        refl = {"type": "bitmap", "filter_type": "nearest", "wrap_mode": "clamp", "raw": True, "filename": texture}
    else:
        refl = grid_texture(mat, kind)  # row 0 at the rectangle's −v edge, as in the IR: no flip
    d = {"type": "diffuse", "reflectance": refl}
    return {"type": "twosided", "bsdf": d} if mat.two_sided else d


@_shape_geometry.register
def _(obj: Rectangle) -> dict[str, Any]:
    # Mitsuba's rectangle is [−1, 1]² in z=0 with normal +z: the shape's own local frame
    return {"type": "rectangle", "to_world": {"matrix": obj.to_world.tolist()}}


@_shape_geometry.register
def _(obj: Sphere) -> dict[str, Any]:
    return {"type": "sphere", "center": [float(x) for x in obj.center], "radius": float(obj.radius)}


@_shape_geometry.register
def _(obj: Disk) -> dict[str, Any]:
    # Mitsuba's disk is the unit disk in z=0 with normal +z: the shape's own local frame
    return {"type": "disk", "to_world": {"matrix": obj.to_world.tolist()}}


def _shape_entry(obj: Rectangle | Sphere | Disk, texture: str | None = None, kind: str = "mono") -> dict[str, Any]:
    """The Mitsuba shape of a shape, with its BSDF. ``texture``: file of the check grid (None: the array itself);
    ``kind``: the variant kind its values are for."""
    entry = _shape_geometry(obj)
    entry["bsdf"] = _bsdf(obj.material, obj, texture, kind)
    return entry


def _light_entry(light: Light, weight: float | None, value: Callable[[Any], dict] = VALUE["mono"]) -> dict[str, Any]:
    """The Mitsuba object of one light; ``weight``: its emitter's sampling weight (None: Mitsuba's default 1);
    ``value``: its colour value's Mitsuba spectrum (:func:`.spectra.light_values`)."""
    out = _light_object(light, value)
    if weight is not None:
        out.get("emitter", out)["sampling_weight"] = float(weight)  # a sphere light's emitter is nested
    return out


@_light_object.register
def _(light: SphereLight, value: Callable[[Any], dict]) -> dict[str, Any]:
    """An emitting black sphere."""
    return {
        "type": "sphere",
        "center": [float(x) for x in light.center],
        "radius": float(light.radius),
        "emitter": {"type": "area", "radiance": value(light.radiance)},
        "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}},
    }


@_light_object.register
def _(light: PointLight, value: Callable[[Any], dict]) -> dict[str, Any]:
    return {
        "type": "point",
        "position": [float(x) for x in light.position],
        "intensity": value(light.intensity),
    }


@_light_object.register
def _(light: DirectionalLight, value: Callable[[Any], dict]) -> dict[str, Any]:
    return {
        "type": "directional",
        "direction": [float(x) for x in light.unit_direction],
        "irradiance": value(light.irradiance),
    }


def lamp_power(scene: Scene, light: Light) -> float:
    """Radiant power of a light in the scene's units (radiance × area × sr).

    Sphere light 4π·πr²L; point light 4π·I; directional light E·πR², R the radius of the sphere around
    the scene's surfaces and camera (what Mitsuba's ``directional`` emitter spreads its power over). For a
    colour light L, I and E are their luminance Y (:func:`scene_ir.colour.luminance`): a luminous power.
    """
    return _lamp_power(light, scene)


@_lamp_power.register
def _(light: SphereLight | PointLight, scene: Scene) -> float:
    return 4.0 * math.pi * luminance(light.intensity)


@_lamp_power.register
def _(light: DirectionalLight, scene: Scene) -> float:
    _, diag, _ = scene_extent(scene)
    return luminance(light.irradiance) * math.pi * (diag / 2.0) ** 2


def _live_transform(value: dict[str, Any], mi: Any) -> Any:
    if "look_at" in value:
        return mi.ScalarTransform4f().look_at(**value["look_at"])
    return mi.ScalarTransform4f(np.asarray(value["matrix"], dtype=np.float64))


def to_live(d: dict[str, Any], mi: Any) -> dict[str, Any]:
    """A copy of a plain scene dict with Mitsuba's own transforms and bitmaps, in the active variant.

    Values that are already Mitsuba objects pass through unchanged.
    """
    out: dict[str, Any] = {}
    for key, value in d.items():
        if key == "to_world" and isinstance(value, dict):
            out[key] = _live_transform(value, mi)
        elif key == "bitmap" and isinstance(value, np.ndarray):
            out[key] = mi.Bitmap(np.ascontiguousarray(value))
        elif isinstance(value, dict):
            out[key] = to_live(value, mi)
        else:
            out[key] = value
    return out


def load(d: dict[str, Any]) -> Any:
    """``mitsuba.load_dict`` of a plain scene dict (:func:`to_live`) in the active variant, without shape merging
    and with a check of the scene's bounds.

    Mitsuba 3.9.1 merges shapes that share an identical BSDF when it loads a
    scene (``optimize=True``), and the merged shape reports an invalid bounding
    box. When the scene's box then comes from the other shapes only, the
    constant environment's bounding sphere is too small, its shadow rays are
    too short, and environment light passes through walls (measured: a closed
    box under radiance 100 showed 0.67 inside instead of 0; tests/hard).
    """
    mi, _ = import_mitsuba()
    if mi.variant() is None:
        raise SceneError("mitsuba", "no variant is active: call choose_variant() first, or render through a session")
    kind = d.get("integrator", {}).get("type")
    if kind in PYTHON_INTEGRATORS:
        if not mi.variant().startswith(("llvm_", "cuda_")):
            raise SceneError(
                "mitsuba",
                f"the {kind} integrator (ours, on Dr.Jit) needs an llvm_* or cuda_* variant (got {mi.variant()})",
            )
        # imports Dr.Jit and Mitsuba: only when a dict names it
        importlib.import_module(f".{PYTHON_INTEGRATORS[kind]}", __package__).register()
    scene = mi.load_dict(to_live(d, mi), optimize=False)
    if scene.shapes() and not scene.bbox().valid():
        raise SceneError("mitsuba", "the loaded scene has an invalid bounding box")
    return scene
