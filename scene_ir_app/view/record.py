"""The viewer's approximations record: the bake's, plus what the page itself draws differently."""

from __future__ import annotations

from typing import Any

from scene_ir.ir import DirectionalLight, PointLight, Scene
from scene_ir.records import Approximation, ApproximationRecord

from .common import BOUNCES, CUBE_SIZE, main_room

#: What the page itself draws differently from the reference, registered per kind (after the bake's record).
RECORD = ApproximationRecord("the viewer")


def approximations(
    scene: Scene, bake: Any, reflected_bake: Any | None = None, channels: str | None = None
) -> list[Approximation]:
    """What the viewer shows differently from the path-traced reference: the bake's record, plus the page's.

    ``channels``: the snapshot's channel set (None or ``Y``: nothing more; a grey scene in XYZ or RGB adds
    what those channels are).
    """
    from exporters.gltf import baked_approximations

    room = main_room(scene)
    out = [a for a in baked_approximations(room, bake) if a.key != "plastic-coat"]  # the page shows the coat
    out += RECORD(scene, room, bake)
    if scene.colour_model == "mono" and channels not in (None, "Y"):
        out.append(
            Approximation(
                "colour-grey",
                f"grey scene as {channels}",
                f"every value is a flat spectrum, so each pixel's {channels} is its Y times the equal-energy white's",
                "none beyond float rounding",
            )
        )
    return out


@RECORD.entry()
def _page(scene: Scene, room: Scene, bake: Any) -> list[Approximation]:
    return [
        Approximation(
            "plastic-coat",
            "plastic spheres (viewer)",
            f"Fresnel mirror reflection (the IR's relative index) of cube maps ({CUBE_SIZE}² per "
            f"face) rendered from each sphere's centre over the baked room, {BOUNCES} bounces between spheres; "
            "the reflected ray starts on the true sphere and is corrected for parallax with the cube map's "
            "distances; the room's sphere lights are left out of the cube maps and traced exactly (ray-sphere); "
            "base under the coat from the bake",
            "a few % per sphere where the reflected scene lies close to the sphere (docs/viewer.md)",
        ),
        Approximation(
            "pixels",
            "pixels",
            "one sample at each pixel centre, no reconstruction filter (the reference uses Mitsuba's Gaussian)",
            "edge pixels differ; region interiors do not",
        ),
    ]


@RECORD.entry(scene=lambda s: s.colour_model != "mono")
def _colour_page(scene: Scene, room: Scene, bake: Any) -> list[Approximation]:
    """How the page draws and reads out colour."""
    return [
        Approximation(
            "colour-page",
            "colour (viewer)",
            "the page draws the bake's per-vertex linear Rec. 709 R, G, B (a spectral scene's from its bands' XYZ, "
            "see above) into float32 targets; the coat's Fresnel factor, the cube maps, the lamps traced in the "
            "sphere reflections (their radiance as RGB uniforms) and the environment are per channel; the canvas "
            "shows them as display sRGB (linear Rec. 709 encoded, each channel clipped to [0, 1], no tone map); "
            "the read-out and the snapshot read the float R, G, B; XYZ and Y from them by the Rec. 709 matrix; the "
            "anaglyph is each eye's Y",
            "those of the bake above; the reference read-out and the flip (F) show the reference's Y only",
        )
    ]


@RECORD.entry(scene=lambda s: s.reflected_lighting is not None)
def _reflected_approximations(scene: Scene, room: Scene, bake: Any) -> list[Approximation]:
    """How the viewer draws ``reflected_lighting``."""
    alt = scene.reflected_lighting
    lights = ", ".join(lt.name for lt in alt.lights) or "no lights"
    env = "no environment" if alt.environment is None else f"environment {alt.environment.radiance:g}"
    return [
        Approximation(
            "reflected-lighting",
            f"{alt.label} on {', '.join(alt.objects)} (viewer)",
            "a second light bake, of the reflected scene (the same shapes lit by "
            f"{lights}; {env}), shipped as reflected.glb: those objects are drawn from it (a plastic's base "
            "under the coat too), and their cube maps are rendered over that room alone (three.js layers), "
            "where its own lamps are visible emitters; every other surface, and every other cube map, draws "
            "the scene's own bake",
            "the same as the bake's and the coat's entries above, in the reflected room; a pixel is "
            "assigned to one room by its first surface, exactly as the IR defines it",
        )
    ]


@RECORD.entry(scene=lambda s: s.camera.stereo is not None)
def _stereo_approximations(scene: Scene, room: Scene, bake: Any) -> list[Approximation]:
    """How the viewer shows a stereo rig."""
    return [
        Approximation(
            "stereo-display",
            "stereo pair (viewer)",
            "each eye is its own off-axis camera (window shifted by its shift_x, as the IR's ray caster); "
            "side-by-side puts the left image on the left (parallel fusion; cross-eyed mode swaps them); "
            "the anaglyph is red = left eye's linear luminance, green = blue = right eye's, then sRGB-encoded "
            "for the canvas like every mode (no tone map)",
            "none in the float frames (the snapshot reads each eye's); what an anaglyph shows each eye "
            "depends on the glasses' filters and the display",
        )
    ]


@RECORD.entry(PointLight, DirectionalLight)
def _punctual_approximations(scene: Scene, lights: list[Any], room: Scene, bake: Any) -> list[Approximation]:
    """The record entry for point and directional lights."""
    k = bake.settings.subdiv
    return [
        Approximation(
            "punctual-lights",
            "point and directional lights (viewer)",
            "their direct light is the bake's: I·cosθ/d² or E·cosθ exact at each vertex with one "
            f"shadow ray there, interpolated linearly over {k}×{k} sub-quads per check; the lights themselves are "
            "invisible (no surface), also in the sphere reflections",
            "hard shadow edges blurred over one sub-quad; I·cosθ/d² is not linear, so the interpolation "
            "errs most on walls close to a point light",
        )
    ]
