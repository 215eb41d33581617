"""The room three.js wrote, imported, renders like the builder's room: every region within 4 standard errors
(the suite's Bonferroni bound, capped at 4) plus what the file's 8-bit sRGB check codes change (measured per
pixel from the reference's luminance).

64² at 256 spp in 16 batches per render: the smallest size at which every wall, both patches and most spheres
have pixels, and enough samples for region errors of a few tenths of a percent (about 20 s for both renders).
"""

from __future__ import annotations

import numpy as np
import pytest

from exporters import gltf
from exporters.mitsuba import render_reference
from scene_ir import Plastic, replace, snyder2005
from scene_ir.raycast import cell_map
from scene_ir.recognize import ImportOptions
from tests.helpers import assert_regions_agree

pytestmark = [pytest.mark.browser, pytest.mark.slow]  # three.js in Chromium, then two 64² renders at 256 spp


def _quantisation_shift(ref_scene, imported, ref) -> dict[str, float]:
    """Per region: the first-order change of its mean luminance when its checks take the imported values."""
    ids, cells = cell_map(ref_scene)
    ratio = np.ones(ids.shape)
    for k, obj in enumerate(ref_scene.objects, start=1):
        if obj.type != "rectangle":
            continue
        a, b = obj.material.grid.reshape(-1), imported.get(obj.name).material.grid.reshape(-1)
        if a.size != b.size:  # oriented differently in the file: compare by cell centre instead
            continue
        mask = ids == k
        ratio[mask] = (b / a)[cells[mask]]
    out = {}
    for k, obj in enumerate(ref_scene.objects, start=1):
        mask = ids == k
        if mask.any():
            out[obj.name] = float((ref.luminance[mask] * (ratio[mask] - 1)).mean())
    return out


def _same_orientation(imported, room):
    """The imported room with each grid re-indexed like the builder's (cell centres matched in world space)."""
    shapes = []
    for r in room.shapes:
        m = imported.get(r.name)
        if r.type == "rectangle" and not r.material.is_uniform:
            rows, cols = r.material.grid.shape
            grid = np.empty((rows, cols))
            for i in range(rows):
                for j in range(cols):
                    p = np.subtract(r.cell_center(i, j, rows, cols), m.center)
                    s = p @ np.array(m.u) / (np.array(m.u) @ m.u)
                    t = p @ np.array(m.v) / (np.array(m.v) @ m.v)
                    mr, mc = m.material.grid.shape
                    grid[i, j] = m.material.grid[min(int((t + 1) / 2 * mr), mr - 1), min(int((s + 1) / 2 * mc), mc - 1)]
            m = replace(r, material=replace(r.material, checks=tuple(map(tuple, grid))))
        shapes.append(m)
    return replace(imported, shapes=tuple(shapes))


def test_imported_threejs_room_renders_like_the_builders(threejs_out, failure_dir):
    room = snyder2005(width=64, height=64)
    imported = gltf.read(threejs_out[0]["default"], ImportOptions(environment=0.05, width=64, height=64))
    # MeshStandardMaterial has no ior: the file says 1.5 (glTF's default); the builder's spheres are 1.49/1.000277
    ior15 = replace(
        room,
        shapes=tuple(
            replace(s, material=Plastic(int_ior=1.5, ext_ior=1.0)) if s.type == "sphere" else s for s in room.shapes
        ),
    )
    a = render_reference(ior15, spp=256, batches=16, seed=11, notice=lambda m: None)
    b = render_reference(imported, spp=256, batches=16, seed=12, notice=lambda m: None)
    shift = _quantisation_shift(ior15, _same_orientation(imported, room), a)
    # Bonferroni over the regions checked (21 here: z_threshold(21) = 4.58) would be looser than the 4.0 this
    # test has always used: kept at 4.0 (a false-alarm rate of up to 21 × 6.3e-5 = 1.3e-3 instead of 1e-4).
    zs = assert_regions_agree(a, b, out_dir=failure_dir, at_most=4.0, slack=shift, min_checked=15, label="imported")
    print({k: f"{v:+.2f}" for k, v in zs.items()})
