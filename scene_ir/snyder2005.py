"""The checkerboard room of Snyder, Doerschner & Maloney (2005).

:func:`snyder2005` with its defaults reproduces the room specified in
``docs/snyder2005.md`` (the project's specification of Snyder, Doerschner &
Maloney, 2005, J. Vision 5(10):863–877) value for value, including the order of the random draws: one
``numpy.random.RandomState(seed)`` stream gives first the sphere centres,
then each wall's check grid (floor, roof, back, left, right, mid_left,
mid_right, mid_top), each quantised to 8 bits (``round(x·255)/255``) and
read as linear reflectance.

Its parts serve other builders too: :func:`random_stream` (and :func:`check_grids`) for the draws,
:func:`walls` and :func:`patches` for the room, :func:`sphere_shapes`, :func:`lamps`,
:func:`conflict_reflection`, :func:`stereo_rig` and :func:`room_camera` for what is in it and looks at it.
"""

from __future__ import annotations

import numpy as np

from .errors import SceneError
from .ir import (
    Camera,
    Diffuse,
    Light,
    Plastic,
    Rectangle,
    ReflectedLighting,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    StereoRig,
    UniformEnvironment,
)

__all__ = [
    "snyder2005",
    "check_grids",
    "random_stream",
    "walls",
    "patches",
    "sphere_shapes",
    "lamps",
    "conflict_reflection",
    "conflict_lighting",
    "stereo_rig",
    "room_camera",
    "WALLS",
    "CHECK_SIZE",
    "ROOM_HALF_WIDTH",
    "ROOM_DEPTH",
    "PARTITION_Z",
]

#: Edge length of one check, scene units.
CHECK_SIZE = 0.5
ROOM_HALF_WIDTH = 2.5
ROOM_DEPTH = 10.0

#: name: (center, u, v, two_sided). Rows × cols of the check grid follow from
#: the half-edges: (2|v|/0.5, 2|u|/0.5).
WALLS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float], bool]] = {
    "floor": ((0.0, -2.5, -5.0), (2.5, 0.0, 0.0), (0.0, 0.0, -5.0), False),
    "roof": ((0.0, 2.5, -5.0), (2.5, 0.0, 0.0), (0.0, 0.0, 5.0), False),
    "back": ((0.0, 0.0, -10.0), (2.5, 0.0, 0.0), (0.0, 2.5, 0.0), False),
    "left": ((-2.5, 0.0, -5.0), (0.0, 0.0, -5.0), (0.0, 2.5, 0.0), False),
    "right": ((2.5, 0.0, -5.0), (0.0, 0.0, 5.0), (0.0, 2.5, 0.0), False),
    "mid_left": ((-1.75, 0.0, -5.0), (0.75, 0.0, 0.0), (0.0, 2.5, 0.0), True),
    "mid_right": ((1.75, 0.0, -5.0), (0.75, 0.0, 0.0), (0.0, 2.5, 0.0), True),
    "mid_top": ((0.0, 2.0, -5.0), (1.0, 0.0, 0.0), (0.0, 0.5, 0.0), True),
}

#: z of the partition walls' plane, scene units.
PARTITION_Z = -5.0
PATCH_HALF = 0.375
COMPARISON_CENTER = (1.625, 0.0, -4.99)
LIGHT_CENTERS = ((-1.875, 1.875, -6.625), (1.875, 1.875, -6.625))
SPHERE_LOW = (-2.0, -2.0, -9.5)
SPHERE_HIGH = (2.0, 2.0, 1.0)


#: A wall's check grid: rows of linear reflectances, 8-bit quantised.
Grid = tuple[tuple[float, ...], ...]
#: The walls table's rows: name: (center, u, v, two_sided).
WallTable = dict[str, tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float], bool]]


def _grid_shape(u: tuple[float, ...], v: tuple[float, ...]) -> tuple[int, int]:
    lu = float(np.linalg.norm(u))
    lv = float(np.linalg.norm(v))
    return round(2 * lv / CHECK_SIZE), round(2 * lu / CHECK_SIZE)


# --------------------------------------------------------------------------- the checks and the random stream


def check_grids(rng: np.random.RandomState, walls: WallTable = WALLS) -> dict[str, Grid]:
    """Each wall's check grid, drawn from ``rng`` in the table's order.

    A wall of half-edges u, v has 2|v|/:data:`CHECK_SIZE` rows and 2|u|/:data:`CHECK_SIZE` columns; each
    check is uniform in [0.25, 1), quantised to 8 bits (``round(x·255)/255``) and read as linear reflectance.
    """
    grids: dict[str, Grid] = {}
    for name, (_c, u, v, _two_sided) in walls.items():
        rows, cols = _grid_shape(u, v)
        codes = np.round(rng.uniform(low=0.25, high=1.0, size=(rows, cols)) * 255.0)
        grids[name] = tuple(tuple(float(k) / 255.0 for k in row) for row in codes)
    return grids


def random_stream(seed: int, sphere_count: int, walls: WallTable = WALLS) -> tuple[np.ndarray, dict[str, Grid]]:
    """The study's one ``numpy.random.RandomState(seed)`` stream: first ``sphere_count`` sphere centres
    (uniform in the box :data:`SPHERE_LOW` … :data:`SPHERE_HIGH`, scene units; array (n, 3)), then the
    walls' check grids (:func:`check_grids`). A count other than 10 shifts the stream, so the checks too."""
    rng = np.random.RandomState(seed)
    centres = rng.uniform(low=SPHERE_LOW, high=SPHERE_HIGH, size=(sphere_count, 3))
    return centres, check_grids(rng, walls)


# --------------------------------------------------------------------------- the room


def walls(grids: dict[str, Grid], table: WallTable = WALLS) -> list[Rectangle]:
    """The walls and the partitions (:data:`WALLS`: floor … mid_top, in its order), each a diffuse
    rectangle with its check grid from ``grids``; the partitions are two-sided."""
    return [
        Rectangle(name=name, role="wall", center=c, u=u, v=v, material=Diffuse(checks=grids[name], two_sided=two_sided))
        for name, (c, u, v, two_sided) in table.items()
    ]


def patches(standard_depth: float) -> list[Rectangle]:
    """The comparison patch (at :data:`COMPARISON_CENTER`, just in front of the right partition) and the
    standard patch (centred on the axis at z = ``standard_depth``, scene units): white squares facing +z,
    2·:data:`PATCH_HALF` on a side."""
    white = Diffuse(reflectance=1.0)
    half_x, half_y = (PATCH_HALF, 0.0, 0.0), (0.0, PATCH_HALF, 0.0)
    return [
        Rectangle(
            name="comparison", role="comparison_patch", center=COMPARISON_CENTER, u=half_x, v=half_y, material=white
        ),
        Rectangle(
            name="standard",
            role="standard_patch",
            center=(0.0, 0.0, float(standard_depth)),
            u=half_x,
            v=half_y,
            material=white,
        ),
    ]


# --------------------------------------------------------------------------- the spheres, the lamps, the camera


def sphere_shapes(centres: np.ndarray, radius: float) -> list[Sphere]:
    """The dark plastic spheres (black diffuse base under an acrylic coat, IOR 1.49 in air) ``sphere1`` …
    at ``centres`` (array (n, 3), scene units), of ``radius`` (scene units)."""
    plastic = Plastic(diffuse_reflectance=0.0, int_ior=1.49, ext_ior=1.000277)
    return [
        Sphere(name=f"sphere{i + 1}", role="sphere", center=tuple(float(x) for x in c), radius=radius, material=plastic)
        for i, c in enumerate(centres)
    ]


def lamps(radiance: float) -> tuple[SphereLight, ...]:
    """The two sphere lights ``light_left``, ``light_right`` (radius 0.625 at :data:`LIGHT_CENTERS`, scene
    units) of linear ``radiance``."""
    return tuple(
        SphereLight(name=name, center=c, radius=0.625, radiance=radiance)
        for name, c in zip(("light_left", "light_right"), LIGHT_CENTERS, strict=False)
    )


def conflict_reflection(
    reflectors: tuple[str, ...],
    lights: tuple[SphereLight, ...],
    ambient_radiance: float,
    conflict: bool = True,
    conflict_lights: tuple[Light, ...] | None = None,
    conflict_ambient: float | None = None,
) -> ReflectedLighting | None:
    """Experiment 3's cue conflict: the shapes ``reflectors`` (the spheres' names) reflect another lighting
    than the one that lights the room (``Scene.reflected_lighting``, named ``conflict``).

    By default the room's illumination profile reversed in depth: its ``lights`` mirrored about the partition
    plane z = −5 into the front room (:func:`conflict_lighting`), with the room's ``ambient_radiance``;
    ``conflict_lights`` (IR lights, names unused by the room) and ``conflict_ambient`` (linear radiance) give
    another. None without ``conflict`` and without the other two; they need ``conflict``, and a conflict needs
    reflectors: else a :class:`SceneError`.
    """
    if not (conflict or conflict_lights is not None or conflict_ambient is not None):
        return None
    if not (conflict and reflectors):
        raise SceneError(
            "snyder2005", "conflict_lights/conflict_ambient need conflict=True, and a conflict needs spheres"
        )
    ambient = ambient_radiance if conflict_ambient is None else conflict_ambient
    return ReflectedLighting(
        name="conflict",
        objects=tuple(reflectors),
        lights=conflict_lighting(lights) if conflict_lights is None else tuple(conflict_lights),
        environment=UniformEnvironment(radiance=ambient),
    )


def stereo_rig(interocular: float | None, screen_distance: float | None) -> StereoRig | None:
    """The stereo rig of both values, None for neither; one of them alone is a :class:`SceneError`.

    ``interocular``: the distance between the eyes, ``screen_distance``: from them to the plane of zero
    disparity, scene units (:class:`scene_ir.ir.StereoRig`).
    """
    if interocular is None and screen_distance is None:
        return None
    if interocular is None or screen_distance is None:
        given, missing = (
            ("interocular", "screen_distance") if screen_distance is None else ("screen_distance", "interocular")
        )
        raise SceneError(
            "snyder2005", f"a stereo pair needs both interocular and screen_distance ({given} given, {missing} not)"
        )
    return StereoRig(interocular=interocular, screen_distance=screen_distance)


def room_camera(width: int, height: int, stereo: StereoRig | None = None) -> Camera:
    """The viewpoint: at (0, 0, 2.5), 2.5 units in front of the opening, looking down −z, 45° across
    (``width`` × ``height`` pixels); with ``stereo`` its origin is the midpoint between the eyes. The room
    is 12.5 units deep from there; the standard patch at its default depth is 11 units away."""
    return Camera(
        origin=(0.0, 0.0, 2.5),
        target=(0.0, 0.0, -10.0),
        up=(0.0, 1.0, 0.0),
        fov_deg=45.0,
        fov_axis="x",
        width=width,
        height=height,
        stereo=stereo,
    )


# --------------------------------------------------------------------------- the builder


def _check_arguments(standard_depth: float, sphere_count: int, seed: int) -> None:
    """A :class:`SceneError` for a standard patch outside the room, a bad sphere count or seed."""
    where = "snyder2005"
    if not (isinstance(standard_depth, (int, float)) and -ROOM_DEPTH < standard_depth < 0.0):
        raise SceneError(where, f"standard_depth must lie in (-10, 0), inside the room (got {standard_depth})")
    if not (isinstance(sphere_count, int) and sphere_count >= 0):
        raise SceneError(where, f"sphere_count must be an integer >= 0 (got {sphere_count})")
    if not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise SceneError(where, f"seed must be an integer in [0, 2^32) (got {seed})")


def snyder2005(
    standard_depth: float = -8.5,
    spheres: bool = True,
    sphere_count: int = 10,
    sphere_radius: float = 0.25,
    seed: int = 19,
    light_radiance: float = 3.0,
    ambient_radiance: float = 0.05,
    width: int = 512,
    height: int = 512,
    spp: int = 4096,
    render_seed: int = 0,
    conflict: bool = False,
    conflict_lights: tuple[Light, ...] | None = None,
    conflict_ambient: float | None = None,
    interocular: float | None = None,
    screen_distance: float | None = None,
) -> Scene:
    """Build the Snyder et al. (2005) room: :func:`walls`, :func:`patches`, :func:`sphere_shapes`, :func:`lamps`,
    :func:`conflict_reflection` and :func:`room_camera`, on one :func:`random_stream`.

    Parameters
    ----------
    standard_depth
        z of the standard patch's centre (scene units), inside the room: −10 < z < 0. The main variable.
    spheres
        Include the dark plastic spheres (their centres are drawn either way: the walls stay the same).
    sphere_count, sphere_radius
        Number and radius (scene units) of the spheres. A count other than 10 shifts the random stream, so the
        walls' checks change too.
    seed
        Seed of the ``numpy.random.RandomState`` stream (19 in the study).
    light_radiance, ambient_radiance
        Linear radiance of the two sphere lights and of the uniform environment.
    width, height, spp, render_seed
        Image size (pixels), samples per pixel and base seed for renders.
    conflict, conflict_lights, conflict_ambient
        Experiment 3's cue conflict (needs ``spheres``): by default the spheres reflect the lamps mirrored
        into the front room; or these lights and this ambient radiance (:func:`conflict_reflection`).
    interocular, screen_distance
        A stereo pair (both or neither), scene units (:func:`stereo_rig`), centred on the camera's origin.
    """
    _check_arguments(standard_depth, sphere_count, seed)
    rig = stereo_rig(interocular, screen_distance)
    centres, grids = random_stream(seed, sphere_count)
    balls = sphere_shapes(centres, sphere_radius) if spheres else []
    lights = lamps(light_radiance)
    names = tuple(b.name for b in balls)
    reflected = conflict_reflection(names, lights, ambient_radiance, conflict, conflict_lights, conflict_ambient)
    return Scene(
        name="snyder2005",
        shapes=(*walls(grids), *patches(standard_depth), *balls),
        lights=lights,
        environment=UniformEnvironment(radiance=ambient_radiance),
        camera=room_camera(width, height, rig),
        render=RenderHints(spp=spp, max_depth=-1, seed=render_seed),
        reflected_lighting=reflected,
    )


def conflict_lighting(lights: tuple[SphereLight, ...]) -> tuple[SphereLight, ...]:
    """The default conflict: each lamp mirrored about the partition plane (z -> 2·(−5) − z), renamed ``conflict_*``.

    The room's lamps hang at z = −6.625, 1.625 behind the partitions, and light the back room; their
    mirror images hang at z = −3.375, 1.625 in front of them, in the front room, with the same radius
    and radiance: the room's illumination profile reversed in depth.
    """
    return tuple(
        SphereLight(
            name=f"conflict_{lt.name}",
            role=lt.role,
            center=(lt.center[0], lt.center[1], 2.0 * PARTITION_Z - lt.center[2]),
            radius=lt.radius,
            radiance=lt.radiance,
        )
        for lt in lights
    )
