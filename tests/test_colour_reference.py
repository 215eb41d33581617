"""The Mitsuba reference in colour (#25): variant choice, channels, furnaces, flat spectra = mono, refusals.

Renders are 24² or smaller, 4-8 batches; a region's mean is checked against its exact value (or another render's)
with a z-test at the suite's significance level (:func:`tests.helpers.z_threshold`), the SE floored at float32
rounding where an image can be noise-free.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters.mitsuba.channels import ChannelPlan, channel_plan
from exporters.mitsuba.spectra import needed_kind
from scene_ir import Diffuse, PointLight, Rectangle, SceneError, UniformEnvironment, replace
from scene_ir.bundle import read_bundle
from scene_ir.colour import (
    GRID_NM,
    Illuminant,
    RGBEmission,
    RGBReflectance,
    SampledReflectance,
    integrate,
    rgb_to_xyz,
)
from scene_ir.scenefile import save
from scene_ir.snyder2005 import snyder2005
from scene_ir_app.cli import main
from tests.helpers import assert_regions_agree, white_furnace, z_threshold

QUIET = {"notice": lambda m: None}
#: float32 rounding of a region mean (relative): the SE floor of a noise-free image.
F32_FLOOR = 4 * 2.0**-24
#: The equal-energy white's XYZ (Y = 1).
WHITE_XYZ = integrate(np.ones_like(GRID_NM))


def colour_scene(scene, **changes):
    """``scene`` with ``changes``, as a version-2 (colour) scene."""
    return replace(scene, version=2, **changes)


def z_of(result, region, channel, truth):
    """z of a region's channel mean against ``truth``."""
    m, se = result.regions[region]["channels"][channel]
    return (m - truth) / math.hypot(se, F32_FLOOR * abs(truth)), m, se


def furnace(env):
    s = white_furnace(0.7)
    return s if isinstance(env, float) else colour_scene(s, environment=UniformEnvironment(radiance=env))


def render(scene, channels=None, spp=64, batches=8, **kw):
    opts = em.MitsubaOptions(channels=channels, max_depth=-1, rfilter=kw.pop("rfilter", "gaussian"), **kw)
    return em.render_reference(scene, spp=spp, batches=batches, options=opts, **QUIET)


# --------------------------------------------------------------------------- variant and channel choice


@pytest.mark.parametrize(
    ("model", "channels", "kind"),
    [("mono", "Y", "mono"), ("mono", "LMS", "mono"), ("rgb", "XYZ", "rgb"), ("rgb", "LMS", "spectral")]
    + [("spectral", c, "spectral") for c in ("Y", "RGB")],
)
def test_the_kind_a_scene_needs(model, channels, kind):
    assert needed_kind(model, channels) == kind


@pytest.mark.parametrize(("variant", "scene_kind"), [("llvm_ad_mono", "rgb"), ("llvm_ad_rgb", "spectral")])
def test_a_variant_that_cannot_hold_the_scene_is_one_line(variant, scene_kind, tmp_path, capsys):
    env = RGBEmission(rgb=(0.2, 0.5, 0.9)) if scene_kind == "rgb" else Illuminant(illuminant="D65")
    path = tmp_path / "s.json"
    save(furnace(env), path)
    rc = main(["render", str(path), "-o", str(tmp_path / "out"), "--variant", variant, "--spp", "1", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: variant: ") and variant in err[0], err
    assert not list(tmp_path.glob("out*"))


def test_the_grey_room_dict_is_mains():
    """The default room's scene dict is the one main (89972fb) made: same fingerprint, every value grey ``rgb``."""

    def canon(x):
        if isinstance(x, dict):
            return {k: canon(v) for k, v in x.items()}
        if isinstance(x, np.ndarray):
            return {"array": x.dtype.str, "shape": list(x.shape), "data": x.tobytes().hex()}
        return x

    d = em.to_mitsuba_dict(snyder2005())
    digest = hashlib.sha256(json.dumps(canon(d)).encode()).hexdigest()
    assert digest == "ebea509e1c101326df2004056c48499be7ea8b69d840b7553f34b8c05071f1e1"
    assert d["sensor"]["film"]["pixel_format"] == "luminance" and d["environment"]["radiance"]["type"] == "rgb"


def test_values_take_the_kind_of_the_variant():
    s = colour_scene(
        white_furnace(0.7),
        environment=UniformEnvironment(radiance=RGBEmission(rgb=(0.1, 0.2, 0.3), space="linear-rec2020")),
    )
    rgb = em.to_mitsuba_dict(s)["environment"]["radiance"]
    exact = np.linalg.solve(rgb_to_xyz("linear-rec709"), rgb_to_xyz("linear-rec2020") @ [0.1, 0.2, 0.3])
    assert rgb["type"] == "rgb" and np.allclose(rgb["value"], exact, rtol=1e-12, atol=0)
    spec = em.to_mitsuba_dict(furnace(Illuminant(illuminant="A", luminance=2.0)))
    values = np.array([float(v) for v in spec["environment"]["radiance"]["values"].split(",")])
    assert spec["environment"]["radiance"]["type"] == "regular" and len(values) == len(GRID_NM)
    assert integrate(values)[1] == pytest.approx(2.0, rel=1e-12)
    assert (
        spec["sensor"]["film"]["type"] == "specfilm" and spec["w0"]["bsdf"]["bsdf"]["reflectance"]["type"] == "uniform"
    )


def test_a_spectral_check_grid_is_refused_and_an_rgb_grid_is_a_bitmap():
    red = RGBReflectance(rgb=(0.8, 0.1, 0.1))
    grid = Diffuse(checks=((red, 0.5), (0.5, red)))
    floor = Rectangle(name="floor", role="wall", center=(0, 0, 0), u=(1, 0, 0), v=(0, 0, -1), material=grid)
    s = colour_scene(white_furnace(0.7), shapes=(floor,))
    tex = em.to_mitsuba_dict(s)["floor"]["bsdf"]["reflectance"]
    assert tex["raw"] and tex["bitmap"].shape == (2, 2, 3) and tex["bitmap"][0, 0].tolist() == pytest.approx(red.rgb)
    flat = SampledReflectance(spectrum=((380, 0.3), (780, 0.6)))
    spectral = replace(s, shapes=(replace(floor, material=Diffuse(checks=((flat, 0.5),))),))
    with pytest.raises(SceneError, match="spectrum in a check cell"):
        em.to_mitsuba_dict(spectral)


def test_grey_channels_are_y_times_the_equal_energy_white():
    plan = ChannelPlan("mono", "mono", "XYZ")
    y = np.array([[[0.5]], [[2.0]]], dtype=np.float32)  # (H, W, 1) film
    out = plan.convert(y)
    assert out.shape == (2, 1, 4) and np.allclose(out[..., 1:], out[..., :1] * WHITE_XYZ, rtol=1e-7)
    assert channel_plan(snyder2005(), "auto", None).plain


# --------------------------------------------------------------------------- renders


@pytest.mark.parametrize("channel", ["X", "Y", "Z"])
def test_spectral_white_furnace_per_channel(channel, record):
    """A flat light of luminance 0.7 in an albedo-1 furnace: every wall shows 0.7 · (Xₑ, 1, Zₑ)."""
    r = render(furnace(Illuminant(illuminant="E", luminance=0.7)), "XYZ")
    assert r.meta["variant"].endswith("_spectral") and r.channels == ("X", "Y", "Z")
    truth = 0.7 * WHITE_XYZ["XYZ".index(channel)]
    z, m, se = z_of(r, "w2", channel, truth)
    record(channel=channel, mean=m, se=se, z=z)
    assert abs(z) < z_threshold(1), (m, se, truth)


def test_rgb_white_furnace_in_llvm_ad_rgb(record):
    rgb = (0.2, 0.5, 0.9)
    r = render(furnace(RGBEmission(rgb=rgb)), "RGB")
    assert r.meta["variant"].endswith("_rgb") and r.meta["channel_set"] == "RGB"
    zs = [z_of(r, "w2", c, v) for c, v in zip("RGB", rgb, strict=True)]
    record(z=[z for z, _, _ in zs])
    assert all(abs(z) < z_threshold(3) for z, _, _ in zs), zs
    assert r.colour.shape == (3, 24, 24) and r.colour_batches.shape == (8, 3, 24, 24)
    y = float(rgb_to_xyz("linear-rec709")[1] @ rgb)
    assert abs(r.regions["w2"]["mean"] - y) < z_threshold(1) * math.hypot(r.regions["w2"]["se"], F32_FLOOR * y)


def _lit_room(flat: bool):
    """A small furnace-like room with a point light, a light grey floor and a uniform environment: grey values,
    or the same values as flat spectra."""
    s = white_furnace(0.3)
    albedo = 0.6
    value = SampledReflectance(spectrum=((380.0, albedo), (780.0, albedo))) if flat else albedo
    shapes = tuple(
        replace(o, material=Diffuse(reflectance=value, two_sided=True)) if o.name == "w0" else o for o in s.shapes
    )
    light = PointLight(
        name="bulb", position=(0.2, 0.5, 0.3), intensity=Illuminant(illuminant="E", luminance=0.8) if flat else 0.8
    )
    env = UniformEnvironment(radiance=Illuminant(illuminant="E", luminance=0.3) if flat else 0.3)
    return replace(s, shapes=shapes, lights=(light,), environment=env, version=2 if flat else 1)


@pytest.mark.slow
def test_flat_spectra_give_the_mono_image(failure_dir, record):
    """Every region of the flat-spectrum twin (spectral, Y) agrees with the grey scene's mono render within 4 SE."""
    mono = render(_lit_room(False), spp=64, batches=8)
    spec = render(_lit_room(True), "XYZ", spp=64, batches=8)
    assert mono.meta["variant"].endswith("_mono") and spec.meta["variant"].endswith("_spectral")
    zs = assert_regions_agree(mono, spec, out_dir=failure_dir, at_most=4.0, label="spectral", min_checked=5)
    record(z=zs)


@pytest.mark.parametrize("integrator", ["stimuluspath", pytest.param("guidedpath", marks=pytest.mark.slow)])
@pytest.mark.parametrize("env", [RGBEmission(rgb=(0.2, 0.5, 0.9)), Illuminant(illuminant="E", luminance=0.7)])
def test_our_integrators_render_colour(integrator, env, record):
    """``stimuluspath`` and ``guidedpath`` give the furnace's exact colour in rgb and spectral (8² pixels)."""
    s = replace(furnace(env), camera=replace(white_furnace().camera, width=8, height=8))
    props = (("alpha", 0.5),) if integrator == "guidedpath" else ()
    r = render(s, None, integrator=integrator, integrator_props=props)
    truth = env.xyz()
    zs = [z_of(r, "w2", c, truth[k])[0] for k, c in enumerate("XYZ")]
    record(variant=r.meta["variant"], z=zs)
    assert all(abs(z) < z_threshold(3) for z in zs), zs


def test_denoising_refuses_colour():
    """(The comparison response renders colour now: tests/test_comparison_response_colour.py.)"""
    s = furnace(RGBEmission(rgb=(0.2, 0.5, 0.9)))
    with pytest.raises(SceneError, match="--denoise denoises grey scenes only"):
        em.render_denoised(s, spp=2, **QUIET)


def test_render_cli_writes_a_colour_sidecar(tmp_path, capsys):
    """``scene-ir render --channels``: the sidecar records the channels, the variant, the approximations (an RGB
    scene's LMS is rendered spectral from Mitsuba's upsampling) and each region's channel means."""
    path = tmp_path / "s.json"
    save(furnace(RGBEmission(rgb=(0.2, 0.5, 0.9))), path)
    out = tmp_path / "out"
    rc = main(["render", str(path), "-o", str(out), "--channels", "LMS", "--spp", "4", "--batches", "2", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    meta = json.loads(out.with_suffix(".json").read_text())
    flat = json.dumps(meta)
    assert meta["channel_set"] == "LMS" and meta["channels"] == ["L", "M", "S"], flat[:400]
    assert "_spectral" in flat and "upsampled" in flat, flat[:400]
    assert '"L": [' in flat and '"S": [' in flat  # LMS regions: channel means ± SE (no chromaticity)
    back = read_bundle(out.with_suffix(".exr"))  # the bundle reads back with its channels (and compares)
    assert back.channels == ("L", "M", "S") and back.colour.shape[0] == 3
    cmp = ["compare", str(out.with_suffix(".exr")), str(out.with_suffix(".exr")), "--scene", str(path), "-o"]
    assert main([*cmp, str(tmp_path / "c")]) == 0
