"""Lights: a sphere light close to a surface, the point-light limit, and the white furnace."""

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, SphereLight
from scene_ir.raycast import camera_rays
from tests.helpers import images_on_failure, white_furnace, z_threshold


def plane_and_light(r, height, L, size=24):
    plane = Rectangle(name="plane", center=(0, 0, 0), u=(3, 0, 0), v=(0, 0, -3), material=Diffuse(reflectance=1.0))
    cam = Camera(origin=(0, 2.0, 4.0), target=(0, 0, 1.2), fov_deg=12, width=size, height=size)
    lamp = SphereLight(name="lamp", center=(0, height, 0), radius=r, radiance=L)
    return Scene(shapes=(plane,), lights=(lamp,), camera=cam)


def expected(s):
    """rho·E/pi with E = pi·L·sin²(alpha)·cos(theta) (whole sphere above the horizon) at each pixel's plane point."""
    o, d = camera_rays(s.camera)
    pts = o + (-o[1] / d[..., 1])[..., None] * d
    lamp = s.lights[0]
    c = np.asarray(lamp.center)
    dist = np.linalg.norm(pts - c, axis=-1)
    return lamp.radiance * (lamp.radius / dist) ** 2 * (c[1] / dist)


@pytest.mark.parametrize("gap", [1.0, 0.1, 0.01, 0.001])
def test_sphere_light_close_to_surface(gap, record, failure_dir):
    """Guards against losing irradiance when a light nearly touches a surface (centre at (1+gap)·r)."""
    r = 0.5
    s = plane_and_light(r, (1 + gap) * r, 2.0)
    exp = expected(s)
    ref = em.render_reference(s, spp=64, batches=8, rfilter="box")
    prev = pv.render_preview(s)
    c = slice(4, 20)
    e, m, p = exp[c, c].mean(), ref.luminance[c, c].mean(), prev.luminance[c, c].mean()
    record(gap=gap, expected=float(e), mitsuba=float(m), preview=float(p))
    with images_on_failure(failure_dir / "mitsuba", exp, ref, "mitsuba"):
        assert m == pytest.approx(e, rel=5e-3)
    with images_on_failure(failure_dir / "preview", exp, prev, "preview"):
        assert p == pytest.approx(e, rel=1e-2)


def test_shrinking_light_converges_to_point_limit(record):
    """Constant power (pi r² L fixed) as r shrinks: irradiance tends to I·cos(theta)/d² (exact for a sphere).

    Measured here: 0.08% off at r = 0.3 and 0.05% at 0.03, but 0.8% at 0.003 — Mitsuba samples the
    light's cone in float32 and 1 − cos(theta_max) ~ (r/d)²/2 loses digits. The renderer warns about it.
    """
    intensity = 1.0
    errs = []
    notes = []
    for r in (0.3, 0.03, 0.003):
        L = intensity / (math.pi * r**2)
        s = plane_and_light(r, 1.0, L)
        o, d = camera_rays(s.camera)
        pts = o + (-o[1] / d[..., 1])[..., None] * d
        dist = np.linalg.norm(pts - np.array([0, 1.0, 0]), axis=-1)
        point = intensity * (1.0 / dist) / dist**2 / math.pi  # rho/pi · I cos / d²
        seen = []
        ref = em.render_reference(s, spp=64, batches=16, rfilter="box", notice=seen.append)
        notes.append(seen)
        c = slice(4, 20)
        err = ref.luminance[c, c].mean() / point[c, c].mean() - 1
        errs.append(abs(err))
        record(radius=r, radiance=L, rel_error=float(err), notices=seen)
    assert max(errs[:2]) < 2e-3 and errs[2] < 0.02
    assert not notes[0] and not notes[1] and any("float32" in n for n in notes[2])


def test_white_furnace(record):
    """An open box of white (rho = 1) walls under a uniform environment shows L everywhere, any number of bounces.

    (The Le/(1 − rho) furnace needs emitting surfaces, which the IR does not model: no scene needs them yet.)
    """
    s = white_furnace(0.7)
    ref = em.render_reference(s, spp=64, batches=8, rfilter="box")
    prev = pv.render_preview(s)
    w, p = ref.regions["walls"], prev.regions["walls"]
    record(mitsuba=w["mean"], mitsuba_se=w["se"], preview=p["mean"], expected=0.7)
    assert abs(w["mean"] - 0.7) < z_threshold(1) * w["se"] + 1e-6
    assert p["mean"] == pytest.approx(0.7, rel=0.01)
