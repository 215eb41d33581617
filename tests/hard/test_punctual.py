"""Point and directional lights: exact irradiance on a plane, hard shadows, file formats, re-framing.

Every tier against the analytic answer: a white Lambertian plane (ρ = 1) shows radiance ρ·E/π with
E = I·cosθ/d² under a point light and E = E₀·cosθ under a directional light. Mitsuba is checked with a
z-test of a region mean against that answer (box filter, so the answer is averaged over each pixel's
area: 8×8 sub-pixel rays) at the suite's significance level (one check per test: |z| < z_threshold(1)
= 3.89); the preview and the bake evaluate the formula itself, so they are checked to float rounding.
Renders are 32²–48².
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import (
    Camera,
    Diffuse,
    DirectionalLight,
    PointLight,
    Rectangle,
    Scene,
    SceneError,
    UniformEnvironment,
    dumps,
    loads,
    replace,
)
from scene_ir.bake import BakeSettings, bake, bake_key, punctual_irradiance, radiance_image
from scene_ir.compare import compare
from scene_ir.frame import render_frame, transform
from scene_ir.raycast import camera_rays, has_surface, id_map
from scene_ir.result import RenderResult
from scene_ir.stats import interior, mean_se, region_stats
from tests.helpers import images_on_failure, issues_text, validate_gltf, z_threshold

SIZE = 32
#: float32 rounding of Mitsuba's accumulation: the floor of a region's standard error in a noise-free image.
F32_FLOOR = 4 * 2.0**-24

POINT = PointLight(name="bulb", position=(0.4, 1.3, 0.6), intensity=2.0)
SUN = DirectionalLight(name="sun", direction=(0.5, -1.6, -0.7), irradiance=0.8)


def plane_scene(lights, size=SIZE, checks=1):
    """A white one-sided plane y = 0 (6 × 6 units, ``checks``² equal cells) seen from above, the given lights."""
    mat = Diffuse(reflectance=1.0) if checks == 1 else Diffuse(checks=((1.0,) * checks,) * checks)
    plane = Rectangle(name="plane", role="wall", center=(0, 0, 0), u=(3, 0, 0), v=(0, 0, -3), material=mat)
    cam = Camera(origin=(0, 2.5, 3.0), target=(0, 0, 0.3), fov_deg=40, width=size, height=size)
    return Scene(name="punctual", shapes=(plane,), lights=tuple(lights), camera=cam)


def plane_points(cam, sub=1):
    """Plane (y = 0) points of the rays through an sub × sub grid in each pixel: (H, W, sub², 3)."""
    big = replace(cam, width=cam.width * sub, height=cam.height * sub)
    o, d = camera_rays(big)
    p = o + (-o[1] / d[..., 1])[..., None] * d
    return p.reshape(cam.height, sub, cam.width, sub, 3).transpose(0, 2, 1, 3, 4).reshape(cam.height, cam.width, -1, 3)


def box_expected(s, sub=8, shadow=None):
    """ρ·E/π averaged over each pixel's area (a box filter) from sub × sub rays per pixel: rays that miss the
    plane (id 1) give 0, and so do plane points in the analytic ``shadow`` square ((cx, cz), half size)."""
    cam = s.camera
    big = replace(cam, width=cam.width * sub, height=cam.height * sub)
    ids, _ = id_map(s, big)
    o, d = camera_rays(big)
    p = o + (-o[1] / d[..., 1])[..., None] * d
    e = np.where(ids == 1, analytic_irradiance(s.lights, p), 0.0) / math.pi
    if shadow is not None:
        (cx, cz), half = shadow
        e[(ids == 1) & (np.abs(p[..., 0] - cx) < half) & (np.abs(p[..., 2] - cz) < half)] = 0.0
    return e.reshape(cam.height, sub, cam.width, sub).mean(axis=(1, 3))


def analytic_irradiance(lights, p):
    """Unshadowed irradiance of the lights at plane points p (..., 3), normal +y."""
    e = np.zeros(p.shape[:-1])
    for lt in lights:
        if isinstance(lt, PointLight):
            w = np.asarray(lt.position) - p
            d = np.linalg.norm(w, axis=-1)
            e += lt.intensity * np.maximum(w[..., 1], 0) / d**3
        else:
            e += lt.irradiance * max(0.0, -lt.unit_direction[1])
    return e


def z_of(batches, mask, truth):
    """z of the batches' region mean against ``truth`` (SE floored at float32 rounding)."""
    m, se = mean_se(batches[:, mask].astype(np.float64).mean(axis=1))
    return (m - truth) / math.hypot(se, F32_FLOOR * truth), m, se


# --------------------------------------------------------------------------- irradiance on a plane


@pytest.mark.parametrize("kind", ["point", "directional", "both"])
def test_irradiance_on_a_plane_in_every_tier(kind, record, failure_dir):
    """Guards against a wrong unit or falloff: I·cosθ/d² (point), E·cosθ (directional), ρ = 1."""
    lights = {"point": (POINT,), "directional": (SUN,), "both": (POINT, SUN)}[kind]
    s = plane_scene(lights)
    exact_px = box_expected(s)
    exact_c = analytic_irradiance(lights, plane_points(s.camera)[:, :, 0]) / math.pi  # at pixel centres
    ref = em.render_reference(s, spp=64, batches=8, rfilter="box", notice=lambda m: None)
    keep = np.zeros((SIZE, SIZE), bool)
    keep[4:-4, 4:-4] = True
    z, m, se = z_of(ref.batches, keep, float(exact_px[keep].mean()))
    prev = pv.render_preview(s)
    prev_err = float(np.abs(prev.luminance / exact_c - 1).max())
    b = bake(s)
    front = b.faces_of(1)[0]
    bake_err = float(np.abs(front.direct / analytic_irradiance(lights, front.positions) - 1).max())
    record(
        kind=kind, exact=float(exact_px[keep].mean()), mitsuba=m, se=se, z=z, preview_rel=prev_err, bake_rel=bake_err
    )
    with images_on_failure(failure_dir / "mitsuba", exact_px, ref, "mitsuba"):
        assert abs(z) < z_threshold(1), (m, se, exact_px[keep].mean())
    with images_on_failure(failure_dir / "preview", exact_c, prev, "preview"):
        assert prev_err < 1e-6  # float32 output of a float64 formula
    assert bake_err < 1e-12
    assert ref.regions["bulb" if kind != "directional" else "sun"]["pixels"] == 0


def test_mitsuba_scalar_rgb_takes_the_same_spectra():
    """The emitters' ``rgb`` spectra load and give the same light in scalar_rgb as in llvm_ad_mono."""
    s = plane_scene((POINT, SUN), size=16)
    exact = box_expected(s)
    ref = em.render_reference(s, spp=32, batches=4, variant="scalar_rgb", rfilter="box", notice=lambda m: None)
    keep = np.ones((16, 16), bool)
    z, m, se = z_of(ref.batches, keep, float(exact.mean()))
    assert ref.meta["variant"] == "scalar_rgb" and abs(z) < z_threshold(1), (m, se, exact.mean())
    em.choose_variant("auto", notice=lambda m: None)


def test_splitpath_every_lamp_includes_delta_lights():
    """The bench's Python integrator with ``all_lights`` samples point and directional lights too (the latter
    is an infinite emitter but not an environment): the plane's mean within z_threshold(1) = 3.89 SE of the
    analytic value."""
    import mitsuba as mi

    from scene_ir_app.integrators import register

    em.choose_variant("auto", notice=lambda m: None)
    register()
    s = plane_scene((POINT, SUN), size=16)
    d = em.to_mitsuba_dict(s, spp=16, rfilter="box", integrator="splitpath")
    d["integrator"].update({"split": 1, "all_lights": True})
    sc = em.load(d)
    imgs = np.stack([np.asarray(mi.render(sc, spp=16, seed=100 + k))[..., 0] for k in range(4)])
    z, m, se = z_of(imgs, np.ones((16, 16), bool), float(box_expected(s).mean()))
    assert abs(z) < z_threshold(1), (m, se)


# --------------------------------------------------------------------------- hard shadows


def shadow_scene(light, size=48):
    """The plane (12 × 12 equal checks: bake sub-quads of 0.125) under a black two-sided square at y = 1."""
    s = plane_scene((light,), size=size, checks=12)
    wall = Rectangle(
        name="wall",
        center=(0, 1, 0),
        u=(0.5, 0, 0),
        v=(0, 0, -0.5),
        material=Diffuse(reflectance=0.0, two_sided=True),
    )
    cam = replace(s.camera, origin=(0, 3.0, 3.2), target=(0, 0, 0), fov_deg=50)
    return replace(s, shapes=s.shapes + (wall,), camera=cam)


LAMP = PointLight(name="lamp", position=(0, 2, 0), intensity=3.0)  # shadow |x|, |z| < 1
BEAM = DirectionalLight(name="beam", direction=(0.3, -1, 0.2), irradiance=1.5)  # shadow (0.3, 0.2) ± 0.5


def shadow_of(light):
    """The wall's analytic shadow on the plane: ((cx, cz), half size)."""
    return ((0.0, 0.0), 1.0) if isinstance(light, PointLight) else ((0.3, 0.2), 0.5)


def shadow_masks(s, light, margin):
    """Pixels on the plane whose point lies in the shadow's core / well outside it (``margin`` units)."""
    ids, _ = id_map(s)
    p = plane_points(s.camera)[:, :, 0]
    (cx, cz), half = shadow_of(light)
    dx, dz = np.abs(p[..., 0] - cx), np.abs(p[..., 2] - cz)
    on = (ids == 1) & interior(ids, 1)  # not next to the wall's outline (rasterizers may differ there)
    core = on & (dx < half - margin) & (dz < half - margin)
    lit = on & ((dx > half + margin) | (dz > half + margin)) & (np.abs(p[..., 0]) < 2.8) & (np.abs(p[..., 2]) < 2.8)
    return core, lit, p


@pytest.mark.parametrize("light", [LAMP, BEAM], ids=["point", "directional"])
def test_light_behind_a_wall_casts_a_hard_shadow(light, record, failure_dir):
    """Guards against light through occluders: the shadow's core is 0 in Mitsuba, the preview and the bake,
    and Mitsuba's plane (every pixel, shadow edges included) matches the analytic box-filtered image."""
    s = shadow_scene(light)
    core, lit, p = shadow_masks(s, light, 0.2)
    exact = analytic_irradiance((light,), p) / math.pi
    ref = em.render_reference(s, spp=32, batches=8, rfilter="box", notice=lambda m: None)
    prev = pv.render_preview(s)
    b = bake(s, BakeSettings(hemi_samples=32))
    baked, ids = radiance_image(b, s)
    lit_level = float(exact[lit].mean())
    out = {
        t: (float(img[core].max()), float(img[lit].mean()))
        for t, img in (("mitsuba", ref.luminance), ("preview", prev.luminance), ("bake", baked))
    }
    z, m, se = z_of(ref.batches, ids == 1, float(box_expected(s, shadow=shadow_of(light))[ids == 1].mean()))
    record(light=light.type, core_px=int(core.sum()), lit_px=int(lit.sum()), exact_lit=lit_level, z_plane=z, **out)
    assert core.sum() > 30 and lit.sum() > 300
    for tier, (core_max, _) in out.items():
        assert core_max <= 1e-9 * lit_level, (tier, core_max)
    assert np.abs(prev.luminance[lit] / exact[lit] - 1).max() < 1e-6
    assert out["bake"][1] == pytest.approx(lit_level, rel=0.02)  # linear between vertices
    with images_on_failure(failure_dir, box_expected(s, shadow=shadow_of(light)), ref, "mitsuba"):
        assert abs(z) < z_threshold(1), (m, se)
    # the bake's vertices: visibility 0 or 1 from one shadow ray at each probe, matching the shadow's square
    front = b.faces_of(1)[0]
    vis = front.visibility[light.name]
    (cx, cz), half = shadow_of(light)
    gap = np.maximum(np.abs(front.probes[:, 0] - cx), np.abs(front.probes[:, 2] - cz)) - half
    assert set(np.unique(vis)) == {0.0, 1.0}
    assert (vis[gap < -1e-9] == 0).all() and (vis[gap > 1e-9] == 1).all()
    exact_v = vis * analytic_irradiance((light,), front.positions)
    assert np.abs(front.direct - exact_v).max() <= 1e-12 * exact_v.max()
    # one shadow ray per point (what the preview uses), here at the probes, agrees with the baked visibility
    want = punctual_irradiance(s, light, front.probes, front.normals)
    assert np.array_equal(want > 0, vis > 0)


def test_light_between_surfaces_reaches_a_wall_only_by_interreflection(record, failure_dir):
    """The bake's first bounce from a directional light: a wall it cannot light directly, against Mitsuba."""
    floor = Rectangle(
        name="floor",
        role="wall",
        center=(0, 0, 0),
        u=(1, 0, 0),
        v=(0, 0, -1),
        material=Diffuse(checks=((0.8,) * 4,) * 4),
    )
    back = Rectangle(
        name="back",
        role="wall",
        center=(0, 1, -1),
        u=(1, 0, 0),
        v=(0, 1, 0),
        material=Diffuse(checks=((0.6,) * 4,) * 4),
    )
    cam = Camera(origin=(0, 1.2, 2.2), target=(0, 0.6, -0.5), fov_deg=50, width=32, height=32)
    down = DirectionalLight(name="down", direction=(0, -1, 0), irradiance=2.0)  # grazes the back wall: cos 0
    s = Scene(shapes=(floor, back), lights=(down,), camera=cam)
    ref = em.render_reference(s, spp=256, batches=16, notice=lambda m: None)
    baked, _ = radiance_image(bake(s), s)
    prev = pv.render_preview(s)
    res = compare(s, ref, RenderResult(prev.luminance), margin=2)["regions"]
    bake_bias = compare(s, ref, RenderResult(baked), margin=2)["regions"]["back"]["bias_pct"] / 100
    record(
        back_bias_pct=res["back"]["bias_pct"],
        back_se_pct=res["back"]["bias_se_pct"],
        floor_bias_pct=res["floor"]["bias_pct"],
        bake_back_bias=bake_bias,
    )
    # two checks (floor, back): Bonferroni gives z_threshold(2) = 4.06, looser than the 4 and 3 SE these bounds
    # have always used, so they stay
    z2 = z_threshold(2)
    with images_on_failure(failure_dir / "preview", ref, prev, "preview"):
        assert res["floor"]["bias_pct"] == pytest.approx(0.0, abs=0.5 + min(z2, 4) * res["floor"]["bias_se_pct"])
        assert abs(res["back"]["bias_pct"]) < 5 + min(z2, 3) * res["back"]["bias_se_pct"]
    with images_on_failure(failure_dir / "bake", ref, baked, "bake"):
        assert abs(bake_bias) < 0.05
    assert ref.regions["back"]["mean"] > 0.05  # the wall is lit, by the floor alone


# --------------------------------------------------------------------------- files and sidecars


def both_scene():
    s = shadow_scene(LAMP, size=32)
    return replace(s, lights=(LAMP, BEAM), environment=UniformEnvironment(radiance=0.1))


def test_json_round_trip_regions_and_bake_key(tmp_path):
    """Both kinds survive JSON exactly; they have ids but no pixels; new or changed lights miss the bake cache."""
    s = both_scene()
    again = loads(dumps(s))
    assert again == s and isinstance(again.lights[0], PointLight) and isinstance(again.lights[1], DirectionalLight)
    ids, _ = id_map(s)
    assert set(np.unique(ids)) <= {0, 1, 2} and not has_surface(s.lights[0]) and not has_surface(s.lights[1])
    regions = region_stats(s, ids, np.ones((2, 32, 32)))
    assert regions["lamp"]["pixels"] == regions["beam"]["pixels"] == regions["lights"]["pixels"] == 0
    assert regions["lamp"]["mean"] is None
    res = compare(s, RenderResult(np.ones((32, 32)), batches=np.ones((2, 32, 32))), RenderResult(np.ones((32, 32))))
    assert res["regions"]["lamp"] == {"kind": "object", "role": "light", "pixels": 0}
    small = BakeSettings(light_samples=4, hemi_samples=8, subdiv=1)
    keys = {
        bake_key(x, small)
        for x in (
            s,
            replace(s, lights=(LAMP,)),
            replace(s, lights=(replace(LAMP, intensity=3.5), BEAM)),
            replace(s, lights=(LAMP, replace(BEAM, direction=(0.3, -1, 0.25)))),
        )
    }
    assert len(keys) == 4


def test_gltf_writes_khr_punctual_lights_validator_clean(tmp_path):
    """Raw JSON: intensities, translation, a rotation taking −Z onto the direction to float64, no mesh."""
    from exporters import gltf

    s = both_scene()
    paths = [tmp_path / "s.glb", tmp_path / "s.gltf"]
    for p in paths:
        gltf.write(s, p)
    for r in validate_gltf(paths):
        assert (r["issues"]["numErrors"], r["issues"]["numWarnings"]) == (0, 0), issues_text(r)
    doc = json.loads((tmp_path / "s.gltf").read_text())
    lights = doc["extensions"]["KHR_lights_punctual"]["lights"]
    nodes = {n["name"]: n for n in doc["nodes"]}
    lamp, beam = nodes["lamp"], nodes["beam"]
    assert "mesh" not in lamp and "mesh" not in beam
    assert lights[lamp["extensions"]["KHR_lights_punctual"]["light"]] == {
        "name": "lamp",
        "type": "point",
        "color": [1.0, 1.0, 1.0],
        "intensity": 3.0,
    }
    assert lights[beam["extensions"]["KHR_lights_punctual"]["light"]]["type"] == "directional"
    assert lights[beam["extensions"]["KHR_lights_punctual"]["light"]]["intensity"] == 1.5
    assert lamp["translation"] == [0.0, 2.0, 0.0]
    assert lamp["extras"]["scene_ir"] == {"type": "point_light", "role": "light"}
    assert beam["extras"]["scene_ir"] == {"type": "directional_light", "role": "light"}
    x, y, z, w = beam["rotation"]
    u = np.array([x, y, z])
    t = 2 * np.cross(u, [0, 0, -1.0])
    down = np.array([0, 0, -1.0]) + w * t + np.cross(u, t)
    assert np.abs(down - np.array(BEAM.unit_direction)).max() < 1e-15
    items = {a["item"] for a in doc["extras"]["scene_ir"]["approximations"]}
    assert {"point lights", "directional lights", "light units"} <= items and "sphere lights" not in items


@pytest.mark.parametrize("direction", [(0.3, -1, 0.2), (0, 0, 1), (0.1, 0.2, 1.0), (0, 0, -1), (1, 0, 0)])
def test_rotation_from_minus_z_is_exact(direction):
    lt = DirectionalLight(name="d", direction=direction, irradiance=1.0)
    x, y, z, w = lt.rotation_from_minus_z
    u = np.array([x, y, z])
    t = 2 * np.cross(u, [0, 0, -1.0])
    assert abs(math.hypot(*lt.rotation_from_minus_z) - 1) < 1e-15
    assert np.abs(np.array([0, 0, -1.0]) + w * t + np.cross(u, t) - np.array(lt.unit_direction)).max() < 1e-15


def test_usd_writes_normalized_point_and_distant_lights(tmp_path):
    """Raw attributes: treatAsPoint, radius 0, normalize, 4·I; DistantLight angle 0, E, orient −Z -> direction."""
    from pxr import Gf, Usd, UsdGeom

    from exporters import usd

    s = both_scene()
    usd.write(s, tmp_path / "s.usda")
    stage = Usd.Stage.Open(str(tmp_path / "s.usda"))
    assert usd.validate(stage) == []
    lamp, beam = stage.GetPrimAtPath("/World/lamp"), stage.GetPrimAtPath("/World/beam")
    assert lamp.GetTypeName() == "SphereLight" and beam.GetTypeName() == "DistantLight"
    get = lambda prim, name: prim.GetAttribute(name).Get()  # noqa: E731
    assert get(lamp, "treatAsPoint") is True and get(lamp, "inputs:radius") == 0.0
    assert get(lamp, "inputs:normalize") is True and get(lamp, "inputs:intensity") == 4 * LAMP.intensity
    assert get(lamp, "inputs:exposure") == 0.0 and tuple(get(lamp, "inputs:color")) == (1.0, 1.0, 1.0)
    assert get(lamp, "xformOp:translate") == Gf.Vec3d(0, 2, 0)
    assert lamp.GetAttribute("xformOp:translate").GetTypeName() == "double3"
    assert get(beam, "inputs:angle") == 0.0 and get(beam, "inputs:normalize") is True
    assert get(beam, "inputs:intensity") == BEAM.irradiance
    assert beam.GetAttribute("xformOp:orient").GetTypeName() == "quatd"
    m = UsdGeom.Xformable(beam).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
    down = np.array(m.TransformDir(Gf.Vec3d(0, 0, -1)))
    assert np.abs(down - np.array(BEAM.unit_direction)).max() < 1e-15
    assert lamp.GetCustomData()["scene_ir"]["type"] == "point_light"
    assert beam.GetCustomData()["scene_ir"]["irradiance"] == BEAM.irradiance
    items = {a["item"] for a in usd.approximations(s)}
    assert {"point lights", "directional lights"} <= items


# --------------------------------------------------------------------------- re-framing


def test_reframing_keeps_the_light(record, failure_dir):
    """Moved by o and scaled by s: point intensity × s², position moved; directional unchanged; same image."""
    s = both_scene()
    off, k = (3.0, -2.0, 5.0), 0.25
    t = transform(s, off, k)
    assert t.lights[0].intensity == LAMP.intensity * k * k
    assert t.lights[0].position == tuple((np.array(LAMP.position) - off) * k)
    assert t.lights[1] == BEAM
    a, b = pv.render_preview(s).luminance, pv.render_preview(t).luminance
    on = a > 0
    prev_err = float(np.abs(b[on] / a[on] - 1).max())
    far = transform(s, (-1e4, 0, 0), 1.0)  # 1e4 away: render_frame re-frames it
    assert render_frame(far) is not None
    r0 = em.render_reference(s, spp=32, batches=8, rfilter="box", notice=lambda m: None)
    r1 = em.render_reference(far, spp=32, batches=8, seed=7, rfilter="box", notice=lambda m: None)
    m0, se0 = r0.regions["plane"]["mean"], r0.regions["plane"]["se"]
    m1, se1 = r1.regions["plane"]["mean"], r1.regions["plane"]["se"]
    z = (m1 - m0) / math.hypot(se0, se1, F32_FLOOR * m0)
    record(preview_rel=prev_err, mitsuba=[m0, se0, m1, se1], z=z, frame=r1.meta["frame"])
    assert prev_err < 1e-5
    assert r1.meta["frame"] is not None
    with images_on_failure(failure_dir, r0, r1, "reframed"):
        assert abs(z) < z_threshold(1), (m0, se0, m1, se1)


# --------------------------------------------------------------------------- explicit dispatch


def test_unknown_objects_are_refused_not_taken_for_spheres():
    """The design review's request: a type a branch does not know raises SceneError naming it."""
    with pytest.raises(SceneError, match="PointLight is not supported by the Mitsuba reference"):
        em._shape_entry(LAMP)
    with pytest.raises(SceneError, match="str is not supported here"):
        has_surface("a string")
    from scene_ir.bake.shapes import shape_bake

    with pytest.raises(SceneError, match="DirectionalLight is not supported by the light bake"):
        shape_bake(BEAM)


# --------------------------------------------------------------------------- the browser viewer


@pytest.mark.browser
def test_viewer_draws_the_point_lights_light_and_shadow(record):
    """The three.js viewer (headless Chromium) draws the bake: the lamp's light on the plane and its shadow."""
    from scene_ir_app import view

    assert view.chromium_path(), "no Chromium: tools/setup.sh installs Debian's chromium when run as root"
    s = shadow_scene(LAMP, size=32)
    b = bake(s, BakeSettings(hemi_samples=32))
    rep = view.snapshot_served(view.serve(view.site_files(s, b)), frames=2)
    assert rep["error"] is None and rep["console"] == [], rep
    lum = rep["luminance"]
    core, lit, p = shadow_masks(s, LAMP, 0.2)
    exact = analytic_irradiance((LAMP,), p) / math.pi
    lit_bias = float(lum[lit].mean() / exact[lit].mean() - 1)
    record(core_max=float(lum[core].max()), lit_bias=lit_bias, worst_lit=float(np.abs(lum[lit] / exact[lit] - 1).max()))
    assert core.sum() > 10 and lum[core].max() <= 1e-6 * exact[lit].mean()
    assert abs(lit_bias) < 0.02
    items = {a["item"] for a in view.approximations(s, b)}
    assert "point and directional lights (viewer)" in items
