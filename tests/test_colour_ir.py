"""Colour values in the IR (issue #25, ask 1): every form, the conventions, the version, bad values in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scene_ir import scenefile as sf
from scene_ir.colour import (
    GRID_NM,
    cmfs,
    colour_model,
    integrate,
    luminance,
    require_grey,
    scaled_colour,
    spectrum_on_grid,
    xyz,
)
from scene_ir.errors import SceneError
from scene_ir.ir import Diffuse, Plastic, PointLight, SphereLight, UniformEnvironment
from scene_ir.snyder2005 import snyder2005

FLAT = [[380.0, 0.4], [780.0, 0.4]]


def _coloured(room_data: dict, where: str = "floor", value=None) -> dict:
    d = json.loads(json.dumps(room_data))
    d["version"] = 2
    d["shapes"][0]["material"]["checks"][0][0] = value or {"rgb": [0.8, 0.2, 0.1]}
    return d


@pytest.fixture(scope="module")
def room_data() -> dict:
    return sf.to_data(snyder2005())


def test_grey_is_unchanged(room_data):
    scene = sf.from_data(room_data)
    assert scene.version == 1 and scene.colour_model == "mono"
    assert sf.to_data(scene) == room_data
    require_grey(scene, "the preview")  # no error


@pytest.mark.parametrize(
    "value, model",
    [
        ({"rgb": [0.8, 0.2, 0.1]}, "rgb"),
        ({"rgb": [0.8, 0.2, 0.1], "space": "linear-rec2020"}, "rgb"),
        ({"spectrum": FLAT}, "spectral"),
    ],
)
def test_colour_round_trips_and_says_version_2(room_data, value, model):
    scene = sf.from_data(_coloured(room_data, value=value))
    assert scene.version == 2 and scene.colour_model == model
    again = sf.loads(sf.dumps(scene))
    assert again == scene and sf.scene_hash(again) == sf.scene_hash(scene)


def test_colour_in_a_version_1_file_is_refused(room_data):
    d = _coloured(room_data)
    d["version"] = 1
    with pytest.raises(
        SceneError, match=r"version: rectangle 'floor' material\.checks\[0\]\[0\] is a colour, which needs version 2"
    ):
        sf.from_data(d)


def test_python_api_sets_version_2():
    light = PointLight(name="p", position=(0, 0, 0), intensity={"blackbody": 3000})
    assert colour_model(light.intensity) == "spectral"


@pytest.mark.parametrize(
    "value, message",
    [
        ({"rgb": [0.5, -0.1, 0.2]}, r"rgb\[1\] must be >= 0"),
        ({"rgb": [0.5, 1.1, 0.2]}, r"rgb\[1\] must be <= 1"),
        ({"rgb": [0.5, 0.1, 0.2], "space": "adobe-rgb"}, r"reflectance\.space: Input should be 'linear-rec709'"),
        ({"spectrum": [[400, 0.5], [390, 0.5], [780, 0.5]]}, r"wavelengths must increase"),
        ({"spectrum": [[400, 0.5], [780, 0.5]]}, r"covers 400-780 nm; it must cover at least 380-780 nm"),
        ({"spectrum": [[380, 0.5], [780, 1.5]]}, r"values\[1\] must be <= 1"),
        ({"spectrum": [[380, 0.5], [780, -0.5]]}, r"values\[1\] must be >= 0"),
        ({"blackbody": 3000}, r"a reflectance is a number.*illuminants are lights"),
        ("red", r"a reflectance is a number"),
    ],
)
def test_bad_reflectance_is_one_line_naming_the_field(value, message):
    with pytest.raises(SceneError, match=message) as err:
        Diffuse(reflectance=value)
    assert "\n" not in str(err.value) and "reflectance" in str(err.value)


def test_bad_light_values_name_the_field():
    with pytest.raises(SceneError, match=r"sphere light 'lamp': radiance: blackbody must be a temperature"):
        SphereLight(name="lamp", center=(0, 0, 0), radius=1, radiance={"blackbody": 10})
    with pytest.raises(SceneError, match=r"point light 'p': intensity: luminance\[0\] must be >= 0"):
        PointLight(name="p", position=(0, 0, 0), intensity={"illuminant": "D65", "luminance": -1})
    with pytest.raises(SceneError, match=r"environment: radiance.illuminant: Input should be 'D65', 'A' or 'E'"):
        UniformEnvironment(radiance={"illuminant": "F2"})


def test_every_error_of_a_file_is_reported(room_data):
    d = _coloured(room_data, value={"rgb": [2.0, 0.1, 0.1]})
    d["lights"][0]["radiance"] = {"blackbody": 1.0}
    with pytest.raises(SceneError) as err:
        sf.from_data(d)
    lines = str(err.value).splitlines()
    assert len(lines) == 2 and "rgb[0] must be <= 1" in lines[0] and "blackbody must be" in lines[1]


def test_flat_spectrum_grey_and_white_rgb_have_the_same_luminance():
    # Y conventions: a number, RGB (v, v, v) and a flat spectrum of v all have Y = v; a light's spectrum is
    # scaled to its luminance, so that E at luminance 5 is the grey light 5.
    assert luminance(0.4) == 0.4
    assert luminance(Diffuse(reflectance={"rgb": [0.4, 0.4, 0.4]}).reflectance) == pytest.approx(0.4, rel=1e-12)
    assert luminance(Diffuse(reflectance={"spectrum": FLAT}).reflectance) == pytest.approx(0.4, rel=1e-12)
    lamp = PointLight(name="p", position=(0, 0, 0), intensity={"illuminant": "E", "luminance": 5.0})
    np.testing.assert_allclose(spectrum_on_grid(lamp.intensity), 5.0, rtol=1e-12)
    np.testing.assert_allclose(xyz(lamp.intensity), xyz(5.0), rtol=1e-12)
    for named in (
        {"blackbody": 2856.0},
        {"illuminant": "A"},
        {"illuminant": "D65"},
        {"spectrum": [[380, 1], [780, 9]]},
    ):
        light = PointLight(name="p", position=(0, 0, 0), intensity={**named, "luminance": 3.0})
        assert luminance(light.intensity) == pytest.approx(3.0, rel=1e-12)


def test_chromaticities_of_the_named_lights_come_from_the_standard_observer():
    def xy(v):
        x, y, z = xyz(v)
        return x / (x + y + z), y / (x + y + z)

    light = lambda spec: PointLight(name="p", position=(0, 0, 0), intensity=spec).intensity  # noqa: E731
    np.testing.assert_allclose(xy(light({"illuminant": "D65"})), (0.3127, 0.3290), atol=2e-4)
    np.testing.assert_allclose(xy(light({"illuminant": "A"})), (0.4476, 0.4074), atol=2e-4)
    np.testing.assert_allclose(xy(light({"blackbody": 2856.0})), (0.4476, 0.4074), atol=5e-4)
    np.testing.assert_allclose(xy(light({"rgb": [1, 1, 1]})), (0.3127, 0.3290), atol=1e-4)
    assert cmfs("lms").shape == (len(GRID_NM), 3) and integrate(np.ones_like(GRID_NM), "lms").min() > 0


def test_rgb_spaces_convert_exactly():
    m = Diffuse(reflectance={"rgb": [0.2, 0.5, 0.3], "space": "linear-rec2020"}).reflectance
    back = m.in_space("linear-rec709")
    np.testing.assert_allclose(Diffuse(reflectance={"rgb": [0, 0, 0]}).reflectance.in_space(), 0)
    from scene_ir.colour import rgb_to_xyz

    np.testing.assert_allclose(rgb_to_xyz("linear-rec709") @ back, m.xyz(), rtol=1e-12)


def test_scaling_a_light_keeps_its_form():
    assert scaled_colour(2.0, 3.0) == 6.0
    rgb = PointLight(name="p", position=(0, 0, 0), intensity={"rgb": [1, 2, 3]})
    assert scaled_colour(rgb.intensity, 2.0).rgb == (2.0, 4.0, 6.0)
    bb = PointLight(name="p", position=(1, 0, 0), intensity={"blackbody": 3000, "luminance": 2})
    moved = bb.moved((0, 0, 0), 2.0)
    assert moved.intensity.luminance == 8.0 and moved.intensity.blackbody == 3000


def test_grey_only_steps_refuse_colour_in_one_line(room_data):
    scene = sf.from_data(_coloured(room_data))
    with pytest.raises(
        SceneError, match=r"^rectangle 'floor': material\.checks\[0\]\[0\] is RGB; the preview draws grey"
    ):
        require_grey(scene, "the preview")
    with pytest.raises(SceneError, match="has colour; this step reads grey albedos only"):
        scene.shapes[0].material.grid  # noqa: B018
    assert scene.shapes[0].material.luminance_grid[0, 0] == pytest.approx(
        0.2126 * 0.8 + 0.7152 * 0.2 + 0.0722 * 0.1, abs=1e-4
    )


def test_plastic_takes_colour():
    p = Plastic(diffuse_reflectance={"rgb": [0.1, 0.2, 0.3]})
    assert colour_model(p.diffuse_reflectance) == "rgb"
    with pytest.raises(SceneError, match=r"plastic material: diffuse_reflectance: rgb\[2\] must be <= 1"):
        Plastic(diffuse_reflectance={"rgb": [0.1, 0.2, 3]})


def test_coloured_room_forms():
    from scene_ir.colour_room import WALL_COLOURS, checker_spectrum, coloured_room

    spectral, rgb = coloured_room("spectral"), coloured_room("rgb")
    assert (spectral.colour_model, rgb.colour_model) == ("spectral", "rgb")
    assert sf.loads(sf.dumps(spectral)) == spectral and sf.loads(sf.dumps(rgb)) == rgb
    # the RGB form's light is the spectral light's XYZ exactly; a wall's RGB keeps white at (1, 1, 1)
    np.testing.assert_allclose(xyz(rgb.lights[0].radiance), xyz(spectral.lights[0].radiance), rtol=1e-9)
    roof = rgb.get("roof").material.reflectance.rgb
    flat = [[380.0, 0.9], [780.0, 0.9]]
    from scene_ir.colour_room import _rgb_reflectance

    np.testing.assert_allclose(_rgb_reflectance(tuple(map(tuple, flat)))["rgb"], 0.9, rtol=1e-9)
    assert min(roof) > 0.8 and len(checker_spectrum(WALL_COLOURS["floor"])) == 37


def test_colour_twin_means_the_same_light():
    from scene_ir.colour_room import colour_twin

    grey = snyder2005()
    for model in ("rgb", "spectral"):
        twin = colour_twin(grey, model)
        assert twin.colour_model == model and twin.version == 2
        for a, b in zip(grey.lights, twin.lights, strict=True):
            assert luminance(b.radiance) == pytest.approx(a.radiance, rel=1e-12)
        np.testing.assert_allclose(xyz(twin.environment.radiance), xyz(grey.environment.radiance), rtol=1e-12)
        np.testing.assert_allclose(twin.shapes[0].material.luminance_grid, grey.shapes[0].material.grid, rtol=1e-12)
