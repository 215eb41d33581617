"""A coloured room for measuring what RGB rendering does to interreflected colour (Ruppertsberg & Bloj 2006).

The Snyder et al. (2005) room's geometry (:mod:`scene_ir.snyder2005`: walls, partitions, patches, lamps,
camera) with uniform walls of Macbeth ColorChecker reflectance spectra (colour-science's ``BabelColor
Average``), white patches, lamps of a blackbody colour and a dim equal-energy environment. Two forms of the same
room:

* ``spectral``: the reflectance spectra as measured (380–730 nm at 10 nm; the 730 nm value continues to 780 nm,
  which the IR requires a sampled spectrum to cover) and the lamps as blackbodies;
* ``rgb``: what an RGB renderer is given for it, as is usual practice. Each light is its linear Rec. 709 RGB
  (its XYZ through the inverse matrix, exact for the light alone). Each reflectance is the RGB of the surface under
  the equal-energy white divided channel by channel by the RGB of that white, so that white stays (1, 1, 1) and
  the first reflection of an equal-energy light is exact.

The two differ where light has been filtered by the lamps' spectrum and by one or more coloured reflections:
what the comparison of the two forms measures, per region, in ΔE₀₀.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .camera import RenderHints
from .colour import SampledReflectance, _colour, light_rgb
from .colour_io import rec709
from .ir import Diffuse, Rectangle, Scene, SphereLight, UniformEnvironment, replace
from .snyder2005 import WALLS, lamps, patches, room_camera

__all__ = ["WALL_COLOURS", "checker_spectrum", "colour_twin", "coloured_room"]

#: Wall name → ColorChecker patch (colour-science's ``SDS_COLOURCHECKERS["BabelColor Average"]`` names).
WALL_COLOURS = {
    "floor": "orange",
    "roof": "white 9.5 (.05 D)",
    "back": "neutral 6.5 (.44 D)",
    "left": "blue sky",
    "right": "foliage",
    "mid_left": "purplish blue",
    "mid_right": "moderate red",
    "mid_top": "yellow green",
}


def checker_spectrum(name: str) -> tuple[tuple[float, float], ...]:
    """(nm, reflectance) samples of one ColorChecker patch, 380–780 nm (the last measured value continued)."""
    sd = _colour().SDS_COLOURCHECKERS["BabelColor Average"][name]
    pairs = [(float(w), float(v)) for w, v in zip(sd.wavelengths, sd.values, strict=True)]
    if pairs[-1][0] < 780.0:
        pairs.append((780.0, pairs[-1][1]))
    return tuple(pairs)


def _rgb_reflectance(spectrum: tuple[tuple[float, float], ...]) -> dict[str, Any]:
    """The RGB an RGB renderer is given for a reflectance spectrum (module docstring), clipped to [0, 1]."""
    rgb = rec709(SampledReflectance(spectrum=spectrum), reflectance=True)
    return {"rgb": [float(c) for c in np.clip(rgb, 0.0, 1.0)]}


def _light(form: str, kelvin: float | None, luminance: float) -> dict[str, Any]:
    spec = {"blackbody": kelvin, "luminance": luminance} if kelvin else {"illuminant": "E", "luminance": luminance}
    if form == "spectral":
        return spec
    value = SphereLight(name="x", center=(0, 0, 0), radius=1, radiance=spec).radiance
    return {"rgb": [float(c) for c in light_rgb(value)]}


def coloured_room(
    form: Literal["spectral", "rgb"] = "spectral",
    lamp_kelvin: float | None = 3000.0,
    light_radiance: float = 3.0,
    ambient_radiance: float = 0.05,
    width: int = 128,
    height: int = 128,
    spp: int = 256,
    max_depth: int = -1,
) -> Scene:
    """The coloured room in one of its two forms (module docstring); lengths as in the Snyder room.

    Parameters
    ----------
    form
        ``spectral`` (measured spectra, blackbody lamps) or ``rgb`` (their RGB, as an RGB renderer is given them).
    lamp_kelvin
        Colour temperature of the two sphere lights (K); None: the equal-energy white E, under which the RGB form's
        first reflection is exact.
    light_radiance, ambient_radiance
        Luminance of the lamps' radiance and of the equal-energy environment (scene units).
    width, height, spp, max_depth
        Image size (pixels), the render hints' samples per pixel and path depth (−1: unlimited; 2: direct light
        only, one reflection).
    """
    if form not in ("spectral", "rgb"):
        raise ValueError(f"form must be 'spectral' or 'rgb' (got {form!r})")
    shapes = []
    for name, (c, u, v, two_sided) in WALLS.items():
        spectrum = checker_spectrum(WALL_COLOURS[name])
        value = {"spectrum": [list(p) for p in spectrum]} if form == "spectral" else _rgb_reflectance(spectrum)
        material = Diffuse(reflectance=value, two_sided=two_sided)
        shapes.append(Rectangle(name=name, role="wall", center=c, u=u, v=v, material=material))
    light = _light(form, lamp_kelvin, light_radiance)
    return Scene(
        name=f"coloured_room_{form}",
        shapes=(*shapes, *patches(-8.5)),
        lights=tuple(replace(lamp, radiance=light) for lamp in lamps(light_radiance)),
        environment=UniformEnvironment(radiance=ambient_radiance),
        camera=room_camera(width, height),
        render=RenderHints(spp=spp, max_depth=max_depth, seed=0),
    )


def colour_twin(scene: Scene, model: Literal["rgb", "spectral"]) -> Scene:
    """A grey scene written in colour values that mean the same light: the same image, in another variant.

    ``rgb``: every reflectance (check cells too) becomes RGB (v, v, v) and every light the equal-energy white of its
    luminance in RGB (:func:`scene_ir.colour.light_rgb`). ``spectral``: every light becomes the equal-energy
    illuminant E at its luminance; reflectances stay numbers (a number is a flat spectrum, and the reference
    refuses spectra in check cells). For the bench's cost of colour: each renders the grey scene's Y in expectation.
    """
    from .colour import is_grey, light_rgb

    def light(v: Any) -> Any:
        if not is_grey(v):
            return v
        if model == "rgb":
            return {"rgb": [float(c) for c in light_rgb(v)]}
        return {"illuminant": "E", "luminance": float(v)}

    def refl(v: Any) -> Any:
        return {"rgb": [float(v)] * 3} if model == "rgb" and is_grey(v) else v

    shapes = []
    for obj in scene.shapes:
        mat = obj.material
        if mat.type == "diffuse":
            field = {"checks": [[refl(v) for v in row] for row in mat.checks]} if mat.checks else {}
            mat = replace(mat, **(field or {"reflectance": refl(mat.reflectance)}))
        else:
            mat = replace(mat, diffuse_reflectance=refl(mat.diffuse_reflectance))
        shapes.append(replace(obj, material=mat))
    lights = []
    for lt in scene.lights:
        key = next(k for k in ("radiance", "intensity", "irradiance") if k in type(lt).model_fields)
        lights.append(replace(lt, **{key: light(getattr(lt, key))}))
    env = None if scene.environment is None else replace(scene.environment, radiance=light(scene.environment.radiance))
    return replace(scene, shapes=tuple(shapes), lights=tuple(lights), environment=env, version=2)
