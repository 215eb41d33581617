"""A test patch under a yellowish punctate source and a bluish diffuse source, seen in stereo (Boyaci,
Doerschner & Maloney 2004).

After "Perceived surface color in binocularly viewed scenes with two light sources differing in chromaticity",
J. Vision 4(9):1. A grey patch stands on a grey floor under the open sky. The punctate source (a small sphere
light of CIE illuminant A) shines from the viewer's right-front, 45° in azimuth and 35° above the horizon. The
diffuse source is a uniform environment of a 20000 K blackbody. As the patch turns from −60° to 60° about the
vertical, its cosine to the punctate source goes from 0 to nearly 1 while the sky it sees stays the same, so the
mix of the two lights on it (and its chromaticity) runs from bluish to yellowish. The paper's methods were not
at hand: every value here is chosen, and its reason given, in ``docs/chromatic.md``.

Lengths are in scene units read as metres; the camera (by default a stereo pair of eyes 65 mm apart) stands 3
in front of the patch, at its height, looking down −z, with the zero-disparity plane through the patch.
"""

from __future__ import annotations

import math

from .chromatic import INTEROCULAR, check_number, check_orientation, rig, turned_patch
from .ir import Camera, Diffuse, Rectangle, RenderHints, Scene, SphereLight, UniformEnvironment, replace

__all__ = [
    "boyaci2004",
    "PATCH_CENTER",
    "PATCH_HALF",
    "PUNCTATE_AZIMUTH",
    "PUNCTATE_ELEVATION",
    "PUNCTATE_DISTANCE",
    "PUNCTATE_RADIUS",
    "PUNCTATE_CENTER",
    "SKY_KELVIN",
    "EYE",
    "CAMERA",
    "FLOOR",
    "SCREEN_DISTANCE",
    "INTEROCULAR",
]

#: Clearance between the floor and the patch's bottom edge.
GAP = 0.002
#: The test patch: 0.5 × 0.5, standing on the floor at the origin (x, z).
PATCH_HALF = 0.25
PATCH_CENTER = (0.0, PATCH_HALF + GAP, 0.0)
#: The floor: 8 × 8 (its reflectance set by the builder), from under the camera to 4.5 behind the patch.
FLOOR = Rectangle(
    name="floor",
    role="wall",
    center=(0.0, 0.0, -0.5),
    u=(4.0, 0.0, 0.0),
    v=(0.0, 0.0, -4.0),
    material=Diffuse(reflectance=0.3),
)
#: The punctate source's direction from the patch's centre (degrees: azimuth from +z towards +x, elevation
#: above the horizontal), its distance and radius (scene units).
PUNCTATE_AZIMUTH = 45.0
PUNCTATE_ELEVATION = 35.0
PUNCTATE_DISTANCE = 3.0
PUNCTATE_RADIUS = 0.05
_A, _E = math.radians(PUNCTATE_AZIMUTH), math.radians(PUNCTATE_ELEVATION)
PUNCTATE_CENTER = (
    PATCH_CENTER[0] + PUNCTATE_DISTANCE * math.cos(_E) * math.sin(_A),
    PATCH_CENTER[1] + PUNCTATE_DISTANCE * math.sin(_E),
    PATCH_CENTER[2] + PUNCTATE_DISTANCE * math.cos(_E) * math.cos(_A),
)
#: The diffuse source's colour temperature, K (a clear blue sky's range is about 10000–25000 K).
SKY_KELVIN = 20000.0
#: The viewpoint (the midpoint between the eyes): 3 in front of the patch, at its height.
EYE = (0.0, PATCH_CENTER[1], 3.0)
SCREEN_DISTANCE = EYE[2] - PATCH_CENTER[2]
#: The camera (its size and rig set by the builder): 30° across, looking along −z at the patch.
CAMERA = Camera(origin=EYE, target=PATCH_CENTER, up=(0.0, 1.0, 0.0), fov_deg=30.0, fov_axis="x", width=512, height=512)

_WHERE = "boyaci2004"


def boyaci2004(
    orientation: float = 0.0,
    patch_reflectance: float = 0.5,
    floor_reflectance: float = 0.3,
    punctate_luminance: float = 1000.0,
    diffuse_luminance: float = 0.25,
    width: int = 512,
    height: int = 512,
    spp: int = 1024,
    render_seed: int = 0,
    interocular: float | None = INTEROCULAR,
    screen_distance: float | None = SCREEN_DISTANCE,
) -> Scene:
    """The patch, the floor, the two sources and the stereo rig (module docstring; values in ``docs/chromatic.md``).

    Parameters
    ----------
    orientation
        The patch's turn about the vertical, degrees, in (−90, 90): its normal is (sin θ, 0, cos θ); positive
        angles turn it towards the punctate source (at 45°). The main variable; the study uses −60 … 60.
    patch_reflectance, floor_reflectance
        Flat (spectrally neutral) reflectances of the test patch and of the floor, in (0, 1].
    punctate_luminance
        Luminance of the punctate source's radiance (CIE illuminant A); at 3 from the patch it gives an
        irradiance of about 0.87·(this / 1000) on a surface facing it.
    diffuse_luminance
        Luminance of the diffuse source's radiance (the 20000 K sky), from every direction above the floor.
    width, height, spp, render_seed
        Image size (pixels), samples per pixel and base seed for renders.
    interocular, screen_distance
        The stereo pair, scene units (default 0.065 and 3, the patch's distance); both None: one camera.
    """
    theta = check_orientation(_WHERE, orientation)
    patch = check_number(_WHERE, "patch_reflectance", patch_reflectance, 0.0, 1.0, include_high=True)
    floor = check_number(_WHERE, "floor_reflectance", floor_reflectance, 0.0, 1.0, include_high=True)
    punctate = check_number(_WHERE, "punctate_luminance", punctate_luminance, 0.0)
    diffuse = check_number(_WHERE, "diffuse_luminance", diffuse_luminance, 0.0)
    camera = replace(CAMERA, width=width, height=height, stereo=rig(_WHERE, interocular, screen_distance))
    return Scene(
        name="boyaci2004",
        shapes=(
            replace(FLOOR, material=Diffuse(reflectance=floor)),
            turned_patch("test_patch", PATCH_CENTER, PATCH_HALF, theta, patch, "comparison_patch"),
        ),
        lights=(
            SphereLight(
                name="punctate",
                center=PUNCTATE_CENTER,
                radius=PUNCTATE_RADIUS,
                radiance={"illuminant": "A", "luminance": punctate},
            ),
        ),
        environment=UniformEnvironment(radiance={"blackbody": SKY_KELVIN, "luminance": diffuse}),
        camera=camera,
        render=RenderHints(spp=spp, max_depth=-1, seed=render_seed),
    )
