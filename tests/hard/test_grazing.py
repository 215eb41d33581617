"""Grazing views of a patch: its luminance stays rho·L under a uniform environment."""

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, UniformEnvironment
from scene_ir.raycast import id_map
from scene_ir.regions import interior


@pytest.mark.parametrize("angle", [60.0, 80.0, 85.0, 88.0])
def test_grazing_patch(angle, record):
    """Guards against grazing-angle shading errors (cosine clamps, normal flips) in the path tracer and preview."""
    th = math.radians(angle)
    patch = Rectangle(
        name="patch",
        role="standard_patch",
        center=(0, 0, 0),
        u=(1, 0, 0),
        v=(0, 0, -1),
        material=Diffuse(reflectance=0.6),
    )
    d = 4.0
    cam = Camera(origin=(0, d * math.cos(th), d * math.sin(th)), target=(0, 0, 0), fov_deg=30, width=32, height=32)
    s = Scene(shapes=(patch,), environment=UniformEnvironment(radiance=0.5), camera=cam)
    r = em.render_reference(s, spp=64, batches=8, rfilter="box")
    p = pv.render_preview(s)
    ids, _ = id_map(s)
    inner = interior(ids, 1) & (ids == 1)
    ref_px = float(r.luminance[inner].mean()) if inner.any() else float("nan")
    prev_px = float(p.luminance[inner].mean()) if inner.any() else float("nan")
    record(angle=angle, pixels=int(inner.sum()), mitsuba=ref_px, preview=prev_px, expected=0.3)
    assert inner.sum() >= 4
    assert ref_px == pytest.approx(0.3, rel=0.01)
    assert prev_px == pytest.approx(0.3, rel=0.01)
    assert np.array_equal(p.ids[inner], ids[inner])
