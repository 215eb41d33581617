"""The light bake and the preview in colour (issue #29, ask 1): RGB channels, spectral bands, ``--channels``.

* A grey scene written in colour (RGB (v, v, v) albedos and equal-energy-white lights, or flat spectra) previews
  as the grey scene: the same Y per region within 1e-6, and X, Z in the equal-energy white's ratio to Y.
* The spectral bake's band count meets its goals on the ColorChecker (and one band fewer does not).
* A coloured room's preview writes a colour bundle that reads back; LMS of an RGB scene is refused in one line.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, SphereLight, UniformEnvironment
from scene_ir.bake import SPECTRAL_BANDS, BakeSettings, bake_channels, bake_key, cached_bake
from scene_ir.bake.bands import measured_error
from scene_ir.bake.channels import white
from scene_ir.bundle import read_bundle, rgb_luminance
from scene_ir.colour import rgb_to_xyz, xyz
from scene_ir.colour_room import coloured_room
from scene_ir.ir import Plastic, PointLight, Sphere
from scene_ir.scenefile import from_data, save, to_data
from scene_ir_app import cli

GRID = ((0.2, 0.7), (0.5, 0.35))


def grey_scene(size: int = 32) -> Scene:
    """A checked floor, a back wall, a plastic sphere, a sphere light, a point light and an environment."""
    floor = Rectangle(
        name="floor", center=(0, 0, 0), u=(1, 0, 0), v=(0, 0, -1), material=Diffuse(checks=GRID), role="wall"
    )
    wall = Rectangle(
        name="wall", center=(0, 1, -1), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.6), role="wall"
    )
    ball = Sphere(name="ball", center=(-0.3, 0.25, -0.3), radius=0.25, material=Plastic(diffuse_reflectance=0.4))
    return Scene(
        name="corner",
        shapes=(floor, wall, ball),
        lights=(
            SphereLight(name="lamp", center=(0.3, 1.2, 0.2), radius=0.15, radiance=100.0),
            PointLight(name="spot", position=(-0.5, 1.5, 0.5), intensity=2.0),
        ),
        environment=UniformEnvironment(radiance=0.1),
        camera=Camera(origin=(0, 2.2, 1.6), target=(0, 0, -0.2), fov_deg=55, width=size, height=size),
    )


def recoloured(scene: Scene, reflectance, light) -> Scene:
    """``scene`` with every albedo v replaced by ``reflectance(v)`` and every light value v by ``light(v)``."""
    d = to_data(scene)
    for shape in d["shapes"]:
        m = shape["material"]
        for key in ("reflectance", "diffuse_reflectance"):
            if isinstance(m.get(key), float | int):
                m[key] = reflectance(m[key])
        if m.get("checks") is not None:
            m["checks"] = [[reflectance(v) for v in row] for row in m["checks"]]
    for lt in d["lights"]:
        for key in ("radiance", "intensity", "irradiance"):
            if key in lt:
                lt[key] = light(lt[key])
    d["environment"]["radiance"] = light(d["environment"]["radiance"])
    d["version"] = 2
    return from_data(d)


def _e_white_rgb(v: float) -> list[float]:
    return [float(c) for c in np.linalg.solve(rgb_to_xyz("linear-rec709"), xyz(v))]


def _flat(v: float) -> dict:
    return {"spectrum": [[380.0, v], [780.0, v]]}


@pytest.fixture(scope="module")
def grey_preview():
    s = grey_scene()
    return s, pv.render_preview(s)


def _assert_grey_equivalent(grey, colour) -> None:
    assert colour.channels == ("X", "Y", "Z")
    e = white("XYZ")
    for name, stat in grey.regions.items():
        if not stat.pixels or not stat.mean:
            continue
        c = colour.regions[name]
        assert c.mean == pytest.approx(stat.mean, rel=1e-6, abs=1e-9), name
        assert c.channels["X"][0] / c.channels["Y"][0] == pytest.approx(e[0] / e[1], rel=1e-6), name
        assert c.channels["Z"][0] / c.channels["Y"][0] == pytest.approx(e[2] / e[1], rel=1e-6), name
    np.testing.assert_allclose(colour.luminance, grey.luminance, rtol=1e-5, atol=1e-7)


def test_rgb_grey_scene_previews_as_the_grey_one(grey_preview):
    grey, g = grey_preview
    s = recoloured(grey, lambda v: {"rgb": [v, v, v]}, lambda v: {"rgb": _e_white_rgb(v)})
    assert s.colour_model == "rgb"
    _assert_grey_equivalent(g, pv.render_preview(s))


def test_flat_spectral_scene_previews_as_the_grey_one(grey_preview):
    grey, g = grey_preview
    s = recoloured(grey, _flat, lambda v: {**_flat(1.0), "luminance": v})
    assert bake_channels(s).n == SPECTRAL_BANDS
    _assert_grey_equivalent(g, pv.render_preview(s))


def test_grey_scene_as_rgb_has_rec709_luminance(grey_preview):
    grey, g = grey_preview
    r = pv.render_preview(grey, channels="RGB")
    assert r.channels == ("R", "G", "B")
    np.testing.assert_array_equal(r.luminance, rgb_luminance(r.colour))
    np.testing.assert_allclose(r.luminance, g.luminance, rtol=1e-5, atol=1e-7)
    assert any(a.key == "colour-grey" for a in r.approximations)


def test_band_count_meets_its_goals_and_one_fewer_does_not():
    """ColorChecker × (3000 K, D65), one and two bounces: (x, y) within 0.001 and Y within 0.3% of 1 nm."""
    errs = measured_error(SPECTRAL_BANDS)
    assert set(errs) == {(lt, b) for lt in ("3000 K", "D65") for b in ("one", "two")}
    for case, (dxy, dy) in errs.items():
        assert dxy < 1e-3 and dy < 3e-3, (case, dxy, dy)
    fewer = measured_error(SPECTRAL_BANDS - 1).values()
    assert any(dxy >= 1e-3 or dy >= 3e-3 for dxy, dy in fewer)


def test_bake_key_changes_only_for_colour():
    s = grey_scene()
    rgb = recoloured(s, lambda v: {"rgb": [v, v, v]}, lambda v: {"rgb": _e_white_rgb(v)})
    assert bake_channels(s).key() is None  # grey keys are computed as before colour
    assert bake_channels(rgb).key() == {"model": "rgb", "channels": 3}
    assert bake_key(rgb, BakeSettings()) != bake_key(s, BakeSettings())


def test_colour_bake_cache_round_trip(tmp_path):
    s = coloured_room("rgb", width=16, height=16)
    b, hit = cached_bake(s, tmp_path)
    again, hit2 = cached_bake(s, tmp_path)
    assert (hit, hit2) == (False, True)
    assert again.channels == b.channels and b.faces[0].indirect.shape[1:] == (3,)
    for f, g in zip(b.faces, again.faces, strict=True):
        np.testing.assert_array_equal(f.indirect, g.indirect)


@pytest.mark.parametrize("form", ["rgb", "spectral"])
def test_coloured_room_preview_writes_an_xyz_bundle(form, tmp_path, capsys):
    path = tmp_path / "room.json"
    save(coloured_room(form, width=24, height=24), path)
    assert cli.main(["preview", str(path), "-o", str(tmp_path / "p"), "--no-cache"]) == 0
    back = read_bundle(tmp_path / "p.exr")
    assert back.channels == ("X", "Y", "Z")
    np.testing.assert_array_equal(back.luminance, back.colour[1])
    side = json.loads((tmp_path / "p.json").read_text())
    floor = side["regions"]["floor"]
    assert floor["chromaticity"]["x"][0] > 0.5  # an orange floor under 3000 K lamps
    items = [a["item"] for a in side["approximations"]]
    assert f"colour ({'RGB' if form == 'rgb' else 'spectral'} scene)" in items


def test_lms_of_an_rgb_scene_is_refused_in_one_line(tmp_path, capsys):
    path = tmp_path / "room.json"
    save(coloured_room("rgb", width=8, height=8), path)
    out = tmp_path / "out"
    out.mkdir()
    code = cli.main(["preview", str(path), "-o", str(out / "p"), "--channels", "LMS", "--no-cache"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("error: channels:") and "LMS" in err[0] and "spectra" in err[0]
    assert list(out.iterdir()) == []


def test_lms_of_a_spectral_scene_has_luminance(tmp_path):
    s = coloured_room("spectral", width=12, height=12)
    r = pv.render_preview(s, channels="LMS", cache_dir=tmp_path)
    x = pv.render_preview(s, channels="XYZ", cache_dir=tmp_path)
    assert x.meta.bake_cache == "hit"
    assert r.channels == ("L", "M", "S")
    np.testing.assert_array_equal(r.luminance, x.luminance)
