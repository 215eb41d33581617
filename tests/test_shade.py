"""Per-pixel shading from the bake: plastic coats reflect with Fresnel; the preview shows it.

Analytic case: a lone plastic sphere under a uniform environment L. With a black
base every pixel shows F(θ)·L exactly (the reflected ray escapes); with a grey
base the path tracer is the reference (64², 16 batches).
"""

from __future__ import annotations

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Plastic, RenderHints, Scene, Sphere, UniformEnvironment
from scene_ir.bake import bake
from scene_ir.raycast import camera_rays, intersect
from scene_ir.shade import diffuse_fresnel, fresnel, shade
from scene_ir.stats import interior, mean_se
from tests.helpers import images_on_failure, z_threshold

L_ENV = 0.8


def ball(rho: float) -> Scene:
    mat = Plastic(diffuse_reflectance=rho)
    return Scene(
        name="ball",
        shapes=(Sphere(name="ball", role="sphere", center=(0, 0, 0), radius=1.0, material=mat),),
        environment=UniformEnvironment(radiance=L_ENV),
        camera=Camera(origin=(0, 0, 5), target=(0, 0, 0), fov_deg=30, width=64, height=64),
        render=RenderHints(spp=256),
    )


def pixel_geometry(s: Scene):
    o, d = camera_rays(s.camera)
    ids, t = intersect(s, o, d)
    dirs = d.reshape(-1, 3)
    pts = o + np.where(np.isfinite(t), t, 0.0).reshape(-1, 1) * dirs
    cos = np.clip(-np.einsum("ij,ij->i", dirs, pts), 0, 1).reshape(ids.shape)  # unit sphere: normal = point
    return ids, pts, dirs, cos


def test_fresnel_known_values():
    eta = 1.49 / 1.000277
    assert fresnel(np.array([1.0]), eta)[0] == pytest.approx(((eta - 1) / (eta + 1)) ** 2, rel=1e-12)
    assert fresnel(np.array([0.0]), eta)[0] == pytest.approx(1.0)
    assert fresnel(np.array([0.5]), 1 / eta)[0] == 1.0  # total internal reflection beyond the critical angle
    assert 0.09 < diffuse_fresnel(eta) < 0.1  # hemispherical average for glass-like ior
    assert diffuse_fresnel(1.0) == pytest.approx(0.0, abs=1e-12)


def test_black_plastic_sphere_shows_fresnel_times_environment():
    s = ball(0.0)
    ids, pts, dirs, cos = pixel_geometry(s)
    lum = shade(bake(s), s, ids.reshape(-1), pts, dirs).reshape(ids.shape)
    on = ids == 1
    expect = fresnel(cos, s.shapes[0].material.eta) * L_ENV
    np.testing.assert_allclose(lum[on], expect[on], rtol=1e-9)
    assert (lum[~on] == L_ENV).all()  # background: the environment
    assert lum[on].min() < 0.035 and lum[on].max() > 0.3  # dark centre, bright Fresnel rim


def test_preview_shows_the_reflection_at_sample_pixels():
    """The full preview (raster id pass + shading) at sample pixels away from the silhouette."""
    s = ball(0.0)
    p = pv.render_preview(s)
    ids, _, _, cos = pixel_geometry(s)
    inner = interior(ids, 1) & (ids == 1) & (p.ids == 1)
    expect = fresnel(cos, s.shapes[0].material.eta) * L_ENV
    np.testing.assert_allclose(p.luminance[inner], expect[inner], rtol=1e-5)


def test_grey_base_under_the_coat_matches_the_path_tracer(failure_dir):
    """Rings of constant incidence angle: the preview's reflection + base against Mitsuba's plastic (within 1.5%)."""
    s = ball(0.5)
    ids, pts, dirs, cos = pixel_geometry(s)
    lum = shade(bake(s), s, ids.reshape(-1), pts, dirs).reshape(ids.shape)
    ref = em.render_reference(s, spp=256, batches=16, notice=lambda m: None)
    keep = interior(ids, 2) & (ids == 1)
    rings = ((0.9, 1.0), (0.5, 0.7), (0.3, 0.5))
    # three rings: Bonferroni gives z_threshold(3) = 4.15 SE, looser than the 3 SE this test has always used: kept
    k = min(z_threshold(len(rings)), 3.0)
    with images_on_failure(failure_dir, ref, lum, "preview_shade"):
        for lo, hi in rings:
            m = keep & (cos > lo) & (cos <= hi)
            rm, rse = mean_se(ref.batches[:, m].mean(axis=1))
            assert abs(lum[m].mean() - rm) <= 0.015 * rm + k * rse, (lo, hi, lum[m].mean(), rm, rse)


def test_point_and_directional_lights_are_not_seen_in_a_mirror():
    """No surface: a black plastic sphere alone under a point and a directional light (and nothing else to
    reflect) is black in the preview and in Mitsuba; the same sphere under an environment is not."""
    from scene_ir import DirectionalLight, PointLight, replace

    lights = (
        PointLight(name="bulb", position=(0.0, 0.0, 3.0), intensity=50.0),  # right behind the camera's line
        DirectionalLight(name="sun", direction=(0.0, 0.0, -1.0), irradiance=5.0),  # along the view: a glint
    )
    s = replace(ball(0.0), environment=None, lights=lights)
    p = pv.render_preview(s)
    ref = em.render_reference(s, spp=16, batches=4, notice=lambda m: None)
    assert p.luminance.max() == 0.0 and ref.luminance.max() == 0.0
    assert pv.render_preview(ball(0.0)).luminance.max() > 0.3  # the test can see a reflection
