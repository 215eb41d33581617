"""The comparison response per channel (issue #25 ask 4): RGB scenes per R, G, B, spectral scenes per band."""

from __future__ import annotations

import json

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters.mitsuba.response import render_response
from scene_ir import replace
from scene_ir.colour import GRID_NM, RGBReflectance, SampledReflectance
from scene_ir.raycast import id_map
from scene_ir.response import RESPONSE_BANDS, colour_factors, parse_reflectance, synthesize_colour
from scene_ir.snyder2005 import snyder2005
from scene_ir.stats import mean_se
from scene_ir_app.cli import main

SIZE, SPP, BATCHES = 16, 256, 8
RGB_LIGHT = {"rgb": [3.5, 2.5, 1.2]}
BLACKBODY = {"blackbody": 3000, "luminance": 3.0}
ORANGE = SampledReflectance(spectrum=((380, 0.05), (500, 0.08), (580, 0.45), (650, 0.7), (780, 0.75)))


def coloured(light, standard, patch=1.0, size=SIZE):
    """The room, its left lamp ``light``, the standard patch ``standard`` and the comparison patch ``patch``."""
    room = snyder2005(width=size, height=size, spp=SPP)
    values = {"standard": standard, "comparison": patch}
    shapes = tuple(
        replace(s, material=replace(s.material, reflectance=values[s.name])) if s.name in values else s
        for s in room.shapes
    )
    return replace(room, shapes=shapes, lights=(replace(room.lights[0], radiance=light), *room.lights[1:]), version=2)


def patch_z(scene, synth, direct):
    """Per channel: z of the comparison patch's synthesised mean against the direct render's (SE of both)."""
    ids, _ = id_map(scene)
    k = 1 + [o.name for o in scene.objects].index("comparison")
    mask = ids == k
    out = {}
    for c, name in enumerate(direct.channels):
        m, se = mean_se(synth[:, c][:, mask].mean(axis=1))
        rm, rse = mean_se(direct.colour_batches[:, c][:, mask].mean(axis=1))
        out[name] = ((m - rm) / np.hypot(se, rse), m, se, rm, rse)
    return out


@pytest.fixture(scope="module")
def rgb_response():
    scene = coloured(RGB_LIGHT, RGBReflectance(rgb=(0.2, 0.5, 0.8)))
    return scene, render_response(scene, spp=SPP, batches=BATCHES, seed=5, notice=lambda m: None)


@pytest.mark.slow
def test_rgb_response_sums_to_the_image(rgb_response):
    """At the rendered reflectance the synthesis is the image itself (to rounding): C_k per R, G, B."""
    scene, (result, resp) = rgb_response
    assert result.meta["variant"].endswith("_rgb") and resp.batches.shape == (BATCHES, 4, 3, SIZE, SIZE)
    rec = resp.to_json()
    chans, y = synthesize_colour(resp.batches, rec, colour_factors(rec, 1.0)[0])
    np.testing.assert_allclose(chans, result.colour_batches, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(y, result.batches, rtol=1e-5, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("rgb", [(0.9, 0.3, 0.1), (0.1, 0.6, 0.35)])
def test_rgb_synthesis_matches_direct_render(rgb_response, rgb):
    """Two RGB reflectances: the synthesised patch agrees with a direct render within 3 SE per channel."""
    scene, (_, resp) = rgb_response
    rec = resp.to_json()
    value = RGBReflectance(rgb=rgb)
    synth, _ = synthesize_colour(resp.batches, rec, colour_factors(rec, value)[0])
    at = coloured(RGB_LIGHT, RGBReflectance(rgb=(0.2, 0.5, 0.8)), value)
    direct = em.render_reference(at, spp=SPP, batches=BATCHES, seed=40, notice=lambda m: None)
    z = patch_z(at, synth, direct)
    print(
        f"rgb {rgb}:",
        {c: f"z {v[0]:+.2f} synth {v[1]:.4f}±{v[2]:.4f} direct {v[3]:.4f}±{v[4]:.4f}" for c, v in z.items()},
    )
    assert all(abs(v[0]) < 3 for v in z.values()), z


@pytest.mark.slow
def test_spectral_synthesis_matches_direct_render():
    """A spectral scene: per band; the synthesis at R0 is the image, at a spectral R it agrees with a direct render."""
    scene = coloured(BLACKBODY, ORANGE)
    result, resp = render_response(scene, spp=SPP, batches=BATCHES, seed=6, notice=lambda m: None)
    assert result.meta["variant"].endswith("_spectral")
    assert resp.batches.shape == (BATCHES, 4, 3 * RESPONSE_BANDS, SIZE, SIZE)
    rec = resp.to_json()
    same, _ = synthesize_colour(resp.batches, rec, colour_factors(rec, 1.0)[0])
    np.testing.assert_allclose(same, result.colour_batches, rtol=1e-4, atol=1e-6)
    green = SampledReflectance(spectrum=((380, 0.1), (480, 0.2), (530, 0.6), (600, 0.25), (780, 0.15)))
    synth, _ = synthesize_colour(resp.batches, rec, colour_factors(rec, green)[0])
    at = coloured(BLACKBODY, ORANGE, green)
    direct = em.render_reference(at, spp=SPP, batches=BATCHES, seed=41, notice=lambda m: None)
    z = patch_z(at, synth, direct)
    print(
        "spectral:",
        {c: f"z {v[0]:+.2f} synth {v[1]:.4f}±{v[2]:.4f} direct {v[3]:.4f}±{v[4]:.4f}" for c, v in z.items()},
    )
    assert all(abs(v[0]) < 3 for v in z.values()), z


def test_factors():
    """RGB factors are (ρ/ρ0)^k; band factors of a flat R are flat; a grey response takes a grey value only."""
    rgb = {"channels": ["C0", "C1", "C2", "C3"], "split": "RGB", "reflectance0": {"rgb": [0.5, 0.25, 1.0]}}
    f, approx = colour_factors(rgb, RGBReflectance(rgb=(0.25, 0.5, 0.5)))
    np.testing.assert_allclose(f, np.array([0.5, 2.0, 0.5])[None, :] ** np.arange(4)[:, None])
    assert approx == []
    _, approx = colour_factors(rgb, ORANGE)
    assert len(approx) == 1
    bands = {**rgb, "split": "bands", "bands": 4, "film_bands": ["X", "Y", "Z"], "reflectance0": 0.5}
    f, _ = colour_factors(bands, 0.25)
    np.testing.assert_allclose(f, np.repeat(0.5 ** np.arange(4)[:, None], 12, axis=1))
    f, _ = colour_factors(bands, ORANGE)
    assert f.shape == (4, 12) and f[1, -2] > f[1, 1]  # the orange is redder than it is blue
    with pytest.raises(Exception, match="RGB but the response is spectral"):
        colour_factors(bands, RGBReflectance(rgb=(0.2, 0.2, 0.2)))
    with pytest.raises(Exception, match="luminance"):
        colour_factors({**rgb, "split": "Y", "reflectance0": 1.0}, ORANGE)
    assert np.all(ORANGE.on_grid() >= 0) and len(GRID_NM) == 471


def test_parse_reflectance(tmp_path):
    spec = tmp_path / "orange.json"
    spec.write_text(json.dumps({"spectrum": [list(p) for p in ORANGE.spectrum]}))
    assert parse_reflectance("0.4") == 0.4
    assert isinstance(parse_reflectance("0.1,0.2,0.3"), RGBReflectance)
    assert isinstance(parse_reflectance(str(spec)), SampledReflectance)
    assert isinstance(parse_reflectance('{"rgb": [0.1, 0.2, 0.3], "space": "linear-rec2020"}'), RGBReflectance)


@pytest.mark.parametrize(
    "args",
    [
        ["--reflectance", "0.1,1.5,0.2"],
        ["--reflectance", "0.1,0.2"],
        ["--reflectance", '{"spectrum": [[400, 0.2], [700, 0.5]]}'],
        ["--reflectance", "no-such-file.json"],
        ["--reflectance", "{bad"],
        ["--reflectance", "0.3", "--albedo", "0.3"],
        [],
    ],
)
def test_bad_reflectance_is_one_line(tmp_path, capsys, args):
    code = main(["comparison", str(tmp_path / "ref"), *args, "-o", str(tmp_path / "bad")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: "), err
    assert not list(tmp_path.glob("bad*"))


@pytest.mark.slow
def test_cli_colour_comparison(tmp_path, capsys):
    """render --comparison-response of an RGB scene, then comparison --reflectance: X, Y, Z with SE and regions."""
    from scene_ir.images import read_exr_channels
    from scene_ir.scenefile import save

    path = tmp_path / "s.json"
    save(coloured(RGB_LIGHT, RGBReflectance(rgb=(0.2, 0.5, 0.8)), size=12), path)
    out = tmp_path / "ref"
    assert (
        main(["render", str(path), "-o", str(out), "--comparison-response", "--quiet", "--batches", "4", "--spp", "16"])
        == 0
    )
    side = json.loads((tmp_path / "ref.json").read_text())["comparison_response"]
    assert side["split"] == "RGB" and side["components"] == ["R", "G", "B"]
    assert main(["comparison", str(out), "--reflectance", "0.9,0.3,0.1", "-o", str(tmp_path / "img")]) == 0
    assert set(read_exr_channels(tmp_path / "img.exr", separate=True)) == {"X", "Y", "Z"}
    assert "B3.Z" in read_exr_channels(tmp_path / "img.batches.exr", separate=True)
    meta = json.loads((tmp_path / "img.json").read_text())
    assert meta["channels"] == ["X", "Y", "Z"] and "x" in meta["regions"]["comparison"]["chromaticity"]
    assert main(["comparison", str(out), "--albedo", "0.5", "-o", str(tmp_path / "flat")]) == 0
    capsys.readouterr()
    bad = '{"spectrum": [[380, 0.2], [780, 1.4]]}'
    assert main(["comparison", str(out), "--reflectance", bad, "-o", str(tmp_path / "bad")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not list(tmp_path.glob("bad*"))
