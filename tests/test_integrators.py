"""Our own Dr.Jit integrator (#13 spike): the same converged image as Mitsuba's path tracer."""

from __future__ import annotations

import numpy as np
import pytest

import exporters.mitsuba as em
from scene_ir.raycast import id_map
from scene_ir.stats import interior, mean_se, region_masks
from tests.helpers import images_on_failure, z_threshold

pytestmark = pytest.mark.slow  # about 2 s each, and the 512-spp reference they share another 2.5 s


@pytest.mark.parametrize("props", [{"split": 4}, {"split": 1, "all_lights": True}])
def test_splitpath_agrees_with_mitsuba_path(small_room, small_room_ref, props, failure_dir):
    """64² room, 8 batches of 32 paths per pixel (4 continuations per first hit, or every lamp sampled at
    every vertex): every wall, patch and the sphere group within 4 standard errors of Mitsuba's own path
    tracer (512 spp, 16 batches); 4 is below the suite's Bonferroni bound for these regions, so it stays."""
    em.choose_variant("auto", notice=lambda m: None)
    import mitsuba as mi

    from scene_ir_app.integrators import register

    register()
    spp = 32 // props["split"]
    d = em.to_mitsuba_dict(small_room, spp=spp, integrator="splitpath")
    d["integrator"].update(props)
    sc = em.load(d)
    b = np.stack([np.asarray(mi.render(sc, spp=spp, seed=5000 + s))[..., 0] for s in range(8)])
    ids, _ = id_map(small_room)
    regions = {
        name: reg
        for name, reg in region_masks(small_room, ids, interior(ids, 2)).items()
        if reg.mask.sum() >= 4 and (reg.role in ("wall", "standard_patch", "comparison_patch") or name == "spheres")
    }
    # Bonferroni over the regions checked (11 here: z_threshold(11) = 4.44) would be looser than the 4 this
    # test has always used: kept at 4.
    bound = min(z_threshold(len(regions)), 4.0)
    splitpath = b.mean(axis=0)
    with images_on_failure(failure_dir, small_room_ref, splitpath, "splitpath"):
        for name, reg in regions.items():
            m, se = mean_se(b[:, reg.mask].mean(axis=1))
            rm, rse = mean_se(small_room_ref.batches[:, reg.mask].mean(axis=1))
            z = (m - rm) / np.hypot(se, rse)
            assert abs(z) < bound, (name, m, se, rm, rse)
        assert {"standard", "comparison", "back", "spheres"} <= set(regions)
