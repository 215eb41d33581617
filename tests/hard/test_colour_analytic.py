"""Colour under a point light, exactly: a Lambertian plane of spectral (or RGB) albedo ρ(λ) under a point light of
spectral (or RGB) intensity I(λ) shows, per pixel,

    X = ∫ I(λ)·ρ(λ)·x̄(λ) dλ · cosθ / (π d²) / ∫ ȳ(λ) dλ      (and Y, Z; L, M, S with l̄, m̄, s̄),

the grey case of tests/hard/test_punctual.py times the spectral integral (:func:`scene_ir.colour.integrate` of the
product on the 1 nm grid the scene dict hands Mitsuba). The geometric factor cosθ/(π d²) is that test's
box-filtered answer for a unit light on a white plane. Each channel's region mean is z-tested against it
(|z| < 4, at most the suite's bound for the test's checks). Renders are 32², 64 spp in 8 batches.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from scene_ir import Diffuse, PointLight, replace
from scene_ir.colour import (
    Blackbody,
    RGBEmission,
    RGBReflectance,
    SampledEmission,
    SampledReflectance,
    integrate,
    light_rgb,
    rgb_to_xyz,
    xyz,
)
from scene_ir.stats import mean_se
from tests.hard.test_punctual import F32_FLOOR, SIZE, box_expected, plane_scene
from tests.helpers import z_threshold

RAMP = SampledReflectance(spectrum=((380.0, 0.2), (780.0, 0.8)))
NOTCH = SampledReflectance(spectrum=((380.0, 0.9), (500.0, 0.9), (550.0, 0.1), (600.0, 0.9), (780.0, 0.9)))
PEAKS = SampledEmission(spectrum=((380.0, 0.1), (450.0, 1.0), (520.0, 0.2), (610.0, 0.9), (780.0, 0.05)), luminance=1.5)
POSITION = (0.4, 1.3, 0.6)


def coloured_plane(intensity, albedo):
    """test_punctual's white plane with albedo ``albedo`` under one point light of ``intensity`` (version 2)."""
    s = plane_scene((PointLight(name="bulb", position=POSITION, intensity=intensity),))
    plane = replace(s.shapes[0], material=Diffuse(reflectance=albedo))
    return replace(s, shapes=(plane,), version=2)


def geometry():
    """cosθ/(π d²) averaged over each pixel (box filter), from a unit grey light on a white plane; the mask kept."""
    g = box_expected(plane_scene((PointLight(name="bulb", position=POSITION, intensity=1.0),)))
    keep = np.zeros((SIZE, SIZE), bool)
    keep[4:-4, 4:-4] = True
    return float(g[keep].mean()), keep


def channel_z(result, truth, keep):
    """z of each channel's region mean against ``truth`` (one value per channel)."""
    out = []
    for k, t in enumerate(truth):
        m, se = mean_se(result.colour_batches[:, k][:, keep].astype(np.float64).mean(axis=1))
        out.append(((m - t) / math.hypot(se, F32_FLOOR * abs(t)), m, se, float(t)))
    return out


def render(scene, channels):
    opts = em.MitsubaOptions(channels=channels, rfilter="box")
    return em.render_reference(scene, spp=64, batches=8, options=opts, notice=lambda m: None)


@pytest.mark.parametrize(
    ("light", "albedo", "channels"),
    [
        (Blackbody(blackbody=3000.0, luminance=2.0), RAMP, "XYZ"),
        (PEAKS, NOTCH, "XYZ"),
        (PEAKS, RAMP, "LMS"),
    ],
    ids=["blackbody", "sampled", "sampled-lms"],
)
def test_spectral_patch_under_a_point_light(light, albedo, channels, record):
    g, keep = geometry()
    r = render(coloured_plane(light, albedo), channels)
    assert r.meta["variant"].endswith("_spectral") and r.meta["colour_approximations"] == []
    truth = g * integrate(light.on_grid() * albedo.on_grid(), channels.lower())
    zs = channel_z(r, truth, keep)
    record(case=channels, z=[z for z, *_ in zs], mean=[m for _, m, _, _ in zs], truth=list(truth))
    assert all(abs(z) < min(4.0, z_threshold(3)) for z, *_ in zs), zs
    y = g * integrate(light.on_grid() * albedo.on_grid())[1]  # the luminance image is Y whatever the channels
    m, se = mean_se(r.batches[:, keep].astype(np.float64).mean(axis=1))
    assert abs(m - y) < 4.0 * math.hypot(se, F32_FLOOR * y), (m, se, y)


def test_rgb_patch_under_a_point_light_in_llvm_ad_rgb(record):
    """RGB light × RGB albedo in the rgb variant: R = I_R·ρ_R·cosθ/(π d²) (and G, B), and XYZ by the exact matrix."""
    light, albedo = RGBEmission(rgb=(1.5, 1.0, 0.5)), RGBReflectance(rgb=(0.3, 0.6, 0.9))
    g, keep = geometry()
    s = coloured_plane(light, albedo)
    truth = g * np.multiply(light.rgb, albedo.rgb)
    rgb = render(s, "RGB")
    assert rgb.meta["variant"].endswith("_rgb")
    zs = channel_z(rgb, truth, keep)
    xyz = render(s, "XYZ")
    zs += channel_z(xyz, rgb_to_xyz("linear-rec709") @ truth, keep)
    record(z=[z for z, *_ in zs])
    assert all(abs(z) < min(4.0, z_threshold(6)) for z, *_ in zs), zs


def test_a_grey_light_is_the_equal_energy_white_in_every_variant(record):
    """A grey number is a flat spectrum, for light too: a grey lamp over an RGB patch (llvm_ad_rgb) gives the patch's
    RGB times the equal-energy white's RGB, and over a flat spectral patch (llvm_ad_spectral) the equal-energy XYZ.
    Both are the same colour, so a scene keeps its colours whichever variant its values call for."""
    g, keep = geometry()
    albedo = RGBReflectance(rgb=(0.3, 0.6, 0.9))
    rgb = render(coloured_plane(2.0, albedo), "RGB")
    assert rgb.meta["variant"].endswith("_rgb")
    truth = g * 2.0 * np.multiply(light_rgb(2.0) / 2.0, albedo.rgb)
    zs = channel_z(rgb, truth, keep)
    flat = SampledReflectance(spectrum=((380.0, 0.5), (780.0, 0.5)))
    spectral = render(coloured_plane(2.0, flat), "XYZ")
    assert spectral.meta["variant"].endswith("_spectral")
    zs += channel_z(spectral, g * 0.5 * xyz(2.0), keep)
    record(z=[z for z, *_ in zs])
    assert all(abs(z) < min(4.0, z_threshold(6)) for z, *_ in zs), zs
