"""Colour displays (#25 ask 5): XYZ -> drive codes -> XYZ accuracy, gamut clipping counts, spectral and
chromaticity descriptions agree, per-gun LUTs, bad files in one line, and a study's colour display images."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scene_ir import SceneError
from scene_ir.display import cd_of_drive, drive_to_xyz, drive_values, load_display, parse_display, to_cd, xyz_to_drive
from scene_ir.display_colour import ColourDisplay, read_rgb16_png, to_xyz_cd
from scene_ir.images import write_exr
from scene_ir.result import RenderResult
from scene_ir_app.study_display import drive_image, write_display
from scene_ir_app.study_runner import StudyResult
from tests.helpers import run_cli

SRGB = {"R": [0.64, 0.33], "G": [0.30, 0.60], "B": [0.15, 0.06]}


def chroma_display(bits=10, gamma=2.2, black=0.3, **extra) -> dict:
    d = {"primaries": SRGB, "white": {"x": 0.3127, "y": 0.3290, "cd_m2": 120.0}, "black_cd_m2": black}
    return {**d, "bit_depth": bits, "gamma": gamma, **extra}


def xy_of(xyz: np.ndarray) -> np.ndarray:
    return xyz[..., :2] / xyz.sum(axis=-1, keepdims=True)


def errors(d: ColourDisplay, xyz: np.ndarray) -> tuple[float, float]:
    """(worst relative Y error, worst (x, y) error) of XYZ after encoding to codes and decoding."""
    codes, rec = xyz_to_drive(d, xyz)
    assert rec["out_of_gamut"] == 0 and codes.dtype == np.uint16 and codes.shape == xyz.shape
    back = drive_to_xyz(d, codes)
    y_err = float(np.max(np.abs(back[..., 1] / xyz[..., 1] - 1)))
    return y_err, float(np.max(np.abs(xy_of(back) - xy_of(xyz))))


def in_gamut_xyz(d: ColourDisplay, n=4000, seed=1) -> np.ndarray:
    """XYZ (cd/m²) of random gun intensities in [0.05, 1]: in-gamut colours from dim to the full white."""
    guns = np.random.default_rng(seed).uniform(0.05, 1.0, (n, 1, 3))
    guns[:3, 0] = [[1, 1, 1], [1, 0.05, 0.05], [0.05, 0.05, 1]]
    return d.black_xyz + guns @ d.matrix.T


@pytest.mark.parametrize("bits", [10, 16])
@pytest.mark.parametrize("gamma", [2.2, [2.0, 2.4, 1.8]])
def test_decoded_xyz_matches_intended_in_gamut(bits, gamma):
    d = parse_display(chroma_display(bits, gamma))
    y_err, xy_err = errors(d, in_gamut_xyz(d))
    print(f"bits {bits} gamma {gamma}: worst Y {y_err:.2e}, worst xy {xy_err:.2e}")
    assert y_err < 0.01 and xy_err < 0.002
    if bits == 16:
        assert y_err < 1e-4 and xy_err < 5e-5


def test_chromaticity_display_is_rec709_and_white_is_full_drive():
    import colour

    d = parse_display(chroma_display(black=0.0))
    m = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ)
    assert np.allclose(d.matrix / 120.0, m, atol=2e-4)
    codes, _ = xyz_to_drive(d, d.white_xyz)
    assert codes.tolist() == [1023] * 3
    # with black: the primaries as given (including black) keep their chromaticities, the white is all guns full
    d = parse_display(chroma_display(black=2.0))
    for i, g in enumerate("RGB"):
        assert np.allclose(xy_of(d.matrix[:, i] + d.black_xyz), SRGB[g], atol=1e-12)
    assert np.allclose(d.white_xyz[1], 120.0) and np.allclose(xy_of(d.white_xyz), [0.3127, 0.3290])
    assert xyz_to_drive(d, d.black_xyz)[0].tolist() == [0, 0, 0]


def test_out_of_gamut_pixels_are_clipped_and_counted_exactly():
    d = parse_display(chroma_display(16))
    guns = np.concatenate(
        [
            np.tile([-0.1, 0.5, 0.5], (10, 1)),  # below 0 (R)
            np.tile([1.2, 0.5, 0.5], (7, 1)),  # above 1 (R)
            np.tile([-0.1, 1.3, 0.5], (3, 1)),  # both: R below, G above
            np.tile([0.3, 0.5, -2.0], (4, 1)),  # below 0 (B)
            np.tile([0.0, 1.0, 0.5], (6, 1)),  # on the gamut's edge: in
            np.random.default_rng(0).uniform(0, 1, (20, 3)),
        ]
    ).reshape(5, 10, 3)
    codes, rec = xyz_to_drive(d, d.black_xyz + guns @ d.matrix.T)
    assert (rec["below_0"], rec["above_1"], rec["out_of_gamut"], rec["pixels"]) == (17, 10, 24, 50)
    assert rec["per_gun"] == {
        "R": {"below_0": 13, "above_1": 7},
        "G": {"below_0": 0, "above_1": 3},
        "B": {"below_0": 4, "above_1": 0},
    }
    assert rec["clipped_fraction"] == pytest.approx(24 / 50)
    flat = codes.reshape(-1, 3)
    assert flat[:10, 0].max() == 0 and flat[10:17, 0].min() == 65535 and flat[17:20].tolist()[0][:2] == [0, 65535]
    assert np.allclose(drive_to_xyz(d, codes), d.black_xyz + np.clip(guns, 0, 1) @ d.matrix.T, rtol=1e-4, atol=1e-3)


def gaussian_spectra(nm: np.ndarray) -> dict[str, list[float]]:
    peaks = {"R": (610.0, 18.0, 0.02), "G": (545.0, 25.0, 0.012), "B": (455.0, 15.0, 0.03)}
    return {g: (a * np.exp(-0.5 * ((nm - c) / w) ** 2)).tolist() for g, (c, w, a) in peaks.items()}


def spectral_display(nm: np.ndarray, black: list[float]) -> ColourDisplay:
    spectra = {"units": "W/sr/m2/nm", "nm": nm.tolist(), **gaussian_spectra(nm)}
    return parse_display({"primary_spectra": spectra, "black_xyz": black, "bit_depth": 10, "gamma": 2.2})


def test_spectral_primaries_give_the_chromaticity_descriptions_matrix():
    import colour

    nm = np.arange(360.0, 781.0, 1.0)  # colour-science's CIE 1931 table: no resampling on its side
    spectra, black = gaussian_spectra(nm), [0.25, 0.3, 0.35]
    spec = spectral_display(nm, black)
    # the same primaries described independently: colour-science's integration of each spectrum (683 lm/W)
    xyz = {
        g: colour.sd_to_XYZ(colour.SpectralDistribution(v, nm), method="Integration", k=683) for g, v in spectra.items()
    }
    white = sum(xyz.values()) - 2 * np.asarray(black)
    desc = {
        "primaries": {g: xy_of(v).tolist() for g, v in xyz.items()},
        "white": {"x": xy_of(white)[0], "y": xy_of(white)[1], "cd_m2": white[1]},
        "black_xyz": black,
    }
    chroma = parse_display(desc | {"bit_depth": 10, "gamma": 2.2})
    worst = float(np.max(np.abs(spec.matrix - chroma.matrix)) / np.abs(chroma.matrix).max())
    print(f"spectral vs chromaticity matrix: worst difference {worst:.2e} of the largest entry")
    assert worst < 1e-6
    # 5 nm samples are interpolated linearly to 1 nm: the same matrix to 0.5 %
    coarse = spectral_display(np.arange(360.0, 781.0, 5.0), black)
    worst5 = float(np.max(np.abs(coarse.matrix - spec.matrix)) / np.abs(spec.matrix).max())
    print(f"5 nm vs 1 nm spectra: worst difference {worst5:.2e} of the largest entry")
    assert worst5 < 5e-3
    # relative units and the white's luminance give the same display
    scaled = {g: (np.asarray(v) * 37.0).tolist() for g, v in spectra.items()}
    relative = {"primary_spectra": {"units": "relative", "nm": nm.tolist(), **scaled}, "white": {"cd_m2": white[1]}}
    rel_d = parse_display(relative | {"black_xyz": black, "bit_depth": 10, "gamma": 2.2})
    assert np.allclose(rel_d.matrix, spec.matrix, rtol=1e-9) and rel_d.source == "spectra (relative)"


def test_per_gun_lut_round_trip_and_units():
    rng = np.random.default_rng(5)
    luts = {
        g: (np.cumsum(rng.uniform(0.01, 1.0, 1024)) * s + 0.1).tolist()
        for g, s in zip("RGB", (0.03, 0.1, 0.01), strict=True)
    }
    d = parse_display(_lut_display(luts))
    codes = np.stack([np.arange(1024), np.arange(1024)[::-1], rng.permutation(1024)], axis=-1)[:, None]
    back, rec = xyz_to_drive(d, drive_to_xyz(d, codes))
    assert np.array_equal(back, codes) and rec["out_of_gamut"] == 0
    # relative output (normalised LUTs) is the same display as luminance per code
    rel = {g: ((np.asarray(v) - v[0]) / (v[-1] - v[0])).tolist() for g, v in luts.items()}
    assert np.allclose(parse_display(_lut_display(rel)).lut, d.lut, atol=1e-12)
    y_err, xy_err = errors(d, in_gamut_xyz(d))
    print(f"10-bit LUT: worst Y {y_err:.2e}, worst xy {xy_err:.2e}")
    assert y_err < 0.01 and xy_err < 0.002


def _lut_display(luts: dict) -> dict:
    d = chroma_display(10)
    del d["gamma"]
    return d | {"lut": luts}


def test_dithered_8_bit_is_seeded_and_unbiased():
    d = parse_display(chroma_display(8))
    xyz = np.broadcast_to(d.black_xyz + np.array([0.3, 0.5, 0.7]) @ d.matrix.T, (64, 64, 3))
    a, _ = xyz_to_drive(d, xyz, dither=True, seed=3)
    assert np.array_equal(a, xyz_to_drive(d, xyz, dither=True, seed=3)[0])
    assert not np.array_equal(a, xyz_to_drive(d, xyz, dither=True, seed=4)[0])
    mean = drive_to_xyz(d, a).reshape(-1, 3).mean(axis=0)
    assert np.allclose(mean, xyz[0, 0], rtol=0.01)


BAD = [
    (chroma_display(12), "bit_depth"),
    (chroma_display(True), "bit_depth"),
    (chroma_display() | {"primaries": {"R": [0.6, 0.3], "G": [0.4, 0.35], "B": [0.2, 0.4]}}, "primaries"),
    (chroma_display() | {"primaries": {"R": [0.64, 0.33], "G": [0.3, 0.6]}}, "primaries"),
    (chroma_display() | {"primaries": {**SRGB, "G": [0.3]}}, "primaries: G"),
    ({k: v for k, v in chroma_display().items() if k != "white"}, "white"),
    (chroma_display() | {"white": {"x": 0.3127, "y": 0.329}}, "white"),
    (chroma_display() | {"white": {"x": 0.7, "y": 0.25, "cd_m2": 100}}, "white"),
    (chroma_display() | {"black_xyz": [0.1, 0.1, 0.1]}, "black_xyz and black_cd_m2"),
    (chroma_display() | {"colour": 1}, "colour"),
    (chroma_display(gamma=[2.2, 2.2]), "gamma"),
    (chroma_display(gamma=-1), "gamma"),
    (chroma_display() | {"lut": {"R": [0] * 1024}}, "gamma and lut"),
    (_lut_display({"R": list(range(1024)), "G": list(range(1024)), "B": list(range(1023))}), "lut: B"),
    (
        _lut_display({"R": list(range(1024)), "G": [*range(500), 3, *range(501, 1024)], "B": list(range(1024))}),
        "lut: G",
    ),
    (
        {"primary_spectra": {"units": "W", "nm": [400, 500], "R": [1, 1], "G": [1, 1], "B": [1, 1]}, "bit_depth": 8},
        "units",
    ),
    ({"primary_spectra": {"units": "relative", "nm": [500, 400], "R": [1, 1], "G": [1, 1], "B": [1, 1]}}, "nm"),
    (
        {
            "primary_spectra": {
                "units": "W/sr/m2/nm",
                "nm": [4e2, 5e2, 6e2],
                "R": [1, 0, 0],
                "G": [1, 0, 0],
                "B": [0, 0, 1],
            }
        },
        "singular",
    ),
    ({"primary_spectra": {"units": "relative", "nm": [400, 600], "R": [0, 1], "G": [1, 1], "B": [1, 0]}}, "white"),
]


@pytest.mark.parametrize(("data", "field"), BAD, ids=[f"{i}-{f}" for i, (_, f) in enumerate(BAD)])
def test_bad_colour_display_is_one_line_naming_the_field(data, field, tmp_path):
    data = data if "bit_depth" in data else data | {"bit_depth": 10, "gamma": 2.2}
    p = tmp_path / "d.json"
    p.write_text(json.dumps(data))
    with pytest.raises(SceneError) as exc:
        load_display(p)
    msg = str(exc.value)
    assert field in msg and "\n" not in msg and str(p) in msg, msg


def test_mono_display_file_is_still_a_grey_display():
    d = parse_display({"peak_white_cd_m2": 120.0, "black_cd_m2": 0.3, "bit_depth": 10, "gamma": 2.2})
    assert not isinstance(d, ColourDisplay) and d.record()["gamma"] == 2.2
    codes = np.arange(1024)
    assert np.array_equal(drive_values(d, cd_of_drive(d, codes))[0], codes)


def xyz_result(xyz: np.ndarray) -> RenderResult:
    return RenderResult(
        luminance=xyz[..., 1].astype(np.float32), channels=("X", "Y", "Z"), colour=np.moveaxis(xyz, -1, 0)
    )


def test_drive_image_colour_grey_and_mono_cases():
    colour_d = parse_display(chroma_display(16))
    mono = parse_display({"peak_white_cd_m2": 120.0, "black_cd_m2": 0.3, "bit_depth": 10, "gamma": 2.2})
    lum = np.random.default_rng(2).uniform(0.1, 1.0, (6, 8))
    # a grey image on a colour display: the display white's chromaticity, said in the record
    codes, entry = drive_image(colour_d, RenderResult(luminance=lum), k=100.0)
    back = drive_to_xyz(colour_d, codes)
    assert codes.shape == (6, 8, 3) and "white's chromaticity" in entry["note"]
    assert np.abs(xy_of(back - colour_d.black_xyz) - [0.3127, 0.3290]).max() < 1e-4
    assert np.allclose(back[..., 1], colour_d.black_cd_m2 + 100.0 * lum, rtol=1e-4)
    # a colour image on a grey display: Y only, said in the record
    xyz = np.stack([lum * 0.9, lum, lum * 1.2], axis=-1)
    codes, entry = drive_image(mono, xyz_result(xyz), k=100.0)
    assert np.array_equal(codes, drive_values(mono, to_cd(mono, lum, 100.0))[0]) and "Y only" in entry["note"]
    # RGB channels are linear Rec. 709: white RGB on a D65 display is the display's white
    rgb = RenderResult(luminance=np.ones((2, 2), np.float32), channels=("R", "G", "B"), colour=np.ones((3, 2, 2)))
    codes, entry = drive_image(parse_display(chroma_display(16, black=0.0)), rgb, k=120.0)
    assert np.abs(codes.astype(int) - 65535).max() <= 3 and "note" not in entry
    # LMS has no exact XYZ: its Y only, at the white's chromaticity, said in the record
    lms = RenderResult(luminance=lum.astype(np.float32), channels=("L", "M", "S"), colour=np.stack([lum] * 3))
    codes, entry = drive_image(colour_d, lms, k=100.0)
    assert "Y only" in entry["note"] and np.array_equal(codes, drive_image(colour_d, RenderResult(lum), k=100.0)[0])


def fake_study(tmp_path, images: dict) -> StudyResult:
    rows = []
    for cid, img in images.items():
        (tmp_path / "conditions" / cid).mkdir(parents=True)
        extra = {"X": img[..., 0], "Z": img[..., 2]} if img.ndim == 3 else None
        write_exr(tmp_path / "conditions" / cid / "ref.exr", img[..., 1] if img.ndim == 3 else img, extra)
        rows.append({"id": cid, "folder": f"conditions/{cid}", "status": "done"})
    return StudyResult(rows=rows, wall_s=0.0, scheduler="local")


@pytest.mark.parametrize("bits", [8, 16])
def test_write_display_colour_images_and_gamut_record(tmp_path, bits):
    rng = np.random.default_rng(4)
    xyz = rng.uniform(0.05, 1.0, (16, 20, 3))
    xyz[0, :5] = [1.0, 0.2, 0.0]  # outside the display's gamut (Z = 0 with X > Y: blue below 0)
    grey = rng.uniform(0.1, 1.0, (16, 20))
    result = fake_study(tmp_path, {"c1": xyz.astype(np.float32), "c2": grey.astype(np.float32)})
    d = parse_display(chroma_display(bits))
    write_display(tmp_path, result, d, scale=50.0)
    rec = json.loads((tmp_path / "display.json").read_text())
    assert rec["display"]["kind"] == "colour" and "RGB PNG" in rec["encoding"]
    c1, c2 = rec["conditions"]["c1"], rec["conditions"]["c2"]
    expect, gamut = xyz_to_drive(d, to_xyz_cd(d, xyz.astype(np.float32), 50.0), dither=bits == 8, seed=0)
    assert c1["out_of_gamut"]["out_of_gamut"] == gamut["out_of_gamut"] >= 5 and "note" not in c1
    assert c1["out_of_gamut"]["below_0"] == gamut["below_0"] and c1["clipped_fraction"] == gamut["clipped_fraction"]
    assert "white's chromaticity" in c2["note"] and c2["out_of_gamut"]["pixels"] == 320
    png = tmp_path / "conditions" / "c1" / "display.png"
    if bits == 16:
        assert np.array_equal(read_rgb16_png(png), expect)
    else:
        import imageio.v3 as iio

        img = iio.imread(png)
        assert img.dtype == np.uint8 and img.shape == (16, 20, 3) and np.array_equal(img, expect)


def test_cli_refuses_a_bad_colour_display_in_one_line(tmp_path):
    design = tmp_path / "design.toml"
    design.write_text('[study]\nname = "x"\nbuilder = "snyder2005"\n\n[factors]\nspheres = [true]\n')
    disp = tmp_path / "display.json"
    disp.write_text(json.dumps(chroma_display() | {"primaries": {"R": [0.6, 0.3], "G": [0.4, 0.35], "B": [0.2, 0.4]}}))
    r = run_cli("study", design, "-o", tmp_path / "out", "--display", disp, "--dry-run")
    assert r.returncode == 2 and "primaries" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.stderr.startswith("error: ") and not (tmp_path / "out").exists()
