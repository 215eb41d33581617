"""Near-coplanar surfaces: a patch a small gap in front of a wall."""

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, UniformEnvironment
from scene_ir.raycast import clip_range, id_map
from scene_ir.stats import interior
from tests.helpers import z_threshold

GAPS = [1e-2, 1e-3, 1e-4, 1e-5]


def gap_scene(gap, size=24, z_wall=-5.0):
    wall = Rectangle(
        name="wall", role="wall", center=(0, 0, z_wall), u=(1.5, 0, 0), v=(0, 1.5, 0), material=Diffuse(reflectance=0.5)
    )
    patch = Rectangle(
        name="patch",
        role="comparison_patch",
        center=(0.2, 0.1, z_wall + gap),
        u=(0.5, 0, 0),
        v=(0, 0.5, 0),
        material=Diffuse(reflectance=1.0),
    )
    cam = Camera(origin=(0.3, 0.2, 2.5), target=(0, 0, z_wall), fov_deg=14, width=size, height=size)
    return Scene(shapes=(wall, patch), environment=UniformEnvironment(radiance=1.0), camera=cam)


@pytest.mark.parametrize("gap", GAPS)
def test_path_traced_patch_stays_right(gap, record):
    """Guards against light leaking through (or a patch vanishing into) a wall 0.01 … 1e-5 behind it.

    The patch faces an open uniform environment: its radiance is exactly rho·L = 1.
    The wall right next to the patch loses at most the patch's solid angle: it must stay <= rho·L.
    """
    s = gap_scene(gap)
    r = em.render_reference(s, spp=64, batches=8, rfilter="box")
    inner = interior(r.ids, 1)
    per = r.batches[:, (r.ids == 2) & inner].mean(axis=1)  # interior pixels: edges mix patch and wall
    mean, se = float(per.mean()), float(per.std(ddof=1) / np.sqrt(len(per)))
    z = (mean - 1.0) / max(se, 1e-9)
    wall_px = r.luminance[(r.ids == 1) & inner]
    record(gap=gap, patch_mean=mean, patch_se=se, z=z, wall_mean=float(wall_px.mean()))
    assert abs(z) < z_threshold(1) and abs(mean - 1) < 0.01
    assert wall_px.mean() < 0.5 + 0.01  # contact shadow kept: never brighter than the unshadowed wall


@pytest.mark.parametrize("gap", GAPS)
def test_preview_keeps_showing_the_patch(gap, record):
    """Guards against z-fighting: near/far from the scene's extent keep a 1e-5 gap resolved in the depth buffer."""
    s = gap_scene(gap)
    ids, _ = id_map(s)
    p = pv.render_preview(s)
    inner = interior(ids, 1)
    agree = float(np.mean(p.ids[inner] == ids[inner]))
    near, far = clip_range(s)
    depth = np.linalg.norm(np.subtract(s.camera.origin, (0, 0, -5)))
    resolution = depth**2 / (near * 2**24)  # eye-space depth step of a 24-bit buffer at the patch
    record(
        gap=gap, id_agreement=agree, near=near, far=far, depth_step=resolution, patch_mean=p.regions["patch"]["mean"]
    )
    assert agree == 1.0
    assert resolution < gap / 4
    assert float(p.luminance[(ids == 2) & inner].mean()) == pytest.approx(1.0, abs=0.01)


def test_gaps_are_detected_and_warned_about(record):
    """The renderers warn before rendering when the smallest gap is below what they can resolve."""
    from exporters.mitsuba import ray_offset as mitsuba_ray_offset
    from scene_ir.frame import smallest_gap
    from scene_ir.snyder2005 import snyder2005

    gap, a, b = smallest_gap(snyder2005())
    assert gap == pytest.approx(0.01, abs=1e-12) and {a, b} == {"mid_right", "comparison"}
    s = gap_scene(1e-5)
    assert smallest_gap(s)[0] == pytest.approx(1e-5, rel=1e-6)
    notes = []
    em.render_reference(s, spp=4, batches=2, notice=notes.append)
    assert any("ray offset" in n for n in notes) and mitsuba_ray_offset(s) > 1e-5
    quiet = []
    em.render_reference(gap_scene(1e-2), spp=4, batches=2, notice=quiet.append)
    assert not any("ray offset" in n for n in quiet)
    # a depth buffer that cannot resolve the gap: a camera far away with a tight near plane is not
    # possible through clip_range, so scale the gap below the far-plane step instead
    far_cam = gap_scene(1e-7)
    pnotes = []
    p = pv.render_preview(far_cam, notice=pnotes.append)
    record(depth_step_far=p.meta["depth_step_far"], warned=bool(pnotes))
    assert any("z-fight" in n for n in pnotes)
