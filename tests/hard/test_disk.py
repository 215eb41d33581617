"""The disk shape in the bake and the preview: an analytic hard case, its faces, and the default room.

A lone disk (radius 0.5, diffuse ρ = 0.5) under a point light on its axis at distance d = 2, with no
environment and nothing else, has radiance ρ/π · I·cosθ/d_p² at each point (θ and d_p the angle and the
distance to the light from that point): the preview evaluates it at each pixel's point (float rounding),
the bake at its vertices and interpolates (polar bilinear in the disk's (s, t): within 5e-4 relative here,
measured 3.6e-4: the radial falloff's curvature over one ring, 1/16 of the radius). A disk standing in the default room is checked against the path tracer per region.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, PointLight, Scene, replace, snyder2005
from scene_ir.bake import bake, radiance_image
from scene_ir.compare import compare
from scene_ir.ir import Disk
from scene_ir.raycast import camera_rays
from scene_ir.result import RenderResult
from scene_ir.stats import interior
from tests.helpers import images_on_failure, z_threshold

RHO, INTENSITY, D, R = 0.5, 2.0, 2.0, 0.5
#: The bake's interpolation error on this disk (polar bilinear between 8 rings of 48 segments), relative.
BAKE_RTOL = 5e-4


def disk_scene(two_sided: bool = False, below: bool = False) -> Scene:
    """The disk y = 0 facing +y, the point light on its axis (above, or ``below`` it), the camera above."""
    disk = Disk(
        name="disk", role="standard_patch", center=(0, 0, 0), normal=(0, 1, 0), radius=R,
        material=Diffuse(reflectance=RHO, two_sided=two_sided),
    )  # fmt: skip
    light = PointLight(name="bulb", position=(0.0, -D if below else D, 0.0), intensity=INTENSITY)
    cam = Camera(origin=(0.0, -1.2 if below else 1.2, 0.9), target=(0, 0, 0), fov_deg=40, width=32, height=32)
    return Scene(name="disk", shapes=(disk,), lights=(light,), camera=cam)


def analytic(s: Scene) -> np.ndarray:
    """ρ/π · I·cosθ/d_p² at each pixel's point on the disk's plane (nan off the disk)."""
    o, d = camera_rays(s.camera)
    p = o + (-o[1] / d[..., 1])[..., None] * d
    light = np.asarray(s.lights[0].position)
    w = light - p
    dp = np.linalg.norm(w, axis=-1)
    cos = np.abs(w[..., 1]) / dp
    on = np.hypot(p[..., 0], p[..., 2]) < R
    return np.where(on, RHO / math.pi * INTENSITY * cos / dp**2, np.nan)


def test_disk_under_a_point_light_preview_is_exact():
    s = disk_scene()
    p = pv.render_preview(s)
    exact = analytic(s)
    inner = interior(p.ids, 1) & (p.ids == 1)
    assert inner.sum() > 150 and np.isfinite(exact[inner]).all()
    np.testing.assert_allclose(p.luminance[inner], exact[inner], rtol=2e-6)
    assert exact[inner].max() / exact[inner].min() > 1.05  # the falloff is visible: a flat value would fail


def test_disk_under_a_point_light_bake_within_its_interpolation():
    s = disk_scene()
    b = bake(s)
    front, back = b.faces_of(1)
    assert (front.kind, back.kind) == ("diffuse", "black")
    light = np.asarray(s.lights[0].position)
    dv = np.linalg.norm(light - front.positions, axis=1)
    np.testing.assert_allclose(front.direct, INTENSITY * D / dv**3, rtol=1e-12)  # per vertex: exact
    assert (front.environment == 0).all() and (front.indirect == 0).all()
    lum, ids = radiance_image(b, s)
    exact = analytic(s)
    on = (ids == 1) & np.isfinite(exact)
    err = np.abs(lum[on] / exact[on] - 1)
    assert on.sum() > 150 and err.max() < BAKE_RTOL, err.max()


@pytest.mark.parametrize("two_sided", [False, True])
def test_disk_back_face_is_black_unless_two_sided(two_sided):
    """Lit and seen from below: a one-sided disk shows black, a two-sided one the formula (its back face)."""
    s = disk_scene(two_sided=two_sided, below=True)
    p = pv.render_preview(s)
    inner = interior(p.ids, 1) & (p.ids == 1)
    assert inner.sum() > 150
    if two_sided:
        np.testing.assert_allclose(p.luminance[inner], analytic(s)[inner], rtol=2e-6)
    else:
        assert p.luminance[inner].max() == 0.0


def room_with_disk() -> Scene:
    s = snyder2005(width=64, height=64)
    disk = Disk(
        name="disk", role="comparison_patch", center=(-1.2, -1.0, -4.0), normal=(0.3, 0.2, 1.0), radius=0.8,
        material=Diffuse(reflectance=0.6),
    )  # fmt: skip
    return replace(s, shapes=s.shapes + (disk,))


@pytest.mark.slow
def test_disk_in_the_room_preview_against_the_reference(failure_dir):
    """A disk standing in the default room: preview region means within the diffuse room's bounds of the path
    tracer (+ k SE); the disk itself within 6%. Measured at 64² (256 spp, 16 batches), bias ± SE %: walls
    −1.11 ± 0.25, floor −2.78 ± 0.57, back +1.65 ± 0.69, standard +2.61 ± 2.89, disk +1.12 ± 1.00, spheres
    +9.07 ± 0.50."""
    s = room_with_disk()
    p = pv.render_preview(s)
    ref = em.render_reference(s, spp=256, batches=16, notice=lambda m: None)
    res = compare(s, ref, RenderResult(p.luminance), margin=2)
    bounds = {"walls": 6, "floor": 6, "back": 6, "standard": 6, "disk": 6, "spheres": 15}
    k = min(z_threshold(len(bounds)), 3.0)
    print({n: (round(res["regions"][n]["bias_pct"], 2), round(res["regions"][n]["bias_se_pct"], 2)) for n in bounds})
    with images_on_failure(failure_dir, ref, p, "preview_disk"):
        for name, bound in bounds.items():
            r = res["regions"][name]
            assert abs(r["bias_pct"]) < bound + k * r["bias_se_pct"], (name, r)


@pytest.mark.browser
def test_disk_under_a_point_light_in_the_viewer_within_the_bakes_interpolation(record):
    """The three.js viewer (headless Chromium) draws the disk's baked light: within the bake's interpolation
    error of ρ/π · I·cosθ/d_p² on the disk's interior pixels (plus the float read-back's rounding)."""
    from scene_ir_app import view

    assert view.chromium_path(), "no Chromium: tools/setup.sh installs Debian's chromium when run as root"
    s = disk_scene()
    rep = view.snapshot_served(view.serve(view.site_files(s, bake(s))), frames=2)
    assert rep["error"] is None and rep["console"] == [], rep
    exact = analytic(s)
    ids = rep["ids"] if "ids" in rep else None
    inner = interior(np.where(np.isnan(exact), 0, 1), 1) & ~np.isnan(exact)
    if ids is not None:
        inner &= ids == 1
    rel = np.abs(rep["luminance"][inner] / exact[inner] - 1)
    record(viewer_worst=float(rel.max()), viewer_mean=float(rel.mean()), pixels=int(inner.sum()))
    assert inner.sum() > 50 and rel.max() < 2 * BAKE_RTOL, float(rel.max())


@pytest.mark.parametrize("ext", [".glb", ".usda"])
def test_disk_round_trips_exactly_through_the_formats(tmp_path, ext):
    """glTF and USD hold the disk as a fan with the exact disk in their metadata: it comes back as written."""
    import exporters

    s = disk_scene()
    path = tmp_path / f"disk{ext}"
    exporters.export(s, path)
    back = exporters.import_scene(path)
    d0, d1 = s.shapes[0], back.shapes[0]
    assert type(d1) is Disk and d1.name == d0.name
    assert np.allclose(d1.center, d0.center, atol=1e-7) and np.allclose(d1.unit_normal, d0.unit_normal, atol=1e-7)
    assert abs(d1.radius / d0.radius - 1) < 1e-7 and abs(d1.material.reflectance - RHO) < 1e-7
