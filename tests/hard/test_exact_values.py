"""Exact values: zeros stay zeros, reflectances survive every format, sRGB and 8-bit bounds, float32 gaps."""

import numpy as np
import pytest

import exporters
from scene_ir.frame import transform
from scene_ir.images import srgb_decode, srgb_encode, to_srgb8

FORMATS = [".glb", ".gltf", ".usda", ".usdc", ".usdz"]
#: `make test-fast` round-trips one file of each exporter (.glb, .usda); `make test` every format.
SLOW_FORMATS = {".gltf", ".usdc", ".usdz"}


def _zeros(scene):
    for o in scene.objects:
        for f in ("center", "u", "v"):
            for x in getattr(o, f, ()):
                yield f, o.name, x


@pytest.mark.parametrize("ext", [pytest.param(e, marks=pytest.mark.slow) if e in SLOW_FORMATS else e for e in FORMATS])
def test_exact_zeros_and_reflectances_after_round_trip(room, tmp_path, ext):
    """Guards against -4e-8 where the IR says 0, and against reflectances drifting off their 8-bit codes."""
    p = tmp_path / f"r{ext}"
    exporters.export(room, p)
    back = exporters.import_scene(p)
    for (f, name, a), (_, _, b) in zip(_zeros(room), _zeros(back), strict=True):
        if a == 0.0:
            assert b == 0.0 and np.copysign(1, b) == 1, (name, f, b)
        else:
            assert b == pytest.approx(a, rel=1e-15), (name, f, a, b)  # exact (float64) in both formats
    for o in room.shapes[:8]:
        codes = np.round(o.material.grid * 255)
        got = back.get(o.name).material.grid
        assert np.array_equal(np.round(got * 255), codes)
        assert np.abs(got - o.material.grid).max() < 6e-8


@pytest.mark.slow
def test_gap_survives_in_files(room, tmp_path):
    """The comparison patch's 0.01 gap in front of the partition, in each format's own numbers."""
    for ext in FORMATS:
        p = tmp_path / f"g{ext}"
        exporters.export(room, p)
        back = exporters.import_scene(p)
        gap = back.get("comparison").center[2] - back.get("mid_right").center[2]
        assert gap == pytest.approx(0.01, abs=1e-12), (ext, gap)
    c = np.float32(-4.99) - np.float32(-5.0)  # a viewer flattening to float32 world positions
    assert abs(c - 0.01) < 1e-6


def test_transform_of_exact_values_stays_exact(room):
    t = transform(room, (0.0, 0.0, 0.0), 1024.0)
    back = transform(t, (0.0, 0.0, 0.0), 1 / 1024.0)
    assert back == room  # power-of-two scales are exact


def test_srgb_round_trip_and_8bit_bound():
    x = np.linspace(0, 1, 100001)
    assert np.abs(srgb_decode(srgb_encode(x)) - x).max() < 1e-12
    dec = srgb_decode(to_srgb8(x) / 255.0)
    # half an 8-bit step times the largest slope of the decoding curve (at 1: 2.4/1.055 · 1^1.4)
    bound = 0.5 / 255 * 2.4 / 1.055
    assert np.abs(dec - x).max() <= bound
    rel = np.abs(dec - x)[x > 0.05] / x[x > 0.05]
    assert rel.max() < 0.02  # 8-bit sRGB is good to 2% above 5% luminance, worse in the dark
