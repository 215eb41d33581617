"""#20 probe: the guided render (render --guided's guide and alpha) and the wrong guide against Mitsuba's path
at N x N, 16 batches each, region by region (z). Usage: PYTHONPATH=. python tools/probes/guided_unbiased.py N SPP [nosph]."""

import json
import sys
import time

import numpy as np

import exporters.mitsuba as em
from exporters.mitsuba.guided import train_guide, train_seeds
from exporters.mitsuba.options import GUIDE_ALPHA, GUIDE_TRAINING
from scene_ir import snyder2005
from scene_ir.stats import batch_seed, mean_se
from tests.test_guided import away_from_lamps, room_regions

N, SPP = int(sys.argv[1]), int(sys.argv[2])
nosph = len(sys.argv) > 3
scene = snyder2005(width=N, height=N, spp=SPP, spheres=not nosph)
em.choose_variant("auto", notice=lambda m: None)
import mitsuba as mi  # noqa: E402  (after the variant is chosen)

regions = room_regions(scene)


def batches(integrator, seed, props=None, table=None):
    d = em.to_mitsuba_dict(scene, spp=SPP, integrator=integrator)
    d["integrator"].update(props or {})
    sc = em.load(d)
    t0 = time.perf_counter()
    if table == "train":
        table = train_guide(sc, seeds=train_seeds(4), **GUIDE_TRAINING)
    if table is not None:
        sc.integrator().set_guide(table)
    tt = time.perf_counter() - t0
    seeds = [batch_seed(seed, b) for b in range(16)]
    assert not set(seeds) & set(train_seeds(8))
    t0 = time.perf_counter()
    b = np.stack([np.asarray(mi.render(sc, spp=SPP, seed=s))[..., 0] for s in seeds]).astype(np.float64)
    return b, tt, time.perf_counter() - t0, table


ref, _, tref, _ = batches("path", 101)
gb, tt, tr, table = batches("guidedpath", 202, {"alpha": GUIDE_ALPHA}, "train")
wb, _, twr, _ = batches("guidedpath", 303, {"alpha": GUIDE_ALPHA}, away_from_lamps(scene, table))
out = {"guided": (gb, tt, tr), "wrong_guide": (wb, 0.0, twr)}
for label, (b, tt, tr) in out.items():
    row = {
        "estimator": label,
        "size": N,
        "spp_per_batch": SPP,
        "batches": 16,
        "nosph": nosph,
        "train_s": round(tt, 1),
        "render_s": round(tr, 1),
        "path_render_s": round(tref, 1),
        "pixel_var_ratio_path_over_this": float(ref.var(axis=0, ddof=1).mean() / b.var(axis=0, ddof=1).mean()),
    }
    zs = {}
    for name, reg in regions.items():
        m, se = mean_se(b[:, reg.mask].mean(axis=1))
        rm, rse = mean_se(ref[:, reg.mask].mean(axis=1))
        zs[name] = [round(100 * (m / rm - 1), 3), round((m - rm) / np.hypot(se, rse), 2)]
    row["regions_pct_z"] = zs
    row["max_abs_z"] = max(abs(v[1]) for v in zs.values())
    print(json.dumps(row), flush=True)
