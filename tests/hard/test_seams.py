"""Seams: where two walls meet, no ray and no id-map pixel slips through the crack."""

import numpy as np

import exporters.mitsuba as em
from exporters import preview as pv
from scene_ir import Camera, Diffuse, Rectangle, Scene, UniformEnvironment, snyder2005
from scene_ir.raycast import id_map


def closed_box(size=48):
    """A closed box of one-sided inward walls, a bright environment outside, the camera inside."""
    m = Diffuse(reflectance=0.5)
    h = 1.0
    walls = [
        ("floor", (0, -h, 0), (h, 0, 0), (0, 0, -h)),
        ("roof", (0, h, 0), (h, 0, 0), (0, 0, h)),
        ("back", (0, 0, -h), (h, 0, 0), (0, h, 0)),
        ("front", (0, 0, h), (-h, 0, 0), (0, h, 0)),
        ("left", (-h, 0, 0), (0, 0, -h), (0, h, 0)),
        ("right", (h, 0, 0), (0, 0, h), (0, h, 0)),
    ]
    shapes = tuple(Rectangle(name=n, role="wall", center=c, u=u, v=v, material=m) for n, c, u, v in walls)
    cam = Camera(origin=(0.3, 0.2, 0.5), target=(-1, -1, -1), fov_deg=100, width=size, height=size)
    return Scene(shapes=shapes, environment=UniformEnvironment(radiance=100.0), camera=cam)


def test_closed_box_lets_no_light_in(record):
    """Guards against rays escaping through the edges of a closed box: inside, every pixel must be exactly 0."""
    s = closed_box()
    for n in s.shapes:  # every wall faces inward
        assert np.dot(n.normal, np.asarray(n.center)) < 0
    r = em.render_reference(s, spp=64, batches=4, rfilter="box")
    ids, _ = id_map(s)
    p = pv.render_preview(s)
    record(
        mitsuba_max=float(r.luminance.max()), preview_max=float(p.luminance.max()), id_zero_pixels=int((ids == 0).sum())
    )
    assert (ids > 0).all()
    assert r.luminance.max() == 0.0
    assert p.luminance.max() < 1e-3 * 100.0 * 0.5  # preview: at most the 8-bit floor, no leaked light


def test_room_seams_no_background_pixels():
    for size in (101, 256):
        ids, _ = id_map(snyder2005(width=size, height=size))
        assert (ids > 0).all()
