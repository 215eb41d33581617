"""Colour results (#25): colour bundles (EXR channels, SE, batches, PNG, sidecar) and per-channel comparisons.

Every result here is synthetic: each object of a small room gets a known colour, and B batches add Gaussian noise
of known size, so means, chromaticities and ΔE have true values to test against.
"""

from __future__ import annotations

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
