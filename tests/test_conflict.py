"""Reflected lighting (Experiment 3's cue conflict): the IR, the builder, the exact reference, the preview, exports."""

from __future__ import annotations

import json
import math

import jsonschema
import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import gltf, usd
from exporters.preview import BAKE, render_preview
from scene_ir import (
    Camera,
    Diffuse,
    Rectangle,
    ReflectedLighting,
    Scene,
    SceneError,
    SphereLight,
    UniformEnvironment,
    replace,
    snyder2005,
)
from scene_ir.bake import cached_bake
from scene_ir.compare import compare
from scene_ir.raycast import camera_rays, intersect
from scene_ir.scenefile import dumps, json_schema, loads
from scene_ir.shade import shade
from scene_ir.stats import interior
from scene_ir.views import reflected_scene
from tests.helpers import run_cli, z_threshold

ALBEDO = 0.5
ENV_MAIN, ENV_ALT = 0.2, 1.0
LAMP = SphereLight(name="alt_lamp", center=(-0.5, 0.0, 0.6), radius=0.1, radiance=20.0)


def _panels() -> Scene:
    """Two one-sided diffuse squares side by side facing the camera, under a uniform environment.

    ``a`` reflects another lighting: a brighter environment and a small lamp 0.6 in front of it, between
    it and the camera (the camera sees through that lamp: it exists only in the reflected scene).
    """
    mat = Diffuse(reflectance=ALBEDO)
    shapes = tuple(
        Rectangle(name=n, center=(x, 0.0, 0.0), u=(0.45, 0.0, 0.0), v=(0.0, 0.45, 0.0), material=mat)
        for n, x in (("a", -0.5), ("b", 0.5))
    )
    return Scene(
        name="panels",
        shapes=shapes,
        environment=UniformEnvironment(radiance=ENV_MAIN),
        camera=Camera(origin=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fov_deg=40.0, width=64, height=32),
        reflected_lighting=ReflectedLighting(
            name="alt", objects=("a",), lights=(LAMP,), environment=UniformEnvironment(radiance=ENV_ALT)
        ),
    )


def _expected(scene: Scene) -> np.ndarray:
    """Radiance at each pixel centre's hit, exact: ρ·L_env on b; on a, ρ·(L_env + (L_lamp − L_env)·r²cosθ/d²)
    (a sphere light wholly above a surface's horizon gives exactly π r² L cosθ / d², and hides as much of the
    environment); the environment where the ray escapes."""
    o, d = camera_rays(scene.camera)
    ids, t = intersect(scene, o, d)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    out = np.full(ids.shape, ENV_MAIN)
    out[ids == 2] = ALBEDO * ENV_MAIN
    to = np.asarray(LAMP.center) - p[ids == 1]
    dist = np.linalg.norm(to, axis=1)
    cos = to[:, 2] / dist
    out[ids == 1] = ALBEDO * (ENV_ALT + (LAMP.radiance - ENV_ALT) * LAMP.radius**2 * cos / dist**2)
    return out


# --------------------------------------------------------------------------- the IR and the builder


def test_reflected_lighting_is_validated():
    s = _panels()
    alt = s.reflected_lighting
    with pytest.raises(SceneError, match=r"reflected_lighting.objects\[0\]: no shape is called 'c'"):
        replace(s, reflected_lighting=replace(alt, objects=("c",)))
    with pytest.raises(SceneError, match="objects is empty"):
        ReflectedLighting(name="x", objects=(), lights=())
    clash = replace(LAMP, name="b")
    with pytest.raises(SceneError, match=r"reflected_lighting.lights\[0\] sphere light 'b': name is used twice"):
        replace(s, reflected_lighting=replace(alt, lights=(clash,)))
    with pytest.raises(SceneError, match="name is used twice"):
        ReflectedLighting(name="x", objects=("a",), lights=(LAMP, LAMP))


def test_reflected_lighting_round_trips_and_keeps_old_files():
    s = _panels()
    text = dumps(s)
    assert loads(text) == s
    jsonschema.validate(json.loads(text), json_schema())
    plain = replace(s, reflected_lighting=None)
    assert "reflected_lighting" not in json.loads(dumps(plain))  # a scene without it: the file it always had
    r = reflected_scene(s)
    assert r.lights == (LAMP,) and r.environment.radiance == ENV_ALT and r.shapes == s.shapes
    assert r.reflected_lighting is None and r.camera == s.camera


def test_builder_conflict_mirrors_the_lamps():
    room, conflict = snyder2005(), snyder2005(conflict=True)
    assert replace(conflict, reflected_lighting=None) == room  # the room itself is unchanged
    alt = conflict.reflected_lighting
    assert alt.name == "conflict"
    assert alt.objects == tuple(s.name for s in room.shapes if s.role == "sphere") and len(alt.objects) == 10
    assert [lt.center for lt in alt.lights] == [(-1.875, 1.875, -3.375), (1.875, 1.875, -3.375)]
    assert all(lt.radius == 0.625 and lt.radiance == 3.0 for lt in alt.lights)
    assert alt.environment.radiance == room.environment.radiance
    assert snyder2005(conflict=True, conflict_ambient=0.2).reflected_lighting.environment.radiance == 0.2
    with pytest.raises(SceneError, match="a conflict needs spheres"):
        snyder2005(conflict=True, spheres=False)


def test_cli_conflict_flag(tmp_path):
    out = tmp_path / "c.json"
    r = run_cli("snyder2005", "-o", out, "--conflict", "--width", "32", "--height", "32")
    assert r.returncode == 0, r.stderr
    assert "reflected lighting 'conflict'" in r.stdout
    assert loads(out.read_text()).reflected_lighting == snyder2005(conflict=True).reflected_lighting
    bad = run_cli("snyder2005", "-o", tmp_path / "d.json", "--conflict", "--no-spheres")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "needs spheres" in bad.stderr
    assert not (tmp_path / "d.json").exists()


# --------------------------------------------------------------------------- the reference


def test_reference_is_exact_on_the_analytic_case():
    """Every region of the Mitsuba render matches the closed form (box filter, region interiors: a pixel at a
    square's edge also sees the background)."""
    s = _panels()
    em.choose_variant("auto")
    ref = em.render_reference(s, spp=256, batches=16, seed=5, rfilter="box")
    assert ref.meta.options.integrator == "stimuluspath"
    expected = _expected(s)
    zmax = z_threshold(2)
    keep = interior(ref.ids, 1)
    for k, name in enumerate(("a", "b"), start=1):
        m = (ref.ids == k) & keep
        mean = float(ref.batches[:, m].mean())
        se = float(ref.batches[:, m].mean(axis=1).std(ddof=1) / math.sqrt(len(ref.batches)))
        z = (mean - float(expected[m].mean())) / se
        assert abs(z) < zmax, (name, mean, float(expected[m].mean()), se)
    # the camera sees through the reflected scene's lamp, and b does not see it at all
    assert abs(float(expected[ref.ids == 1].mean()) / (ALBEDO * ENV_ALT) - 1) > 0.05


def test_reflected_lighting_needs_the_jit_integrator():
    s = _panels()
    with pytest.raises(SceneError, match="is rendered by the stimuluspath integrator only"):
        em.to_mitsuba_dict(s, integrator="prb")
    em.choose_variant("scalar_rgb")
    try:
        with pytest.raises(SceneError, match="needs an llvm_\\* or cuda_\\* variant"):
            em.render_reference(s, spp=4, batches=2, variant="scalar_rgb")
    finally:
        em.choose_variant("auto")


@pytest.mark.slow
def test_room_conflict_changes_only_the_spheres(failure_dir):
    """Default room at 64², box filter, 256 spp in 16 batches, independent seeds; region interiors (1 px margin:
    with a box filter only pixels at an edge mix two objects).

    Walls and patches agree with the veridical render within the suite's z bound; the spheres' group mean is
    more than 10 SE away from it.
    """
    em.choose_variant("auto")
    renders = [
        em.render_reference(
            snyder2005(width=64, height=64, conflict=c), spp=256, batches=16, seed=11 + c, rfilter="box"
        )
        for c in (False, True)
    ]
    cmp = compare(snyder2005(width=64, height=64), renders[0], renders[1], margin=1)["regions"]
    same = [n for n, r in cmp.items() if r["role"] in ("wall", "standard_patch", "comparison_patch") and r["pixels"]]
    bound = z_threshold(len(same))
    bad = {n: cmp[n]["z"] for n in same if abs(cmp[n]["z"]) >= bound}
    assert len(same) == 10 and not bad, bad
    assert abs(cmp["spheres"]["z"]) > 10, cmp["spheres"]


# --------------------------------------------------------------------------- the preview and exports


@pytest.mark.slow
def test_preview_shades_reflectors_in_the_reflected_scene(tmp_path):
    s = snyder2005(width=48, height=48, conflict=True)
    plain = replace(s, reflected_lighting=None)
    a, b = render_preview(plain, cache_dir=tmp_path), render_preview(s, cache_dir=tmp_path)
    spheres = np.isin(a.ids, [k for k, o in enumerate(s.objects, start=1) if o.role == "sphere"])
    assert np.array_equal(a.ids, b.ids) and spheres.sum() > 20
    assert np.array_equal(a.luminance[~spheres], b.luminance[~spheres])  # nothing else changes
    # the sphere pixels are the reflected scene's shading of the same hits
    r = reflected_scene(s)
    o, d = camera_rays(s.camera)
    flat = b.ids.reshape(-1)
    hits = o + intersect(s, o, d)[1].reshape(-1, 1) * d.reshape(-1, 3)
    m = spheres.reshape(-1)
    rb, hit = cached_bake(r, tmp_path, BAKE)  # the preview's own bake of the reflected scene, from its cache
    assert hit
    want = shade(rb, r, flat[m], hits[m], d.reshape(-1, 3)[m])
    np.testing.assert_allclose(b.luminance.reshape(-1)[m], want, rtol=1e-5, atol=1e-7)
    assert abs(b.regions["spheres"].mean / a.regions["spheres"].mean - 1) > 0.2  # 31% at 48²
    assert "reflected-lighting" in [x.key for x in b.approximations]
    with pytest.raises(ValueError, match="needs the reflected scene's bake"):
        shade(rb, s, flat[m], hits[m], d.reshape(-1, 3)[m])


def test_exports_keep_and_record_it(tmp_path):
    s = snyder2005(width=32, height=32, conflict=True)
    doc, blob = gltf.to_gltf(s)
    assert "reflected-lighting" in [a.key for a in gltf.approximations(s)]
    assert gltf.from_gltf(doc, blob).reflected_lighting == s.reflected_lighting
    assert "reflected-lighting" in [a.key for a in usd.approximations(s)]
    assert usd.from_usd(usd.to_usd(s)).reflected_lighting == s.reflected_lighting
    # a file whose reflectors were removed by another tool: the record is dropped, and the report says so
    doc["extras"]["scene_ir"]["reflected_lighting"]["objects"] = ["sphere1", "no_such_sphere"]
    scene, rep = gltf.import_gltf(doc, blob)
    assert scene.reflected_lighting is None
    assert any("no_such_sphere" in line.result and line.status == "ignored" for line in rep.lines)
    approx = em.write(s, tmp_path / "c.xml")
    assert "reflected-lighting" in [a.key for a in approx]
    assert "stimuluspath" not in (tmp_path / "c.xml").read_text()
