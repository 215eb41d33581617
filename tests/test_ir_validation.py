"""Every validation rule of the IR: feed the bad value, check the one-line message."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from scene_ir import (
    Camera,
    Diffuse,
    Plastic,
    Rectangle,
    RenderHints,
    Scene,
    SceneError,
    Sphere,
    SphereLight,
    UniformEnvironment,
    replace,
)

GREY = Diffuse(reflectance=0.5)
CAM = dict(origin=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), fov_deg=45, width=8, height=8)


def rect(**kw):
    base = dict(name="floor", center=(0, 0, 0), u=(1, 0, 0), v=(0, 1, 0), material=GREY)
    base.update(kw)
    return Rectangle(**base)


def expect(fn, *fragments):
    with pytest.raises(SceneError) as info:
        fn()
    msg = str(info.value)
    assert "\n" not in msg
    for f in fragments:
        assert f in msg, (f, msg)
    return msg


def test_perpendicular_message_matches_issue():
    msg = expect(lambda: rect(v=(0.3, 1, 0)))
    assert msg == "rectangle 'floor': u and v are not perpendicular (u·v = 0.3)"


@pytest.mark.parametrize("field", ["center", "u", "v"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_rectangle_non_finite(field, bad):
    vec = {"center": [0.0, 0.0, 0.0], "u": [1.0, 0.0, 0.0], "v": [0.0, 1.0, 0.0]}[field]
    vec[2] = bad
    expect(lambda: rect(**{field: tuple(vec)}), "rectangle 'floor'", f"{field}[2]", "not finite")


def test_rectangle_zero_edges():
    expect(lambda: rect(u=(0, 0, 0)), "rectangle 'floor'", "u is the zero vector")
    expect(lambda: rect(v=(0, 0, 0)), "rectangle 'floor'", "v is the zero vector")


def test_rectangle_wrong_type_and_length():
    expect(lambda: rect(center=(0, "x", 0)), "rectangle 'floor'", "center[1]", "valid number", "'x'")
    expect(lambda: rect(u=(1, 0)), "rectangle 'floor'", "u")
    expect(lambda: rect(material=None), "rectangle 'floor'", "material")


def test_rectangle_unknown_field():
    expect(lambda: rect(colour=3), "rectangle 'floor'", "colour", "Extra inputs")


def test_names_and_roles():
    expect(lambda: rect(name=""), "name")
    expect(lambda: rect(name="has space"), "name")
    expect(lambda: rect(role="patchy"), "role", "'patchy'")


@pytest.mark.parametrize("value", [-0.01, 1.01, math.nan, math.inf])
def test_diffuse_reflectance_range(value):
    expect(lambda: Diffuse(reflectance=value), "diffuse material", "reflectance")


def test_diffuse_exactly_one_source():
    expect(lambda: Diffuse(), "exactly one")
    expect(lambda: Diffuse(reflectance=0.5, checks=((0.5,),)), "exactly one")


def test_checks_rules():
    expect(lambda: Diffuse(checks=()), "at least one row")
    expect(lambda: Diffuse(checks=((),)), "at least one row")
    expect(lambda: Diffuse(checks=((0.1, 0.2), (0.3,))), "row 1 has 1 values")
    expect(lambda: Diffuse(checks=((0.1, 1.2),)), "checks[0][1]", "1.2")
    expect(lambda: Diffuse(checks=((0.1, math.nan),)), "checks[0][1]")
    expect(lambda: Diffuse(checks=((0.1, -0.2),)), "checks[0][1]")


def test_nested_material_error_names_parent():
    msg = expect(lambda: rect(material={"type": "diffuse", "reflectance": 2.0}))
    assert msg.startswith("rectangle 'floor': material")


def test_plastic_rules():
    expect(lambda: Plastic(int_ior=0.9), "plastic material", "int_ior must be >= 1")
    expect(lambda: Plastic(ext_ior=math.nan), "ext_ior", "not finite")
    expect(lambda: Plastic(diffuse_reflectance=1.5), "diffuse_reflectance")
    expect(lambda: Plastic(int_ior=1.2, ext_ior=1.3), "int_ior (1.2) must be >= ext_ior (1.3)")


def test_plastic_fresnel_matches_spec():
    p = Plastic()
    assert p.eta == pytest.approx(1.48959, abs=5e-6)
    assert p.normal_fresnel == pytest.approx(0.0387, abs=5e-5)


@pytest.mark.parametrize("radius", [0.0, -1.0, math.nan, math.inf])
def test_sphere_radius(radius):
    expect(lambda: Sphere(name="s", center=(0, 0, 0), radius=radius, material=GREY), "sphere 's'", "radius")


def test_sphere_rejects_check_grid():
    expect(
        lambda: Sphere(name="s", center=(0, 0, 0), radius=1, material=Diffuse(checks=((0.1, 0.2),))),
        "sphere 's'",
        "check grid",
    )


@pytest.mark.parametrize(
    "kw,frag",
    [
        (dict(radius=0.0), "radius must be > 0"),
        (dict(radius=-0.5), "radius must be > 0"),
        (dict(radiance=-1.0), "radiance must be >= 0"),
        (dict(radiance=math.nan), "radiance is not finite"),
        (dict(radiance=math.inf), "radiance is not finite"),
        (dict(center=(0, math.inf, 0)), "center[1] is not finite"),
    ],
)
def test_sphere_light_rules(kw, frag):
    base = dict(name="lamp", center=(0, 0, 0), radius=1.0, radiance=1.0)
    base.update(kw)
    expect(lambda: SphereLight(**base), "sphere light 'lamp'", frag)


def test_environment_rules():
    expect(lambda: UniformEnvironment(radiance=-0.1), "environment", "radiance must be >= 0")
    expect(lambda: UniformEnvironment(radiance=math.inf), "environment", "not finite")


@pytest.mark.parametrize(
    "kw,frag",
    [
        (dict(fov_deg=0), "fov_deg"),
        (dict(fov_deg=180), "fov_deg"),
        (dict(fov_deg=math.nan), "fov_deg is not finite"),
        (dict(width=0), "width"),
        (dict(height=10**6), "height"),
        (dict(target=(0, 0, 5)), "target equals origin"),
        (dict(up=(0, 0, 0)), "up is the zero vector"),
        (dict(up=(0, 0, 1)), "parallel"),
        (dict(fov_axis="z"), "fov_axis"),
        (dict(width=2.5), "width"),
        (dict(shift_x=1e9), "shift_x must lie in [-1, 1] (got 1000000000.0)"),
        (dict(shift_x=-1.0000001), "shift_x must lie in [-1, 1]"),
        (dict(shift_x=math.inf), "shift_x is not finite"),
    ],
)
def test_camera_rules(kw, frag):
    base = dict(CAM)
    base.update(kw)
    expect(lambda: Camera(**base), "camera", frag)


@pytest.mark.parametrize(
    "kw,frag",
    [
        (dict(spp=0), "spp"),
        (dict(max_depth=0), "max_depth"),
        (dict(max_depth=-2), "max_depth"),
        (dict(seed=-1), "seed"),
        (dict(seed=2**31), "seed"),
        (dict(spp=2**24 + 1), "spp must lie in [1, 16777216]"),
        (dict(max_depth=2**16 + 1), "max_depth must be -1 (unlimited) or at most 65536"),
    ],
)
def test_render_hint_rules(kw, frag):
    expect(lambda: RenderHints(**kw), "render", frag)


def test_duplicate_names():
    msg = expect(
        lambda: Scene(
            shapes=(rect(),),
            lights=(SphereLight(name="floor", center=(0, 3, 0), radius=0.1, radiance=1),),
            camera=Camera(**CAM),
        )
    )
    assert "lights[0] sphere light 'floor': name is used twice (also by rectangle 'floor')" in msg


def test_values_are_immutable():
    r = rect(material=Diffuse(checks=((0.1, 0.2),)))
    with pytest.raises(ValidationError, match="frozen"):
        r.center = (1, 2, 3)
    with pytest.raises(ValueError):
        r.material.grid[0, 0] = 0.9
    assert isinstance(r.center, tuple)


def test_replace_revalidates():
    r = rect()
    assert replace(r, center=(1, 2, 3)).center == (1, 2, 3)
    expect(lambda: replace(r, u=(0, 0, 0)), "u is the zero vector")


def test_rectangle_geometry_helpers():
    r = rect(u=(2, 0, 0), v=(0, 0, -3))
    assert r.normal == (0, 1, 0)
    assert r.area == 24
    assert r.point(1, 1) == (2, 0, -3)
    np.testing.assert_allclose(r.cell_center(0, 0, 2, 2), (-1, 0, 1.5))


def test_one_cell_grid_is_uniform():
    assert Diffuse(checks=((0.25,),)) == Diffuse(reflectance=0.25)
    assert Diffuse(checks=((0.25,),)).is_uniform


# --------------------------------------------------------------------------- bounds and several problems at once


def test_bounds_keep_their_edges_valid():
    """The largest allowed values are allowed: the bounds refuse only what lies beyond."""
    for shift in (-1.0, 1.0):
        assert Camera(**CAM, shift_x=shift).shift_x == shift
    assert Camera(**{**CAM, "width": 16384, "height": 1}).width == 16384
    hints = RenderHints(spp=2**24, max_depth=2**16, seed=2**31 - 1)
    assert (hints.spp, hints.max_depth) == (2**24, 2**16)


def test_stereo_eye_windows_are_bounded():
    """An eye's window shift interocular / (4·screen_distance·tan(fov_x/2)) plus shift_x must stay <= 1,
    so every eye() of a valid camera is itself valid."""
    from scene_ir import StereoRig

    tx = math.tan(math.radians(CAM["fov_deg"]) / 2)
    widest = 4 * 2.0 * tx  # eye shift exactly 1 at screen distance 2
    cam = Camera(**CAM, stereo=StereoRig(interocular=widest * 0.999, screen_distance=2.0))
    assert abs(cam.eye("left").shift_x) <= 1.0 and abs(cam.eye("right").shift_x) <= 1.0
    msg = expect(
        lambda: Camera(**CAM, stereo=StereoRig(interocular=widest * 1.001, screen_distance=2.0)),
        "camera: stereo: the eyes' windows are shifted by",
        "interocular too large",
    )
    assert "±1.001" in msg
    expect(lambda: Camera(**CAM, shift_x=0.5, stereo=StereoRig(interocular=widest * 0.6, screen_distance=2.0)), "1.1")


def problems(fn):
    with pytest.raises(SceneError) as info:
        fn()
    err = info.value
    assert str(err).split("\n") == list(err.lines) and len(err.lines) == len(err.problems)
    return str(err).split("\n")


def test_one_object_lists_all_its_problems():
    lines = problems(lambda: Camera(**{**CAM, "fov_deg": 200, "width": 0, "height": 10**6, "shift_x": 3.0}))
    assert lines == [
        "camera: fov_deg must lie in (0, 180) (got 200.0)",
        "camera: width must lie in [1, 16384] (got 0)",
        "camera: height must lie in [1, 16384] (got 1000000)",
        "camera: shift_x must lie in [-1, 1] (got 3.0): beyond, the image window no longer overlaps the centred one",
    ]
    assert problems(lambda: rect(u=(0, 0, 0), v=(0, 0, 0))) == [
        "rectangle 'floor': u is the zero vector (zero-area rectangle)",
        "rectangle 'floor': v is the zero vector (zero-area rectangle)",
    ]
    lines = problems(lambda: Plastic(diffuse_reflectance=2.0, int_ior=0.5))
    assert (
        len(lines) == 2 and "diffuse_reflectance must lie in [0, 1]" in lines[0] and "int_ior must be >= 1" in lines[1]
    )
    lines = problems(lambda: RenderHints(spp=0, max_depth=0, seed=-1))
    assert [line.split(" must")[0] for line in lines] == ["render: spp", "render: max_depth", "render: seed"]


def test_dependent_checks_do_not_pile_up():
    """A value that is already wrong does not give follow-up complaints (NaN is not also out of range)."""
    assert problems(lambda: Camera(**{**CAM, "fov_deg": math.nan})) == ["camera: fov_deg is not finite (nan)"]
    assert problems(lambda: Camera(**{**CAM, "target": (0, 0, 5)})) == [
        "camera: target equals origin (no view direction)"
    ]
    assert problems(lambda: SphereLight(name="lamp", center=(0, 0, 0), radius=math.nan, radiance=-1)) == [
        "sphere light 'lamp': radius is not finite (nan)",
        "sphere light 'lamp': radiance must be >= 0 (got -1.0)",
    ]


def test_scene_lists_problems_in_several_objects():
    bad = dict(CAM, width=0)
    lines = problems(
        lambda: Scene(
            shapes=[
                dict(type="rectangle", name="a", center=(0, 0, 0), u=(0, 0, 0), v=(0, 1, 0), material=GREY),
                dict(type="sphere", name="b", center=(0, 0, 0), radius=-1.0, material=GREY),
                dict(
                    type="sphere",
                    name="c",
                    center=(0, 0, 0),
                    radius=1.0,
                    material=dict(type="diffuse", reflectance=1.5),
                ),
            ],
            camera=bad,
        )
    )
    assert len(lines) == 4, lines
    assert lines[0].startswith("scene: shapes[0] rectangle 'a': u is the zero vector")
    assert lines[1] == "scene: shapes[1] sphere 'b': radius must be > 0 (got -1.0)"
    assert lines[2] == "scene: shapes[2] sphere 'c': material: reflectance must lie in [0, 1] (got 1.5)"
    assert lines[-1] == "scene: camera: width must lie in [1, 16384] (got 0)"


def test_duplicate_names_all_listed():
    lamp = dict(center=(0, 3, 0), radius=0.1, radiance=1)
    lines = problems(
        lambda: Scene(
            shapes=(rect(), rect(name="wall")),
            lights=(SphereLight(name="floor", **lamp), SphereLight(name="wall", **lamp)),
            camera=Camera(**CAM),
        )
    )
    assert (
        len(lines) == 2 and "lights[0] sphere light 'floor'" in lines[0] and "lights[1] sphere light 'wall'" in lines[1]
    )


def test_scene_error_pickles_with_every_problem():
    import pickle

    err = SceneError(
        "room.json", ["camera: width must lie in [1, 16384] (got 0)", "render: spp must lie in [1, 16777216] (got 0)"]
    )
    back = pickle.loads(pickle.dumps(err))
    assert str(back) == str(err) and back.lines == err.lines and len(back.lines) == 2
    assert str(SceneError("a", "b")) == "a: b" and SceneError("a", "b").problems == ("b",)
