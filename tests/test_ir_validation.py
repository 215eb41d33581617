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
