"""The disk shape in the reference: a Lambertian disk under a point light on its axis, against I·cosθ/d².

Mitsuba's ``disk`` gets the IR disk's own local frame (``Disk.to_world``). A disk of radius R = 0.5 and
albedo ρ = 0.5 lies in the plane through the origin with normal n (tilted, so the frame's axes are not
the world's); a point light of intensity I sits on the axis at distance h = 2. A point p of the disk
receives E = I·cosθ/d² = I·h/d³ (d = |light − p|), so it shows ρ·E/π. The render uses a box filter, so
the answer is averaged over each pixel's area (8×8 sub-pixel rays), and the interior pixels' mean is
z-tested at the suite's level (one check). A mutant disk with its normal flipped (the back face, black
for a one-sided diffuse) must fail it.
"""

from __future__ import annotations

import math

import numpy as np

import exporters.mitsuba as em
from scene_ir import Camera, Diffuse, PointLight, Scene, replace
from scene_ir.ir import Disk
from scene_ir.raycast import camera_rays, id_map
from scene_ir.stats import mean_se
from tests.helpers import z_threshold

SIZE = 32
F32_FLOOR = 4 * 2.0**-24
N = np.array([0.3, 1.0, 0.2]) / np.linalg.norm([0.3, 1.0, 0.2])
H = 2.0
INTENSITY = 3.0
RHO = 0.5


def disk_scene(normal=tuple(N)) -> Scene:
    disk = Disk(
        name="patch",
        role="standard_patch",
        center=(0, 0, 0),
        normal=normal,
        radius=0.5,
        material=Diffuse(reflectance=RHO),
    )
    lamp = PointLight(name="bulb", position=tuple(H * N), intensity=INTENSITY)
    cam = Camera(
        origin=tuple(2.2 * N + np.array([0.6, 0.0, 0.9])), target=(0, 0, 0), fov_deg=30, width=SIZE, height=SIZE
    )
    return Scene(name="disk", shapes=(disk,), lights=(lamp,), camera=cam)


def box_expected(s: Scene, sub: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(ρE/π averaged over each pixel's area, fraction of each pixel's sub-rays on the disk)."""
    cam = s.camera
    big = replace(cam, width=cam.width * sub, height=cam.height * sub)
    ids, t = id_map(s, big)
    o, d = camera_rays(big)
    p = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
    w = np.asarray(s.lights[0].position) - p
    dist = np.linalg.norm(w, axis=-1)
    e = INTENSITY * np.maximum(w @ N, 0.0) / dist**3
    lum = np.where(ids == 1, RHO * e / math.pi, 0.0)
    frac = (ids == 1).astype(float)
    shape = (cam.height, sub, cam.width, sub)
    return lum.reshape(shape).mean(axis=(1, 3)), frac.reshape(shape).mean(axis=(1, 3))


def z_of(s: Scene) -> tuple[float, float, float]:
    exact, frac = box_expected(disk_scene())
    keep = frac == 1.0
    ref = em.render_reference(s, spp=64, batches=8, rfilter="box", notice=lambda m: None)
    m, se = mean_se(ref.batches[:, keep].astype(np.float64).mean(axis=1))
    truth = float(exact[keep].mean())
    return (m - truth) / math.hypot(se, F32_FLOOR * truth), m, truth


def test_disk_under_point_light_on_its_axis_is_exact_in_the_reference(record):
    s = disk_scene()
    assert em.to_mitsuba_dict(s)["patch"]["type"] == "disk"
    z, m, truth = z_of(s)
    record(mitsuba=m, exact=truth, z=z)
    assert abs(z) < z_threshold(1), (m, truth, z)


def test_disk_reference_check_can_fail():
    """The same check on the disk turned over (its black back faces the light and the camera) fails."""
    z, m, truth = z_of(disk_scene(normal=tuple(-N)))
    assert m < 0.01 * truth and abs(z) > z_threshold(1)
