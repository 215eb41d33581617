"""The core light bake, checked without any rasterizer (no EGL) against the Mitsuba path tracer.

Renders are 64² (small, as the suite asks) with 16 batches for honest error bars.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from scene_ir import Camera, Diffuse, Rectangle, RenderHints, Scene, SphereLight, UniformEnvironment, replace
from scene_ir.bake import BakeSettings, bake, bake_key, cached_bake, radiance_image
from scene_ir.raycast import cell_map
from scene_ir.stats import interior, mean_se, region_masks
from tests.helpers import images_on_failure, z_threshold

GRID = ((0.2, 0.8, 0.4, 0.6), (0.9, 0.3, 0.7, 0.1), (0.5, 0.25, 0.75, 0.35), (0.15, 0.65, 0.45, 0.85))


def corner_scene(env: float = 0.1, light: bool = True) -> Scene:
    """A checked floor meeting a grey back wall, one sphere light above, a uniform environment."""
    floor = Rectangle(
        name="floor", center=(0, 0, 0), u=(1, 0, 0), v=(0, 0, -1), material=Diffuse(checks=GRID), role="wall"
    )
    wall = Rectangle(
        name="wall", center=(0, 1, -1), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.6), role="wall"
    )
    lights = (SphereLight(name="lamp", center=(0.3, 1.2, 0.2), radius=0.15, radiance=100.0),) if light else ()
    return Scene(
        name="corner",
        shapes=(floor, wall),
        lights=lights,
        environment=UniformEnvironment(radiance=env) if env else None,
        camera=Camera(origin=(0, 2.2, 1.6), target=(0, 0, -0.2), fov_deg=55, width=64, height=64),
        render=RenderHints(spp=256, seed=3),
    )


@pytest.fixture(scope="module")
def corner():
    s = corner_scene()
    return s, bake(s), em.render_reference(s, spp=512, batches=16, notice=lambda m: None)


def cell_regions(scene: Scene, name: str):
    """(cell index -> mask) of one rectangle's check cells, two pixels in from every cell edge."""
    ids, cells = cell_map(scene)
    k = [o.name for o in scene.objects].index(name) + 1
    keep = interior(np.where(ids == k, cells + 1, 0), 2) & (ids == k)
    return {int(c): keep & (cells == c) for c in np.unique(cells[keep])}


@pytest.mark.parametrize(
    "settings, far, near_wall",
    [
        # default resolution: the row of cells that meets the wall is where environment
        # occlusion and the wall's light change fastest; 2×2 gather patches per check
        # leave it up to +5.5% (measured) there, and within 1.4% elsewhere
        (BakeSettings(), 0.02, 0.06),
        # 4×4 gather patches per check: within 2% everywhere (measured +1.2% at worst)
        (BakeSettings(gather_per_check=4), 0.02, 0.02),
    ],
    ids=["default", "gather4"],
)
def test_bake_matches_mitsuba_per_check_cell(corner, settings, far, near_wall, failure_dir):
    """Every visible check cell of the floor against the path tracer (+3 SE of the reference)."""
    scene, _, ref = corner
    lum, _ = radiance_image(bake(scene, settings), scene)
    cols = len(GRID[0])
    cells = {c: m for c, m in cell_regions(scene, "floor").items() if m.sum() >= 4}
    # Bonferroni over the cells (16 here: z_threshold(16) = 4.52 SE) would be looser than the 3 SE this test has
    # always used: kept
    k = min(z_threshold(len(cells)), 3.0)
    with images_on_failure(failure_dir, ref, lum, "bake"):
        for c, m in cells.items():
            rm, rse = mean_se(ref.batches[:, m].mean(axis=1))
            bm = float(lum[m].mean())
            bound = near_wall if c // cols == len(GRID) - 1 else far
            assert abs(bm - rm) <= bound * rm + k * rse, (c, bm, rm, rse)
        assert len(cells) >= 12  # most of the 16 cells are seen


def test_bake_parts_are_kept_apart(corner):
    """Direct, environment and indirect light are separate and add up to the outgoing radiance."""
    scene, b, _ = corner
    floor_front, floor_back = b.faces_of(1)
    assert floor_back.kind == "black" and not floor_back.radiance.any()
    f = floor_front
    assert (f.direct >= 0).all() and (f.environment >= 0).all() and (f.indirect >= 0).all()
    np.testing.assert_allclose(f.radiance, f.albedo / math.pi * (f.direct + f.environment + f.indirect))
    assert f.direct.max() > 10 * f.environment.max() > 0 and f.indirect.max() > 0
    # the environment alone: no direct part; no environment: no environment part
    dark = bake(corner_scene(light=False))
    assert not dark.faces_of(1)[0].direct.any() and dark.faces_of(1)[0].environment.max() > 0
    no_env = bake(corner_scene(env=0.0))
    assert not no_env.faces_of(1)[0].environment.any()
    # an unoccluded floor point far from the wall sees nearly the whole sky: E_env ≈ π L (cosine-weighted)
    p = np.argmin(np.linalg.norm(f.positions - np.array([0.0, 0.0, 0.9]), axis=1))
    assert f.environment[p] == pytest.approx(math.pi * 0.1, rel=0.2)


@pytest.mark.slow
def test_bake_of_the_room_per_region(small_room, small_room_ref, failure_dir):
    """The default room at 64²: every wall and both patches within 4% of the path tracer."""
    b = bake(small_room)
    ref = small_room_ref
    lum, ids = radiance_image(b, small_room)
    regions = {
        name: reg
        for name, reg in region_masks(small_room, ids, interior(ids, 2)).items()
        if (reg.role in ("wall", "standard_patch", "comparison_patch") or name in ("walls", "patches"))
        and reg.mask.sum() >= 4
    }
    # Bonferroni over these regions (12 here: z_threshold(12) = 4.46 SE) would be looser than the 3 SE this
    # test has always used: kept at 3
    k = min(z_threshold(len(regions)), 3.0)
    out = {}
    with images_on_failure(failure_dir, ref, lum, "bake"):
        for name, reg in regions.items():
            rm, rse = mean_se(ref.batches[:, reg.mask].mean(axis=1))
            out[name] = (float(lum[reg.mask].mean()) - rm) / rm
            assert abs(out[name]) <= 0.04 + k * rse / rm, (name, out[name], rse / rm)
        print({name: f"{100 * v:+.2f}%" for name, v in out.items()})
        assert {"standard", "comparison", "back", "floor", "walls"} <= set(out)


def test_cache_hit_reuse_and_invalidation(tmp_path):
    s = corner_scene()
    small = BakeSettings(light_samples=8, hemi_samples=16, subdiv=2)
    b1, hit1 = cached_bake(s, tmp_path, small)
    b2, hit2 = cached_bake(s, tmp_path, small)
    assert (hit1, hit2) == (False, True)
    for f1, f2 in zip(b1.faces, b2.faces, strict=True):
        assert f1.kind == f2.kind and f1.index == f2.index
        np.testing.assert_array_equal(f1.radiance, f2.radiance)
        assert f1.visibility.keys() == f2.visibility.keys()
    # a new viewpoint or image size reuses the bake; any change of what it reads misses
    moved = replace(s, camera=replace(s.camera, origin=(0.5, 2.0, 1.5), width=32, height=32))
    assert cached_bake(moved, tmp_path, small)[1]
    brighter = replace(s, lights=(replace(s.lights[0], radiance=101.0),))
    assert bake_key(brighter, small) != bake_key(s, small) and not cached_bake(brighter, tmp_path, small)[1]
    assert not cached_bake(s, tmp_path, BakeSettings(light_samples=9, hemi_samples=16, subdiv=2))[1]
    # a damaged cache file is rebuilt, not trusted
    for f in tmp_path.glob("*.npz"):
        f.write_bytes(b"broken")
    assert not cached_bake(s, tmp_path, small)[1]


def test_cache_round_trip_and_key_with_point_and_directional_lights(tmp_path):
    """The new lights have no faces, their 0/1 visibility is stored and read back, and they change the key."""
    from scene_ir import DirectionalLight, PointLight

    s = corner_scene(light=False)
    lit = replace(
        s,
        lights=(
            PointLight(name="bulb", position=(0.3, 1.2, 0.2), intensity=2.0),
            DirectionalLight(name="sun", direction=(0.2, -1, -0.3), irradiance=1.0),
        ),
    )
    small = BakeSettings(light_samples=8, hemi_samples=16, subdiv=2)
    assert len({bake_key(s, small), bake_key(lit, small)}) == 2
    b1, hit1 = cached_bake(lit, tmp_path, small)
    b2, hit2 = cached_bake(lit, tmp_path, small)
    assert (hit1, hit2) == (False, True)
    assert {f.index for f in b1.faces} == {1, 2}  # the floor and the wall; the lights have none
    for f1, f2 in zip(b1.faces, b2.faces, strict=True):
        assert set(f2.visibility) == (set() if f1.kind == "black" else {"bulb", "sun"})
        if f1.kind == "black":
            continue
        for name in ("bulb", "sun"):
            np.testing.assert_array_equal(f1.visibility[name], f2.visibility[name])
            assert set(np.unique(f1.visibility[name])) <= {0.0, 1.0}
        np.testing.assert_array_equal(f1.radiance, f2.radiance)
    assert b1.faces_of(1)[0].direct.max() > 0
