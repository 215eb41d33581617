"""A grey test patch beside a bright orange cube in a neutral room (Doerschner, Boyaci & Maloney 2004).

After "Human observers compensate for secondary illumination originating in nearby chromatic surfaces", J.
Vision 4(2):3. The patch turns about the vertical: towards the cube it receives more of the cube's orange
secondary light, away from it less, while the lamp's direct light on it stays the same for ±θ. The paper's
methods were not at hand: every value here is chosen, and its reason given, in ``docs/chromatic.md``.

Lengths are in scene units read as metres. The room is open towards the viewer (+z); the camera stands 1 m in
front of the opening, at the patch's height, looking down −z.
"""

from __future__ import annotations

from .box import box
from .chromatic import INTEROCULAR, check_number, check_orientation, checker_reflectance, rig, turned_patch
from .ir import Camera, Diffuse, Rectangle, RenderHints, Scene, SphereLight, UniformEnvironment, replace

__all__ = [
    "doerschner2004",
    "room",
    "ROOM_CENTER",
    "ROOM_SIZE",
    "PATCH_CENTER",
    "PATCH_HALF",
    "CUBE_CENTER",
    "CUBE_SIZE",
    "LAMP_CENTER",
    "LAMP_RADIUS",
    "EYE",
    "CAMERA",
    "SCREEN_DISTANCE",
    "INTEROCULAR",
]

#: The room: 3 wide (x), 2 high (y, floor at 0), 4 deep (z from 0 to −4), open at z = 0.
ROOM_CENTER = (0.0, 1.0, -2.0)
ROOM_SIZE = (3.0, 2.0, 4.0)
#: Clearance between the floor and the objects standing on it: no face is coplanar with the floor.
GAP = 0.002
#: The test patch: 0.5 × 0.5, its bottom edge GAP above the floor, 0.3 left of the room's axis, 2.5 deep.
PATCH_HALF = 0.25
PATCH_CENTER = (-0.3, PATCH_HALF + GAP, -2.5)
#: The cube: 0.5 on a side, on the floor to the patch's right; its −x face looks at the patch across a 0.4 gap.
CUBE_SIZE = 0.5
CUBE_CENTER = (0.35, CUBE_SIZE / 2 + GAP, -2.5)
#: The lamp: a small sphere above and in front of the patch, in the patch's x so that its light on the patch
#: is the same at ±θ; above the field of view.
LAMP_CENTER = (-0.3, 1.6, -1.5)
LAMP_RADIUS = 0.1
#: The viewpoint: at the patch's height, 1 in front of the opening, 3.5 from the patch's plane.
EYE = (0.0, PATCH_CENTER[1], 1.0)
SCREEN_DISTANCE = EYE[2] - PATCH_CENTER[2]

#: The camera (its size and rig set by the builder): 30° across, looking along −z at the patch's height.
CAMERA = Camera(
    origin=EYE,
    target=(EYE[0], EYE[1], PATCH_CENTER[2]),
    up=(0.0, 1.0, 0.0),
    fov_deg=30.0,
    fov_axis="x",
    width=512,
    height=512,
)

_D65 = {"illuminant": "D65"}
_ROOM_NAMES = {"bottom": "floor", "top": "ceiling", "back": "back_wall", "left": "left_wall", "right": "right_wall"}
_WHERE = "doerschner2004"


def room(wall_reflectance: float) -> list[Rectangle]:
    """The room's five walls (:data:`ROOM_CENTER`, :data:`ROOM_SIZE`; no front), facing in, of a flat
    ``wall_reflectance``: ``right_wall``, ``left_wall``, ``ceiling``, ``floor``, ``back_wall``."""
    return box(
        "room",
        ROOM_CENTER,
        ROOM_SIZE,
        material=Diffuse(reflectance=wall_reflectance),
        role="wall",
        inward=True,
        omit=("front",),
        names=_ROOM_NAMES,
    )


def doerschner2004(
    orientation: float = 0.0,
    cube_colour: str = "orange",
    patch_reflectance: float = 0.5,
    wall_reflectance: float = 0.4,
    lamp_luminance: float = 150.0,
    ambient_luminance: float = 0.05,
    width: int = 512,
    height: int = 512,
    spp: int = 1024,
    render_seed: int = 0,
    interocular: float | None = None,
    screen_distance: float | None = None,
) -> Scene:
    """The room with its turned test patch and the cube (module docstring; values in ``docs/chromatic.md``).

    Parameters
    ----------
    orientation
        The patch's turn about the vertical, degrees, in (−90, 90): its normal is (sin θ, 0, cos θ); positive
        angles turn it towards the cube (+x). The main variable.
    cube_colour
        The cube's reflectance: a ColorChecker patch of colour-science's ``BabelColor Average`` (default
        ``orange``; e.g. ``neutral 6.5 (.44 D)`` for a neutral control).
    patch_reflectance, wall_reflectance
        Flat (spectrally neutral) reflectances of the test patch and of the room, in (0, 1].
    lamp_luminance, ambient_luminance
        Luminance of the CIE D65 lamp's radiance and of the dim D65 environment beyond the opening.
    width, height, spp, render_seed
        Image size (pixels), samples per pixel and base seed for renders.
    interocular, screen_distance
        A stereo pair (both or neither), scene units: e.g. 0.065 and :data:`SCREEN_DISTANCE` (3.5).
    """
    theta = check_orientation(_WHERE, orientation)
    cube = checker_reflectance(cube_colour, _WHERE)
    patch, walls = (
        check_number(_WHERE, what, value, 0.0, 1.0, include_high=True)
        for what, value in (("patch_reflectance", patch_reflectance), ("wall_reflectance", wall_reflectance))
    )
    lamp = check_number(_WHERE, "lamp_luminance", lamp_luminance, 0.0)
    ambient = check_number(_WHERE, "ambient_luminance", ambient_luminance, 0.0, include_low=True)
    camera = replace(CAMERA, width=width, height=height, stereo=rig(_WHERE, interocular, screen_distance))
    return Scene(
        name="doerschner2004",
        shapes=(
            *room(walls),
            turned_patch("test_patch", PATCH_CENTER, PATCH_HALF, theta, patch, "comparison_patch"),
            *box("cube", CUBE_CENTER, (CUBE_SIZE,) * 3, material=Diffuse(reflectance=cube)),
        ),
        lights=(SphereLight(name="lamp", center=LAMP_CENTER, radius=LAMP_RADIUS, radiance=_D65 | {"luminance": lamp}),),
        environment=UniformEnvironment(radiance=_D65 | {"luminance": ambient}),
        camera=camera,
        render=RenderHints(spp=spp, max_depth=-1, seed=render_seed),
    )
