"""The bake's resolution follows a surface's size (scene_ir.bake.resolution), not only its check grid.

A uniform wall used to be one check cell: a 4×4 mesh and 2×2 gather patches however large it was, and the
preview of the Snyder room's geometry with uniform walls read its walls +57% against the path tracer.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters.preview import render_preview
from scene_ir import Camera, Diffuse, Rectangle, RenderHints, Scene, SphereLight, UniformEnvironment
from scene_ir.bake import BakeSettings, bake, tessellate
from scene_ir.bake import resolution as res
from scene_ir.raycast import has_surface
from scene_ir.snyder2005 import snyder2005
from scene_ir.stats import interior, mean_se, region_masks
from tests.helpers import images_on_failure, z_threshold

#: Checks of the partition (2 × 3): a refined checked wall keeps each check's albedo.
PARTITION = ((0.3, 0.6, 0.45), (0.55, 0.35, 0.5))


def box_room() -> Scene:
    """A closed 4 × 2.5 × 6 box of uniform walls, a checked partition half across it, one sphere light
    behind the partition and a dim environment (which nothing reaches: the box is closed)."""

    def wall(name: str, c: tuple, u: tuple, v: tuple, rho: float) -> Rectangle:
        return Rectangle(name=name, role="wall", center=c, u=u, v=v, material=Diffuse(reflectance=rho))

    walls = [
        wall("floor", (0, 0, -3), (2, 0, 0), (0, 0, -3), 0.4),
        wall("roof", (0, 2.5, -3), (2, 0, 0), (0, 0, 3), 0.8),
        wall("back", (0, 1.25, -6), (2, 0, 0), (0, 1.25, 0), 0.5),
        wall("front", (0, 1.25, 0), (-2, 0, 0), (0, 1.25, 0), 0.5),
        wall("left", (-2, 1.25, -3), (0, 0, -3), (0, 1.25, 0), 0.3),
        wall("right", (2, 1.25, -3), (0, 0, 3), (0, 1.25, 0), 0.6),
    ]
    partition = Rectangle(
        name="partition",
        role="wall",
        center=(-0.75, 1.25, -3),
        u=(1.25, 0, 0),
        v=(0, 1.25, 0),
        material=Diffuse(checks=PARTITION, two_sided=True),
    )
    return Scene(
        name="box_room",
        shapes=(*walls, partition),
        lights=(SphereLight(name="lamp", center=(-1.0, 1.8, -4.5), radius=0.25, radiance=20.0),),
        environment=UniformEnvironment(radiance=0.05),
        camera=Camera(origin=(1.2, 1.5, -0.3), target=(-0.4, 0.9, -6.0), fov_deg=80, width=40, height=40),
        render=RenderHints(spp=256, seed=1),
    )


def test_the_bake_grid_follows_the_rule():
    """Every rectangle's bake cells are at most L on an edge, the fewest that are, and refine its check grid;
    each vertex keeps its own check's albedo."""
    for scene in (box_room(), snyder2005(width=16, height=16)):
        length = res.bake_length(scene)
        corners = np.concatenate([o.corners for o in scene.objects if has_surface(o)])
        assert length == pytest.approx(res.CELL_FRACTION * np.linalg.norm(np.ptp(corners, axis=0)))
        for f in tessellate(scene, BakeSettings()):
            if not isinstance(f.obj, Rectangle):
                continue
            (rows_b, cols_b), (rows, cols) = f.grid, f.obj.material.cells
            assert rows_b % rows == 0 and cols_b % cols == 0
            edge_u, edge_v = 2 * np.linalg.norm(f.obj.u) / cols_b, 2 * np.linalg.norm(f.obj.v) / rows_b
            assert max(edge_u, edge_v) <= length * (1 + 1e-9)
            # the fewest: one cut fewer per check would exceed L (or there is one bake cell per check)
            assert cols_b == cols or 2 * np.linalg.norm(f.obj.u) / (cols_b - cols) > length
            assert rows_b == rows or 2 * np.linalg.norm(f.obj.v) / (rows_b - rows) > length
            assert len(f.positions) == rows_b * cols_b * (BakeSettings().subdiv + 1) ** 2
            grid = np.asarray(f.obj.material.values, dtype=float)
            expected = grid.reshape(-1)[f.obj.check_cells(f.probes)] if f.kind != "black" else None
            if expected is not None:
                np.testing.assert_array_equal(f.albedo, expected)
    room = snyder2005(width=16, height=16)  # checks 0.5, patches 0.75 < L ≈ 0.79: the check grid itself
    assert res.bake_length(room) >= 0.75
    assert all(f.grid == f.obj.material.cells for f in tessellate(room, BakeSettings()) if f.grid is not None)


def test_a_large_uniform_wall_is_refined():
    scene = box_room()
    length = res.bake_length(scene)
    floor = scene.objects[0]
    assert res.rect_grid(floor, length) == (math.ceil(6 / length), math.ceil(4 / length))
    assert res.rect_grid(floor, math.inf) == (1, 1)


@pytest.fixture(scope="module")
def box_reference():
    scene = box_room()
    return scene, em.render_reference(scene, spp=256, batches=8, notice=lambda m: None)


#: |bias| bound of a wall (or the partition, or all walls) in the box room's preview against its 256-spp
#: reference, besides k SE: measured at most 4.0% (the partition, reference SE 1.5%; the walls as one region
#: −0.2%); the check-grid bake of before read +49% to +2300% (the walls +98%). Bound = measured + 1 point.
WALL_BOUND = 0.05


def test_uniform_walled_box_previews_within_bound(box_reference, failure_dir):
    """Each wall of the box room, and the walls as one region, against the path tracer (+k SE)."""
    scene, ref = box_reference
    test = render_preview(scene)
    ids = test.ids
    regions = {
        name: reg
        for name, reg in region_masks(scene, ids, interior(ids, 2)).items()
        if (reg.role == "wall" or name == "walls") and reg.mask.sum() >= 16
    }
    k = z_threshold(len(regions))
    out = {}
    with images_on_failure(failure_dir, ref, test.luminance, "preview"):
        for name, reg in regions.items():
            rm, rse = mean_se(ref.batches[:, reg.mask].mean(axis=1))
            out[name] = (float(test.luminance[reg.mask].mean()) - rm) / rm
            assert abs(out[name]) <= WALL_BOUND + k * rse / rm, (name, out[name], rse / rm)
    print({name: f"{100 * v:+.2f}%" for name, v in out.items()})
    assert {"floor", "roof", "back", "left", "right", "partition", "walls"} <= set(out)


def test_bake_grid_survives_the_cache(tmp_path):
    """A cached bake keeps each rectangle's bake grid, so its lookups agree with the fresh bake's."""
    from scene_ir.bake import cached_bake, radiance_image

    scene = box_room()
    small = BakeSettings(hemi_samples=16, light_samples=8)
    fresh, hit = cached_bake(scene, tmp_path, small)
    again, hit2 = cached_bake(scene, tmp_path, small)
    assert not hit and hit2
    assert [f.grid for f in again.faces] == [f.grid for f in fresh.faces]
    np.testing.assert_array_equal(radiance_image(again, scene)[0], radiance_image(fresh, scene)[0])
    assert bake(scene, small).faces[0].grid == fresh.faces[0].grid
