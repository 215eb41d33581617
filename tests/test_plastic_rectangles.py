"""Plastic rectangles in the bake and the preview: the coat's mirror reflection traced per pixel plus the base.

Analytic case: a lone black plastic rectangle (ρ = 0) under a uniform environment L shows F(θ)·L at every
pixel (its reflected ray escapes), and a grey one adds the base ρ/(1 − F_dr,int)(1 − F_dr,ext)/η²·(1 − F(θ))·L
(its irradiance is π L, exactly). The default room with a plastic floor or a plastic standard patch is
checked against the path tracer per region (64², 16 batches).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Plastic, Rectangle, Scene, UniformEnvironment, dumps, replace, snyder2005
from scene_ir.bake import bake, radiance_image
from scene_ir.compare import compare
from scene_ir.raycast import camera_rays
from scene_ir.result import RenderResult
from scene_ir.shade import fresnel, plastic_base_factor
from scene_ir.stats import interior
from tests.helpers import images_on_failure, run_cli, z_threshold

L_ENV = 0.8
PLASTIC = Plastic(diffuse_reflectance=0.3)


def tile(rho: float) -> Scene:
    """A plastic square y = 0 (2 × 2 units) seen obliquely from above, a uniform environment, nothing else."""
    sq = Rectangle(
        name="tile", role="wall", center=(0, 0, 0), u=(1, 0, 0), v=(0, 0, -1), material=Plastic(diffuse_reflectance=rho)
    )
    cam = Camera(origin=(0, 1.5, 2.5), target=(0, 0, 0), fov_deg=40, width=32, height=32)
    return Scene(name="tile", shapes=(sq,), environment=UniformEnvironment(radiance=L_ENV), camera=cam)


def expected_tile(s: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(radiance, cos θ_o) per pixel of :func:`tile` where the pixel's ray meets the square (nan elsewhere)."""
    o, d = camera_rays(s.camera)
    t = -o[1] / d[..., 1]
    p = o + t[..., None] * d
    on = (np.abs(p[..., 0]) < 1) & (np.abs(p[..., 2]) < 1) & (t > 0)
    cos = -d[..., 1]
    mat = s.shapes[0].material
    f = fresnel(cos, mat.eta)
    lum = f * L_ENV + plastic_base_factor(mat) * (1 - f) * L_ENV  # E = π L: base factor · (1 − F) · E/π
    return np.where(on, lum, np.nan), cos


@pytest.mark.parametrize("rho", [0.0, 0.5])
def test_plastic_tile_under_an_environment_is_exact(rho):
    """The preview shows F(θ)·L + base exactly (float32 rounding) on every pixel of the tile."""
    s = tile(rho)
    p = pv.render_preview(s)
    exact, _ = expected_tile(s)
    inner = interior(p.ids, 1) & (p.ids == 1)
    assert inner.sum() > 200 and np.isfinite(exact[inner]).all()
    np.testing.assert_allclose(p.luminance[inner], exact[inner], rtol=2e-6)
    # the coat shows: a diffuse shading of the base alone (ρ·L) would be at least 0.02 off everywhere
    assert np.abs(p.luminance[inner] - rho * L_ENV).min() > 0.02


def test_plastic_tile_bakes_its_base_and_a_black_back():
    """The bake's front face is 'plastic' with the base albedo; the back is black; radiance_image shows the base."""
    s = tile(0.5)
    b = bake(s)
    front, back = b.faces_of(1)
    assert (front.kind, back.kind) == ("plastic", "black")
    assert (front.albedo == 0.5).all()
    np.testing.assert_allclose(front.environment, np.pi * L_ENV, rtol=1e-12)  # nothing occludes the sky
    lum, ids = radiance_image(b, s)
    np.testing.assert_allclose(lum[ids == 1], 0.5 * L_ENV, rtol=1e-12)  # ρ/π · π L: the base, no coat


def plastic_room(which: str) -> Scene:
    s = snyder2005(width=64, height=64)
    return replace(s, shapes=tuple(replace(o, material=PLASTIC) if o.name == which else o for o in s.shapes))


@pytest.mark.slow
@pytest.mark.parametrize(
    "which, bounds",
    [
        # measured at 64² (256 spp, 16 batches), bias ± SE %: walls +0.30 ± 0.17, floor +7.66 ± 0.60, back
        # +2.51 ± 0.50, standard +2.18 ± 2.96, comparison −3.48 ± 3.58, spheres +10.63 ± 0.39 (the diffuse room's
        # floor: −2.9%; the coat's one sample per pixel of the lamps' small bright reflections is the suspect)
        ("floor", {"walls": 6, "floor": 10, "back": 6, "standard": 6, "comparison": 6, "spheres": 15}),
        # walls −1.03 ± 0.24, floor −2.71 ± 0.48, back +1.30 ± 0.67, standard −0.28 ± 3.15, comparison
        # −1.88 ± 4.78, spheres +8.92 ± 0.49
        ("standard", {"walls": 6, "floor": 6, "back": 6, "standard": 6, "comparison": 6, "spheres": 15}),
    ],
)
def test_plastic_room_preview_against_the_reference(which, bounds, failure_dir):
    """The default room with a plastic floor or standard patch: preview region means within the bounds (%)
    of the path tracer, + k SE (the diffuse room's bounds, tests/test_preview_compare.py; the plastic floor 10%)."""
    s = plastic_room(which)
    p = pv.render_preview(s)
    ref = em.render_reference(s, spp=256, batches=16, notice=lambda m: None)
    res = compare(s, ref, RenderResult(p.luminance), margin=2)
    k = min(z_threshold(len(bounds)), 3.0)
    print({n: (round(res["regions"][n]["bias_pct"], 2), round(res["regions"][n]["bias_se_pct"], 2)) for n in bounds})
    with images_on_failure(failure_dir, ref, p, f"preview_plastic_{which}"):
        for name, bound in bounds.items():
            r = res["regions"][name]
            assert abs(r["bias_pct"]) < bound + k * r["bias_se_pct"], (name, r)


def test_cli_export_baked_plastic_floor(tmp_path):
    """export --baked of a room with a plastic floor writes a glb whose floor node is the plastic base."""
    s = replace(plastic_room("floor"), camera=replace(snyder2005().camera, width=16, height=16))
    (tmp_path / "s.json").write_text(dumps(s))
    r = run_cli("export", tmp_path / "s.json", "-o", tmp_path / "b.glb", "--baked")
    assert r.returncode == 0, r.stderr
    data = (tmp_path / "b.glb").read_bytes()
    n = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20 : 20 + n])
    floor = [nd for nd in doc["nodes"] if nd.get("name") == "floor"]
    assert len(floor) == 1 and floor[0]["extras"]["scene_ir"]["face"] == "plastic"
