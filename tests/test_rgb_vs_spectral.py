"""RGB against spectral rendering on the coloured room (issue #25; Ruppertsberg & Bloj 2006, measured).

Where the RGB form is exact by construction (equal-energy lamps, direct light only: one reflection of an
equal-energy light), the rgb and the spectral reference agree per region and channel within their SE: this checks
the RGB form, the two variants and the channel maps together. With 3000 K lamps and every bounce the two differ;
``tools/rgb_vs_spectral.py`` measures that per region in ΔE₀₀ (docs/colour.md), and the test here checks only that
the comparison reports it.
"""

from __future__ import annotations

import math

import pytest

import exporters.mitsuba as em
from scene_ir.colour_room import coloured_room
from scene_ir.compare import compare
from tests.helpers import z_threshold

WALLS = ("floor", "roof", "back", "left", "right", "mid_left", "mid_right", "mid_top")


def _pair(kelvin, depth, size=48, spp=64, batches=16):
    out = {}
    for form in ("spectral", "rgb"):
        scene = coloured_room(form, lamp_kelvin=kelvin, width=size, height=size, max_depth=depth)
        opts = em.MitsubaOptions(channels="XYZ")
        out[form] = em.render_reference(scene, spp=spp * batches, batches=batches, options=opts, notice=lambda m: None)
    ref_scene = coloured_room("spectral", lamp_kelvin=kelvin, width=size, height=size, max_depth=depth)
    return out, compare(ref_scene, out["spectral"], out["rgb"])


@pytest.mark.slow
def test_rgb_equals_spectral_where_the_rgb_form_is_exact(record):
    # 16 batches: direct light from small lamps is heavy-tailed enough that 8 batches' SE can be 3× too small
    results, cmp = _pair(None, 2)
    assert results["spectral"].meta["variant"].endswith("_spectral")
    assert results["rgb"].meta["variant"].endswith("_rgb")
    zs = {f"{w}.{c}": cmp["regions"][w]["channels"][c]["z"] for w in WALLS for c in "XYZ"}
    record(z=zs)
    bound = z_threshold(len(zs))
    assert all(z is not None and abs(z) < bound for z in zs.values()), zs


@pytest.mark.slow
def test_the_comparison_reports_delta_e_per_region(record):
    _, cmp = _pair(3000.0, -1, size=32, spp=16, batches=4)
    de = {w: (cmp["regions"][w].get("chromaticity") or {}).get("delta_e00") for w in WALLS}
    record(delta_e00=de)
    assert all(v is not None and math.isfinite(v) and v >= 0 for v in de.values()), de
    assert cmp["colour"]["lab_white"]["Y"] > 0
