"""Grazing views of a patch: its luminance stays rho·L under a uniform environment."""

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, UniformEnvironment
from scene_ir.raycast import id_map
from scene_ir.stats import interior
from tests.helpers import z_threshold


@pytest.mark.parametrize("angle", [60.0, 80.0, 85.0, 88.0])
def test_grazing_patch(angle, record):
    """Guards against grazing-angle shading errors (cosine clamps, normal flips) in the path tracer and preview."""
    th = math.radians(angle)
    patch = Rectangle(
        name="patch",
        role="standard_patch",
        center=(0, 0, 0),
        u=(1, 0, 0),
        v=(0, 0, -6),  # long along the view, so that even at 88° many interior pixels remain
        material=Diffuse(reflectance=0.6),
    )
    d = 8.0
    cam = Camera(origin=(0, d * math.cos(th), d * math.sin(th)), target=(0, 0, 0), fov_deg=10, width=64, height=64)
    s = Scene(shapes=(patch,), environment=UniformEnvironment(radiance=0.5), camera=cam)
    r = em.render_reference(s, spp=64, batches=8, rfilter="box")
    p = pv.render_preview(s)
    ids, _ = id_map(s)
    inner = interior(ids, 1) & (ids == 1)
    per = r.batches[:, inner].mean(axis=1)
    ref_px, ref_se = float(per.mean()), float(per.std(ddof=1) / np.sqrt(len(per)))
    prev_px = float(p.luminance[inner].mean())
    record(angle=angle, pixels=int(inner.sum()), mitsuba=ref_px, mitsuba_se=ref_se, preview=prev_px, expected=0.3)
    assert inner.sum() >= 4
    assert abs(ref_px - 0.3) < z_threshold(1) * ref_se + 1e-4, (ref_px, ref_se)
    assert prev_px == pytest.approx(0.3, rel=0.01)
    assert np.array_equal(p.ids[inner], ids[inner])
