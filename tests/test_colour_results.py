"""Colour results (#25): colour bundles (EXR channels, SE, batches, PNG, sidecar) and per-channel comparisons.

Every result here is synthetic: each object of a small room gets a known colour, and B batches add Gaussian noise
of known size, so means, chromaticities and ΔE have true values to test against.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scene_ir.bundle import bundle_paths, read_bundle, rgb_luminance, write_bundle
from scene_ir.colour import cmfs, rgb_to_xyz
from scene_ir.images import read_exr_channels, srgb_encode
from scene_ir.raycast import id_map
from scene_ir.result import RenderResult
from scene_ir.snyder2005 import snyder2005
from scene_ir.stats import channel_region_stats, legend, pixel_stats, region_stats

SIZE = 32
BATCHES = 16
NOISE = 0.05  # per-pixel, per-batch standard deviation (scene units)


@pytest.fixture(scope="module")
def room():
    scene = snyder2005(width=SIZE, height=SIZE)
    return scene, id_map(scene)[0]


def _truth_xyz(scene, ids: np.ndarray, seed: int = 1) -> np.ndarray:
    """(3, H, W) XYZ: every object a random colour of Y in [0.2, 0.8], chromaticity inside the Rec. 709 gamut."""
    rng = np.random.default_rng(seed)
    m = rgb_to_xyz("linear-rec709")
    table = np.zeros((len(scene.objects) + 1, 3))
    for k in range(1, len(table)):
        rgb = rng.uniform(0.1, 0.9, 3)
        table[k] = m @ rgb * (rng.uniform(0.2, 0.8) / (m @ rgb)[1])
    return np.moveaxis(table[ids], -1, 0)


def _channels_of(xyz: np.ndarray, channels: tuple[str, ...]) -> np.ndarray:
    """(C, ...) values of XYZ (axis 0) in ``channels``."""
    if channels == ("X", "Y", "Z"):
        return xyz
    if channels == ("R", "G", "B"):
        return np.einsum("ij,j...->i...", np.linalg.inv(rgb_to_xyz("linear-rec709")), xyz)
    lms = np.linalg.lstsq(cmfs("xyz"), cmfs("lms"), rcond=None)[0]  # an LMS-like linear map of XYZ, enough here
    return np.einsum("ji,j...->i...", lms, xyz)


def make_result(scene, ids, channels=("X", "Y", "Z"), *, seed=1, noise=NOISE, truth=None) -> RenderResult:
    """A colour RenderResult of ``channels``: the truth (XYZ) plus Gaussian noise in B batches."""
    xyz = _truth_xyz(scene, ids, seed) if truth is None else truth
    rng = np.random.default_rng(seed + 100)
    xyz_b = xyz[None] + rng.normal(0.0, noise, (BATCHES, *xyz.shape))
    colour_b = _channels_of(np.moveaxis(xyz_b, 1, 0), channels).swapaxes(0, 1).astype(np.float32)
    y_b = xyz_b[:, 1] if channels != ("R", "G", "B") else rgb_luminance(colour_b)
    y_b = np.asarray(y_b, dtype=np.float32)
    colour, colour_se = pixel_stats(colour_b)
    lum, lum_se = pixel_stats(y_b)
    regions = channel_region_stats(scene, ids, colour_b, channels, None if "Y" in channels else y_b)
    return RenderResult(
        luminance=lum.astype(np.float32),
        ids=ids,
        regions=regions,
        legend=legend(scene),
        stderr=lum_se.astype(np.float32),
        batches=y_b,
        name=f"synthetic-{''.join(channels)}",
        channels=channels,
        colour=colour.astype(np.float32),
        colour_stderr=colour_se.astype(np.float32),
        colour_batches=colour_b,
    )


def _write(tmp_path, name, result, scene):
    paths = bundle_paths(tmp_path / name, error_bars=result.batches is not None)
    return write_bundle(paths, result, scene), paths


# --------------------------------------------------------------------------- bundles


@pytest.mark.parametrize("channels", [("X", "Y", "Z"), ("R", "G", "B"), ("L", "M", "S")])
def test_colour_bundle_round_trip(tmp_path, room, channels):
    """write_bundle then read_bundle gives the same channels, images, errors, batches and regions."""
    scene, ids = room
    res = make_result(scene, ids, channels)
    side, paths = _write(tmp_path, "ref", res, scene)
    exr = read_exr_channels(paths["exr"], separate=True)
    expected = set(channels) | ({"Y"} if channels == ("L", "M", "S") else set())
    assert set(exr) == expected and all(v.dtype == np.float32 for v in exr.values())
    se = read_exr_channels(paths["se"], separate=True)
    assert set(se) == set(channels) | {"Y"}
    batches = read_exr_channels(paths["batches"], separate=True)
    assert set(batches) == {f"B{b}.{c}" for b in range(BATCHES) for c in (*channels, "Y")}
    assert side["channels"] == list(channels)
    back = read_bundle(paths["exr"])
    assert back.channels == channels
    np.testing.assert_array_equal(back.colour, res.colour)
    np.testing.assert_array_equal(back.colour_stderr, res.colour_stderr)
    np.testing.assert_array_equal(back.colour_batches, res.colour_batches)
    np.testing.assert_array_equal(back.stderr, res.stderr)
    np.testing.assert_array_equal(back.batches, res.batches)
    # an RGB file holds no Y: its luminance is Rec. 709 Y of R, G, B, computed again on reading
    np.testing.assert_allclose(back.luminance, res.luminance, rtol=1e-5, atol=1e-6)
    if channels != ("R", "G", "B"):
        np.testing.assert_array_equal(back.luminance, res.luminance)
    assert back.regions == res.regions
    xy = back.regions["walls"].chromaticity
    assert xy is None if channels == ("L", "M", "S") else xy["x"][0] > 0 and xy["y"][1] > 0
    assert back.legend == res.legend


def test_colour_png_is_display_srgb(tmp_path, room):
    """The PNG of an XYZ render is 8-bit sRGB of its linear Rec. 709 colour; an LMS render's PNG is its Y in grey."""
    import imageio.v3 as iio

    scene, ids = room
    res = make_result(scene, ids)
    _, paths = _write(tmp_path, "xyz", res, scene)
    png = iio.imread(paths["png"])
    rgb = _channels_of(res.colour.astype(np.float64), ("R", "G", "B"))
    expected = np.round(srgb_encode(np.moveaxis(rgb, 0, -1)) * 255).astype(np.uint8)
    assert png.shape == (SIZE, SIZE, 3) and png.dtype == np.uint8
    assert np.abs(png.astype(int) - expected).max() <= 1
    lms = make_result(scene, ids, ("L", "M", "S"))
    _, paths = _write(tmp_path, "lms", lms, scene)
    png = iio.imread(paths["png"])
    assert png.shape == (SIZE, SIZE)
    np.testing.assert_array_equal(png, np.round(srgb_encode(lms.luminance) * 255).astype(np.uint8))


def test_grey_bundle_unchanged(tmp_path, room):
    """A grey result writes Y-only files with B0, B1, ... batches and a sidecar without colour keys."""
    scene, ids = room
    rng = np.random.default_rng(3)
    b = (0.5 + rng.normal(0, 0.05, (4, SIZE, SIZE))).astype(np.float32)
    mean, se = pixel_stats(b)
    res = RenderResult(mean.astype(np.float32), ids, region_stats(scene, ids, b), legend(scene), {}, se, b)
    side, paths = _write(tmp_path, "grey", res, scene)
    assert set(read_exr_channels(paths["exr"])) == {"Y"} == set(read_exr_channels(paths["se"]))
    assert set(read_exr_channels(paths["batches"])) == {"B0", "B1", "B2", "B3"}
    assert "channels" not in side and side["units"] == "linear luminance, same scale as the scene's radiances"
    assert all("channels" not in r for r in side["regions"].values())
    back = read_bundle(paths["exr"])
    assert back.channels == ("Y",) and back.colour is None
    np.testing.assert_array_equal(back.batches, b)


# --------------------------------------------------------------------------- comparisons


def _xy(xyz: np.ndarray) -> np.ndarray:
    return xyz[:2] / xyz.sum()


def _object_masks(scene, ids, margin=2):
    from scene_ir.stats import interior, region_masks

    return {n: r for n, r in region_masks(scene, ids, interior(ids, margin)).items() if r.kind == "object"}


def test_chromaticity_from_batches_matches_the_truth(room):
    """Every object's (x, y) ± SE, in the render's region stats and in compare, is within 4 SE of the true (x, y)."""
    from scene_ir.compare import compare

    scene, ids = room
    truth = _truth_xyz(scene, ids, seed=5)
    res = make_result(scene, ids, ("R", "G", "B"), seed=5, noise=0.2)
    masks = _object_masks(scene, ids)
    cmp = compare(scene, res, make_result(scene, ids, ("X", "Y", "Z"), seed=5, noise=0.2), margin=2)
    checked = 0
    for name, reg in masks.items():
        if reg.mask.sum() < 8:
            continue
        true_xy = _xy(truth[:, reg.mask][:, 0])
        for k, key in enumerate("xy"):
            for got, se in (res.regions[name].chromaticity[key], cmp["regions"][name]["chromaticity"]["ref"][key]):
                assert se > 0 and abs(got - true_xy[k]) < 4 * se, (name, key, got, se, true_xy[k])
        checked += 1
    assert checked >= 5


def test_delta_e00_matches_colour_science(room):
    """Two noiseless images of different colours: each region's ΔE₀₀ is colour-science's on the true XYZ, against
    D65 at the brightest non-light object's Y."""
    import colour

    from scene_ir.compare import compare

    scene, ids = room
    ref = make_result(scene, ids, ("X", "Y", "Z"), seed=1, noise=0.0)
    test = make_result(scene, ids, ("R", "G", "B"), seed=2, noise=0.0)
    ta, tb = _truth_xyz(scene, ids, 1), _truth_xyz(scene, ids, 2)
    cmp = compare(scene, ref, test, margin=2)
    masks = _object_masks(scene, ids)
    lights = {o.name for o in scene.lights}
    white_y = max(float(ta[1][r.mask].mean()) for n, r in masks.items() if r.mask.any() and n not in lights)
    white = cmp["colour"]["lab_white"]
    assert white["xy"] == pytest.approx([0.3127, 0.3290]) and white["Y"] == pytest.approx(white_y, rel=1e-6)
    seen = 0
    for name, reg in masks.items():
        if not reg.mask.any():
            continue
        a, b = ta[:, reg.mask][:, 0], tb[:, reg.mask][:, 0]
        labs = [colour.XYZ_to_Lab(v / white_y, np.array([0.3127, 0.3290])) for v in (a, b)]
        expected = colour.delta_E(labs[0], labs[1], method="CIE 2000")
        got = cmp["regions"][name]["chromaticity"]
        assert got["delta_e00"] == pytest.approx(expected, rel=1e-4, abs=1e-4), name
        assert got["delta_xy"] == pytest.approx(math.dist(_xy(a), _xy(b)), rel=1e-4, abs=1e-6)
        seen += expected > 1.0
    assert seen >= 3  # the two images do differ


def test_compare_against_itself_gives_zero(room):
    """A colour result against itself: ΔE₀₀ 0, Δ(x, y) 0 and every channel's z 0 in every region."""
    from scene_ir.compare import compare

    scene, ids = room
    res = make_result(scene, ids, ("X", "Y", "Z"))
    cmp = compare(scene, res, res, margin=2)
    assert cmp["colour"]["compared"] == ["X", "Y", "Z"] and cmp["colour"]["chromaticity"]
    regions = [r for r in cmp["regions"].values() if r["pixels"]]
    assert len(regions) > 5
    for r in regions:
        assert r["chromaticity"]["delta_e00"] == 0.0 and r["chromaticity"]["delta_xy"] == 0.0
        assert all(c["z"] == 0.0 and c["rel_diff_pct"] == 0.0 and c["ref_se"] > 0 for c in r["channels"].values())


def test_lms_against_xyz_compares_y_only_without_chromaticity(room):
    """LMS has no XYZ: the common channel is Y, and no ΔE is made up."""
    from scene_ir.compare import compare

    scene, ids = room
    cmp = compare(scene, make_result(scene, ids, ("L", "M", "S")), make_result(scene, ids), margin=2)
    assert cmp["colour"]["compared"] == ["Y"] and not cmp["colour"]["chromaticity"]
    walls = cmp["regions"]["walls"]
    assert "chromaticity" not in walls and walls["channels"]["Y"]["z"] == pytest.approx(walls["z"])


def _grey_of(res: RenderResult) -> RenderResult:
    return RenderResult(res.luminance, res.ids, {}, res.legend, {}, res.stderr, res.batches, name="grey")


def test_grey_against_colour_compares_y_only(room):
    """A grey reference against a colour test: Y only, said so; the luminance comparison is the grey one."""
    from scene_ir.compare import compare, region_table

    scene, ids = room
    res = make_result(scene, ids)
    grey = _grey_of(res)
    mixed = compare(scene, grey, res, margin=2)
    plain = compare(scene, grey, _grey_of(res), margin=2)
    assert "colour" not in plain and mixed["colour"]["compared"] == ["Y"]
    assert "grey" in mixed["colour"]["note"] and mixed["colour"]["ref_channels"] == ["Y"]
    assert mixed["regions"] == plain["regions"]
    assert "ΔE00" not in region_table(mixed)[0] and region_table(mixed) == region_table(plain)


def test_cli_compare_of_two_colour_bundles_prints_delta_e(tmp_path, room, capsys):
    """scene-ir compare on two XYZ bundles: the table has ΔE00 and Δ(x,y) columns, the JSON the white."""
    from scene_ir.scenefile import save
    from scene_ir_app.cli import main

    scene, ids = room
    save(scene, tmp_path / "scene.json")
    _write(tmp_path, "ref", make_result(scene, ids, seed=1), scene)
    _write(tmp_path, "test", make_result(scene, ids, ("R", "G", "B"), seed=2), scene)
    code = main(
        ["compare", str(tmp_path / "ref.exr"), str(tmp_path / "test.exr"), "--scene", str(tmp_path / "scene.json")]
        + ["-o", str(tmp_path / "cmp")]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    header = next(line for line in out.splitlines() if "region" in line and "pixels" in line)
    assert "ΔE00" in header and "Δ(x,y)" in header
    walls = next(line for line in out.splitlines() if line.split()[:1] == ["walls"])
    data = json.loads((tmp_path / "cmp.json").read_text())
    e = data["regions"]["walls"]["chromaticity"]["delta_e00"]
    assert f"{e:.2f}" in walls.split()[-2] and e > 1.0
    assert data["colour"]["lab_white"]["rule"].startswith("CIE D65")


def test_colour_bundle_missing_a_channel_is_one_line(tmp_path, room, capsys):
    """A sidecar naming X, Y, Z beside an EXR of Y only: compare says which file lacks which channel, exit 2."""
    from scene_ir.images import write_exr
    from scene_ir.scenefile import save
    from scene_ir_app.cli import main

    scene, ids = room
    save(scene, tmp_path / "scene.json")
    res = make_result(scene, ids)
    _, paths = _write(tmp_path, "ref", res, scene)
    write_exr(paths["exr"], res.luminance)
    code = main(
        ["compare", str(paths["exr"]), str(paths["exr"]), "--scene", str(tmp_path / "scene.json")]
        + ["-o", str(tmp_path / "cmp")]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {paths['exr']}: has no 'X' channel"), err
    assert not (tmp_path / "cmp.json").exists()
