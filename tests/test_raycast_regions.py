"""Analytic id maps and per-region statistics."""

import math

import numpy as np
import pytest

from scene_ir import Camera, Diffuse, Rectangle, Scene, replace, snyder2005
from scene_ir.raycast import camera_rays, id_map, project
from scene_ir.stats import interior, legend, pixel_stats, region_stats
from tests.helpers import z_threshold


@pytest.mark.parametrize("size", [64, 127, 512])
def test_id_map_covers_every_pixel_of_the_room(size):
    """The room is closed to the camera's view: every pixel sees geometry, seams included."""
    s = snyder2005(width=size, height=size)
    ids, depth = id_map(s)
    assert (ids > 0).all() and np.isfinite(depth).all()
    names = {s.objects[k - 1].name for k in np.unique(ids)}
    assert {
        "floor",
        "roof",
        "back",
        "left",
        "right",
        "mid_left",
        "mid_right",
        "mid_top",
        "standard",
        "comparison",
    } <= names


def test_seam_rays_hit_a_wall():
    """Rays aimed exactly at the edge where the floor meets the left wall hit one of them."""
    s = snyder2005(width=8, height=8)
    o = np.array(s.camera.origin)
    for z in np.linspace(-0.5, -9.5, 37):
        corner = np.array([-2.5, -2.5, z])
        cam = replace(s.camera, target=tuple(corner), width=1, height=1)
        ids, _ = id_map(s, cam)
        assert s.objects[ids[0, 0] - 1].name in ("floor", "left", "mid_left"), z
    assert o.shape == (3,)


def test_projection_inverts_camera_rays():
    cam = Camera(origin=(1, 2, 3), target=(0, 0, -5), up=(0, 1, 0), fov_deg=50, fov_axis="y", width=40, height=30)
    o, d = camera_rays(cam)
    pts = o + 7.0 * d.reshape(-1, 3)
    px = project(cam, pts)
    jj, ii = np.meshgrid(np.arange(40) + 0.5, np.arange(30) + 0.5)
    np.testing.assert_allclose(px[:, 0], jj.ravel(), atol=1e-9)
    np.testing.assert_allclose(px[:, 1], ii.ravel(), atol=1e-9)
    assert cam.fov_x_deg == pytest.approx(math.degrees(2 * math.atan(math.tan(math.radians(25)) * 40 / 30)))


def test_region_stats_known_answer():
    """Synthetic batches: region k has true value a_k plus noise of known sigma."""
    rng = np.random.default_rng(1)
    cam = Camera(origin=(0, 0, 1), target=(0, 0, 0), fov_deg=90, width=20, height=10)
    grey = Diffuse(reflectance=0.5)
    scene = Scene(
        shapes=(
            Rectangle(name="a", role="wall", center=(-1, 0, 0), u=(1, 0, 0), v=(0, 1, 0), material=grey),
            Rectangle(name="b", role="standard_patch", center=(1, 0, 0), u=(1, 0, 0), v=(0, 1, 0), material=grey),
            Rectangle(name="hidden", role="wall", center=(0, 0, -5), u=(0.1, 0, 0), v=(0, 0.1, 0), material=grey),
        ),
        camera=cam,
    )
    ids = np.zeros((10, 20), dtype=np.int32)
    ids[:, :8] = 1
    ids[:, 8:] = 2
    B, sigma = 400, 0.3
    truth = np.where(ids == 1, 0.2, 0.7)
    batches = truth[None] + rng.normal(0, sigma, size=(B, 10, 20))
    st = region_stats(scene, ids, batches)
    se_a = sigma / math.sqrt(80) / math.sqrt(B)
    assert st["a"]["pixels"] == 80 and st["b"]["pixels"] == 120
    # two z-checks (a, patches): Bonferroni gives z_threshold(2) = 4.06, looser than the 4 this test has always
    # used: kept at 4
    k = min(z_threshold(2), 4.0)
    assert abs(st["a"]["mean"] - 0.2) < k * se_a
    assert st["a"]["se"] == pytest.approx(se_a, rel=0.15)
    assert st["hidden"]["pixels"] == 0 and st["hidden"]["mean"] is None
    assert st["walls"]["pixels"] == 80 and st["patches"]["pixels"] == 120
    assert st["patches"]["mean"] == pytest.approx(0.7, abs=k * sigma / math.sqrt(120 * B))
    mean, se = pixel_stats(batches)
    assert np.median(se) == pytest.approx(sigma / math.sqrt(B), rel=0.05)
    assert np.isnan(pixel_stats(batches[:1])[1]).all()
    assert region_stats(scene, ids, batches[0])["a"]["se"] is None
    assert legend(scene)["2"]["name"] == "b"
    with pytest.raises(ValueError, match="does not match"):
        region_stats(scene, ids[:5], batches)


def test_interior_drops_outline_pixels():
    ids = np.zeros((6, 6), dtype=np.int32)
    ids[2:4, 2:5] = 1
    m = interior(ids)
    assert not m[2:4, 2:5].any()  # a 2-pixel-high region has no interior at margin 1
    assert m[0, 0] and not m[1, 1] and m[5, 5]
