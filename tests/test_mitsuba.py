"""Mitsuba 3 exporter and reference renderer: analytic checks, dict = XML, the room.

Renders are 64² or smaller at modest spp; means are compared to analytic
values by z-scores built from the batch standard errors.
"""

import math

import numpy as np
import pytest

import exporters.mitsuba as em
import exporters.mitsuba.variant as em_variant
from scene_ir import Camera, Diffuse, Plastic, Rectangle, Scene, SceneError, Sphere, UniformEnvironment, replace
from scene_ir.raycast import id_map
from scene_ir.stats import interior
from tests.helpers import assert_regions_agree, images_on_failure, z_threshold


def plane_scene(rho=0.6, L=0.5, two_sided=False, flip=False, size=32, checks=None):
    mat = Diffuse(checks=checks, two_sided=two_sided) if checks else Diffuse(reflectance=rho, two_sided=two_sided)
    v = (0, -1, 0) if flip else (0, 1, 0)
    return Scene(
        shapes=(Rectangle(name="plane", role="wall", center=(0, 0, 0), u=(1, 0, 0), v=v, material=mat),),
        environment=UniformEnvironment(radiance=L),
        camera=Camera(origin=(0, 0, 3), target=(0, 0, 0), fov_deg=50, width=size, height=size),
    )


def z(mean, se, truth):
    return (mean - truth) / se


def test_diffuse_plane_under_uniform_environment():
    """A Lambertian plane of reflectance rho under uniform radiance L shows rho·L; the background shows L."""
    rho, L = 0.6, 0.5
    r = em.render_reference(plane_scene(rho, L), spp=64, batches=8, rfilter="box")
    plane = r.regions["plane"]
    assert plane["pixels"] > 100
    assert abs(z(plane["mean"], plane["se"], rho * L)) < z_threshold(1)
    bg = r.luminance[(r.ids == 0) & interior(r.ids)]
    assert bg.size > 100 and np.allclose(bg, L, rtol=1e-5)
    assert r.luminance.dtype == np.float32 and r.stderr.shape == r.luminance.shape


def test_one_sided_is_black_from_behind_two_sided_is_not():
    L = 0.5
    back = em.render_reference(plane_scene(0.6, L, flip=True), spp=16, batches=4, rfilter="box")
    assert back.regions["plane"]["mean"] == 0.0
    both = em.render_reference(plane_scene(0.6, L, two_sided=True, flip=True), spp=64, batches=8, rfilter="box")
    p = both.regions["plane"]
    assert abs(z(p["mean"], p["se"], 0.3)) < z_threshold(1)


def test_check_grid_orientation_and_exact_values():
    """Grid row 0 lies at the -v edge, column 0 at the -u edge; each cell shows rho·L exactly (nearest filter)."""
    grid = ((0.1, 0.2), (0.3, 0.9))
    L = 1.0
    s = plane_scene(L=L, checks=grid, size=48)
    r = em.render_reference(s, spp=256, batches=4, rfilter="box")
    rect = s.shapes[0]
    from scene_ir.raycast import project

    for i in range(2):
        for j in range(2):
            x, y = project(s.camera, np.array([rect.cell_center(i, j, 2, 2)]))[0]
            val = r.luminance[int(y), int(x)]
            se = r.stderr[int(y), int(x)]
            assert abs(val - grid[i][j] * L) < max(z_threshold(4) * se, 1e-6), (i, j, val)


def test_plastic_sphere_reflects_fresnel_at_normal_incidence():
    """A black-based smooth plastic sphere under uniform L shows F(0)·L at its centre (0.0387·L)."""
    L = 1.0
    p = Plastic()
    s = Scene(
        shapes=(Sphere(name="ball", role="sphere", center=(0, 0, 0), radius=1.0, material=p),),
        environment=UniformEnvironment(radiance=L),
        camera=Camera(origin=(0, 0, 5), target=(0, 0, 0), fov_deg=10, width=9, height=9),
    )
    r = em.render_reference(s, spp=64, batches=4, rfilter="box")
    centre = r.luminance[4, 4]
    assert centre == pytest.approx(p.normal_fresnel * L, rel=0.02)


def test_dict_and_xml_give_the_same_image(small_room, tmp_path):
    mi = em._import_mitsuba()[0]
    em.choose_variant("auto")
    s = replace(small_room, camera=replace(small_room.camera, width=32, height=32))
    paths = em.write_xml(s, tmp_path / "room.xml")
    assert (tmp_path / "room_textures" / "floor.exr").is_file() and paths[-1] == tmp_path / "room.xml"
    a = np.asarray(mi.render(em.load(em.to_mitsuba_dict(s, spp=8)), seed=5))
    b = np.asarray(mi.render(mi.load_file(str(tmp_path / "room.xml"), spp=8, optimize=False), seed=5))
    assert a.shape == b.shape == (32, 32, 1)
    assert np.abs(a - b).max() <= 1e-5 * max(1.0, float(a.max()))
    xml = (tmp_path / "room.xml").read_text()
    assert 'filter_type" value="nearest"' in xml and '<integer name="width"' in xml


def test_xml_texture_holds_the_grid_exactly(small_room, tmp_path):
    mi = em._import_mitsuba()[0]
    em.write_xml(small_room, tmp_path / "r.xml")
    arr = np.asarray(mi.Bitmap(str(tmp_path / "r_textures" / "floor.exr")))
    assert arr.shape[:2] == (20, 10)
    np.testing.assert_array_equal(arr.reshape(20, 10), np.float32(small_room.get("floor").material.grid))


def test_room_renders_with_every_visible_region(small_room):
    r = em.render_reference(small_room, spp=32, batches=4)
    assert np.isfinite(r.luminance).all() and (r.luminance >= 0).all()
    ids, _ = id_map(small_room)
    visible = {small_room.objects[k - 1].name for k in np.unique(ids) if k}
    for name in visible:
        reg = r.regions[name]
        assert reg["pixels"] > 0 and math.isfinite(reg["mean"]) and reg["se"] is not None
    std, comp = r.regions["standard"], r.regions["comparison"]
    assert std["mean"] > 5 * comp["mean"] > 0  # the standard is lit, the comparison is in the partition's shade
    assert r.meta["spp"] == 32 and r.meta["batches"] == 4 and len(r.meta["seeds"]) == 4


def test_batches_are_independent_and_reproducible():
    s = plane_scene(size=16)
    a = em.render_reference(s, spp=8, batches=2, seed=3)
    b = em.render_reference(s, spp=8, batches=2, seed=3)
    # The same seeds give the same samples. Mitsuba's llvm film adds the Gaussian filter's splats with
    # atomic float adds in whatever order its threads run, so a repeat agrees to float32 rounding, not to
    # the bit (measured on 2 cores: 1 in 3 repeats differed, by under 1e-6 relative).
    assert np.allclose(a.batches, b.batches, rtol=1e-5, atol=0)
    spread = np.abs(a.batches[0] - a.batches[1]).max()
    assert spread > 1e-3 * np.abs(a.batches).max()  # independent batches differ by far more than that


def test_variant_fallback_and_errors(monkeypatch):
    notes = []
    monkeypatch.setattr(em_variant, "llvm_library", lambda: None)
    assert em.choose_variant("auto", notice=notes.append) == "scalar_rgb"
    assert len(notes) == 1 and "scalar_rgb" in notes[0] and "\n" not in notes[0]
    with pytest.raises(SceneError, match="needs libLLVM"):
        em.choose_variant("llvm_ad_rgb")
    with pytest.raises(SceneError, match="unknown variant"):
        em.choose_variant("vulkan")
    r = em.render_reference(plane_scene(size=8), spp=4, batches=2, variant="scalar_rgb")
    assert r.meta["variant"] == "scalar_rgb"


@pytest.mark.skipif(em.llvm_library() is None, reason="no libLLVM >= 16 on this machine")
def test_llvm_and_scalar_agree(failure_dir):
    """The default (llvm) variant has the same expected image as scalar_rgb."""
    s = plane_scene(rho=0.4, L=0.8, size=16)
    a = em.render_reference(s, spp=64, batches=8, variant="llvm_ad_rgb", rfilter="box")
    b = em.render_reference(s, spp=64, batches=8, variant="scalar_rgb", rfilter="box")
    assert_regions_agree(a, b, ["plane"], out_dir=failure_dir / "llvm_vs_scalar", label="scalar", min_checked=1)
    assert em.choose_variant("auto") == "llvm_ad_mono"
    c = em.render_reference(s, spp=64, batches=8, variant="llvm_ad_mono", rfilter="box")
    a1 = em.render_reference(s, spp=64, batches=8, variant="llvm_ad_rgb", rfilter="box")
    with images_on_failure(failure_dir / "mono_vs_rgb", a1, c, "mono"):
        assert np.array_equal(c.batches, a1.batches)  # grey scene: mono is rgb's luminance, bit for bit


def test_auto_prefers_a_usable_cuda_device(monkeypatch):
    """``auto`` asks for cuda_ad_mono when Dr.Jit reports a CUDA device, and keeps today's choice otherwise."""
    asked = []
    monkeypatch.setattr(em_variant, "cuda_usable", lambda: True)
    import mitsuba as mi

    monkeypatch.setattr(mi, "set_variant", lambda v: asked.append(v))
    assert em.choose_variant("auto") == "cuda_ad_mono" and asked == ["cuda_ad_mono"]
    monkeypatch.setattr(em_variant, "cuda_usable", lambda: False)
    expected = "llvm_ad_mono" if em.llvm_library() else "scalar_rgb"
    assert em.choose_variant("auto", notice=lambda m: None) == expected
    monkeypatch.undo()
    import drjit as dr

    assert em.cuda_usable() == bool(dr.has_backend(dr.JitBackend.CUDA))  # False on a machine without a GPU


def test_point_and_directional_lights_as_mitsuba_emitters(tmp_path):
    """``point`` (position, intensity) and ``directional`` (unit direction, irradiance) emitters, in the dict and
    the XML (same image for the same seed); with a lamp present the environment's sampling weight stays 0, and
    power weights follow 4πI (point) and E·πR² (directional)."""
    from scene_ir import DirectionalLight, PointLight

    mi = em._import_mitsuba()[0]
    em.choose_variant("auto")
    pt = PointLight(name="bulb", position=(0.2, 0.3, 1.0), intensity=2.0)
    sun = DirectionalLight(name="sun", direction=(0, 0, -2), irradiance=0.5)
    s = replace(plane_scene(size=16), lights=(pt, sun))
    d = em.to_mitsuba_dict(s, spp=8, light_weights="power")
    assert d["bulb"]["type"] == "point" and d["bulb"]["position"] == [0.2, 0.3, 1.0]
    assert d["bulb"]["intensity"]["value"] == 2.0
    assert d["sun"] == {
        "type": "directional",
        "direction": [0.0, 0.0, -1.0],
        "irradiance": {"type": "rgb", "value": 0.5},
        "sampling_weight": pytest.approx(em.lamp_power(s, sun) / max(em.lamp_power(s, sun), 8 * math.pi)),
    }
    assert em.lamp_power(s, pt) == pytest.approx(8 * math.pi) and d["environment"]["sampling_weight"] == 0.0
    em.write_xml(s, tmp_path / "p.xml")
    a = np.asarray(mi.render(em.load(em.to_mitsuba_dict(s, spp=8)), seed=3))
    b = np.asarray(mi.render(mi.load_file(str(tmp_path / "p.xml"), spp=8, optimize=False), seed=3))
    assert np.abs(a - b).max() <= 1e-5 * float(a.max()) and a.max() > 0
