"""The builder against its specification, docs/snyder2005.md."""

import re
from pathlib import Path

import numpy as np
import pytest

from scene_ir import Diffuse, Plastic, Rectangle, SceneError, Sphere, snyder2005
from scene_ir.ir import SphereLight
from scene_ir.scenefile import scene_hash
from scene_ir.snyder2005 import WALLS

SPEC = {  # name: c, u, v, rows, cols, two_sided  (docs/snyder2005.md, "The room")
    "floor": ((0, -2.5, -5), (2.5, 0, 0), (0, 0, -5), 20, 10, False),
    "roof": ((0, 2.5, -5), (2.5, 0, 0), (0, 0, 5), 20, 10, False),
    "back": ((0, 0, -10), (2.5, 0, 0), (0, 2.5, 0), 10, 10, False),
    "left": ((-2.5, 0, -5), (0, 0, -5), (0, 2.5, 0), 10, 20, False),
    "right": ((2.5, 0, -5), (0, 0, 5), (0, 2.5, 0), 10, 20, False),
    "mid_left": ((-1.75, 0, -5), (0.75, 0, 0), (0, 2.5, 0), 10, 3, True),
    "mid_right": ((1.75, 0, -5), (0.75, 0, 0), (0, 2.5, 0), 10, 3, True),
    "mid_top": ((0, 2, -5), (1, 0, 0), (0, 0.5, 0), 2, 4, True),
}


def _spec_table() -> dict:
    """The surface table of docs/snyder2005.md, parsed: the written specification, not a copy of it."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "snyder2005.md").read_text(encoding="utf-8")
    vec = r"\(([^)]*)\)"
    out = {}
    for m in re.finditer(
        rf"^\| (\w+) \| {vec} \| {vec} \| {vec} \| (\d+) × (\d+) \| (front only|both) \|$", text, re.M
    ):
        c, u, v = (tuple(float(x.replace("−", "-")) for x in m.group(k).split(",")) for k in (2, 3, 4))
        out[m.group(1)] = (c, u, v, int(m.group(5)), int(m.group(6)), m.group(7) == "both")
    return out


def test_documented_room_is_the_built_room():
    assert _spec_table() == SPEC


def test_facts(room):
    np.testing.assert_allclose(room.get("sphere1").center, (-1.609866, 1.044999, -6.907151), atol=5e-7)
    codes = lambda n: np.asarray(room.get(n).material.grid) * 255  # noqa: E731
    assert np.allclose(codes("floor"), np.round(codes("floor")), atol=1e-9)
    assert int(round(codes("floor").sum())) == 30774
    assert int(round(codes("back").sum())) == 15111
    assert room.get("sphere3").center[2] > 0.8  # in front of the opening


@pytest.mark.parametrize("name", list(SPEC))
def test_walls(room, name):
    c, u, v, rows, cols, two = SPEC[name]
    w = room.get(name)
    assert isinstance(w, Rectangle) and w.role == "wall"
    assert (w.center, w.u, w.v) == (c, u, v)
    assert w.material.grid.shape == (rows, cols)
    assert w.material.two_sided is two
    g = w.material.grid
    assert g.min() >= 0.25 - 1e-12 and g.max() <= 1.0


def test_normals_face_into_the_room(room):
    inward = {"floor": (0, 1, 0), "roof": (0, -1, 0), "back": (0, 0, 1), "left": (1, 0, 0), "right": (-1, 0, 0)}
    for name, n in inward.items():
        assert room.get(name).normal == n


def test_random_draw_order(room):
    """Sphere centres first, then the walls in table order, from one RandomState(19)."""
    rng = np.random.RandomState(19)
    centres = rng.uniform(low=(-2.0, -2.0, -9.5), high=(2.0, 2.0, 1.0), size=(10, 3))
    for i in range(10):
        assert room.get(f"sphere{i + 1}").center == tuple(centres[i])
    for name in WALLS:
        rows, cols = SPEC[name][3:5]
        expect = np.round(rng.uniform(0.25, 1.0, size=(rows, cols)) * 255) / 255
        assert np.array_equal(room.get(name).material.grid, expect)


def test_patches_spheres_lights_camera(room):
    comp, std = room.get("comparison"), room.get("standard")
    assert (comp.center, comp.u, comp.v) == ((1.625, 0, -4.99), (0.375, 0, 0), (0, 0.375, 0))
    assert (std.center, std.role, comp.role) == ((0, 0, -8.5), "standard_patch", "comparison_patch")
    for p in (comp, std):
        assert p.material == Diffuse(reflectance=1.0) and p.normal == (0, 0, 1)
    spheres = [s for s in room.shapes if isinstance(s, Sphere)]
    assert len(spheres) == 10 and all(s.radius == 0.25 for s in spheres)
    assert all(s.material == Plastic(diffuse_reflectance=0, int_ior=1.49, ext_ior=1.000277) for s in spheres)
    assert [(lt.center, lt.radius, lt.radiance) for lt in room.lights] == [
        ((-1.875, 1.875, -6.625), 0.625, 3.0),
        ((1.875, 1.875, -6.625), 0.625, 3.0),
    ]
    assert room.environment.radiance == 0.05
    cam = room.camera
    assert (cam.origin, cam.target, cam.up, cam.fov_deg, cam.fov_axis) == ((0, 0, 2.5), (0, 0, -10), (0, 1, 0), 45, "x")
    assert (cam.width, cam.height, room.render.spp, room.render.max_depth) == (512, 512, 4096, -1)


def test_parameters():
    s = snyder2005(
        standard_depth=-3.0, spheres=False, width=64, height=32, spp=16, light_radiance=5, ambient_radiance=0.1
    )
    assert s.get("standard").center == (0, 0, -3.0)
    assert not [x for x in s.shapes if isinstance(x, Sphere)]
    assert s.get("floor") == snyder2005().get("floor")  # same walls without spheres
    assert (s.camera.width, s.camera.height, s.render.spp) == (64, 32, 16)
    assert s.lights[0].radiance == 5 and s.environment.radiance == 0.1
    assert snyder2005(seed=20).get("floor") != snyder2005().get("floor")


@pytest.mark.parametrize("depth", [0.0, -10.0, 1.0, float("nan")])
def test_bad_standard_depth(depth):
    with pytest.raises(SceneError, match="standard_depth"):
        snyder2005(standard_depth=depth)


#: scene_hash of snyder2005(**kwargs), recorded before the builder was split into room, checks, spheres and
#: lamps (commit 7aadde8): the split must build the same scene files, bit for bit.
_OTHER_LAMP = SphereLight(name="other", center=(0.0, 2.0, -1.0), radius=0.5, radiance=4.0)
RECORDED = {
    "default": ({}, "7eab605db128b4bce24ae6d36f5b0b804138b9772a8270d0c603f98d4be2bdba"),
    "nospheres": ({"spheres": False}, "4b2ebdf30e9fa4727dacf0590c7fc9d156f4f099890db8e66f1bee2968685b70"),
    "conflict": ({"conflict": True}, "e59c0d73c2e8d38230e586e9edae0621b2a2ad224f7fe0e8acaeacb23eba1c92"),
    "stereo": (
        {"interocular": 0.065, "screen_distance": 6.0},
        "0e6c9a701a34b45bc9e81e41b2047e678f20eac686eb5ff90a2f075b2260ff4d",
    ),
    "seed7-depth3-count5": (
        {"seed": 7, "standard_depth": -3.0, "sphere_count": 5},
        "3bf9e01a25022b8889ec7de51c95ce2096f7548b6a3aebb182b475aad80746bc",
    ),
    "count13-radius-radiances-image": (
        {
            "sphere_count": 13,
            "sphere_radius": 0.3,
            "light_radiance": 2.0,
            "ambient_radiance": 0.1,
            "width": 64,
            "height": 48,
            "spp": 16,
            "render_seed": 3,
        },
        "c83efbd7fb976efb71fb942858fb0d56739db1971b5e8668ebc0ecb94f2ed966",
    ),
    "count0": ({"sphere_count": 0}, "a9b9bc33aed594194afe8fdf589839fdba0214095a83441c155e24b8205c9e9d"),
    "conflict-own-lamp-ambient-seed": (
        {
            "conflict": True,
            "conflict_ambient": 0.2,
            "seed": 123,
            "standard_depth": -6.25,
            "conflict_lights": (_OTHER_LAMP,),
        },
        "99ba6eb04d45d429739a2c183d70e47d161535d5aadb4a8ef1ce3c11f6af4993",
    ),
    "conflict-dark-stereo-count3": (
        {"conflict": True, "conflict_ambient": 0.0, "interocular": 0.1, "screen_distance": 11.0, "sphere_count": 3},
        "93e5923cabadd3cc1830d7b34f46163006e1f9b8266df5fa9f9e01f8d5e8d69d",
    ),
}


@pytest.mark.parametrize("case", list(RECORDED))
def test_built_scene_is_the_recorded_one(case):
    kwargs, recorded = RECORDED[case]
    assert scene_hash(snyder2005(**kwargs)) == recorded


def test_recorded_cases_differ():
    """Each recorded case builds another scene, so each hash checks a different path through the builder."""
    assert len({h for _, h in RECORDED.values()}) == len(RECORDED)
