"""Translation and scale: the same scene far from the origin, or scaled, gives the same patch luminances."""

import math

import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import snyder2005
from scene_ir.frame import render_frame, transform
from tests.helpers import assert_regions_agree


@pytest.fixture(scope="module")
def base():
    s = snyder2005(width=32, height=32)
    return s, em.render_reference(s, spp=128, batches=8, seed=1)


CASES = [("shift", 10.0), ("shift", 100.0), ("shift", 1e4), ("scale", 1e-3), ("scale", 1e3)]


@pytest.mark.parametrize("kind,amount", CASES)
def test_path_traced_patches_invariant(base, kind, amount, record, failure_dir):
    """Guards against float32 ray offsets growing with |p| (Mitsuba: (1+max|p|)·8.94e-5) eating the 0.01 gap."""
    s0, r0 = base
    if kind == "shift":
        s = transform(s0, (-amount, -amount / 2, amount), 1.0)
    else:
        s = transform(s0, (0.0, 0.0, 0.0), amount)
    r = em.render_reference(s, spp=128, batches=8, seed=2)
    assert (r.meta["frame"] is not None) == (render_frame(s) is not None)
    # "walls" has the power: without re-framing, the 1e4 shift moved it by -5.7% (z = -8.1) and the
    # standard patch by -25% (z = -3.7) in a run here
    names = ("standard", "comparison", "walls")
    for name in names:
        a, b = r0.regions[name], r.regions[name]
        z = (b["mean"] - a["mean"]) / math.hypot(a["se"], b["se"])
        record(kind=kind, amount=amount, region=name, base=a["mean"], moved=b["mean"], z=z, frame=r.meta["frame"])
    # three regions: |z| < z_threshold(3) = 4.15 each (was 4.5)
    assert_regions_agree(r0, r, names, out_dir=failure_dir, min_checked=len(names), label="moved")


@pytest.mark.slow
@pytest.mark.parametrize("kind,amount", [("shift", 1e4), ("scale", 1e-3)])
def test_preview_invariant(base, kind, amount):
    s0, _ = base
    s = transform(s0, (-amount, 0.0, 0.0), 1.0) if kind == "shift" else transform(s0, (0.0, 0.0, 0.0), amount)
    a, b = pv.render_preview(s0), pv.render_preview(s)
    assert b.meta["frame"] is not None
    for name in ("standard", "comparison", "walls"):
        assert b.regions[name]["mean"] == pytest.approx(a.regions[name]["mean"], rel=0.01)


def test_frame_left_alone_for_the_room():
    assert render_frame(snyder2005()) is None
