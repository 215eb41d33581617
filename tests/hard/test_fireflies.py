"""Fireflies: the dark plastic spheres reflect the small bright lights."""

import math

import numpy as np

import exporters.mitsuba as em
from scene_ir import snyder2005


def test_standard_error_falls_as_inverse_sqrt_spp(record):
    """Guards against heavy-tailed estimates: the patch SE must fall as spp^-1/2 (slope -0.5 in log-log)."""
    s = snyder2005(width=32, height=32)
    spps, ses = [16, 64, 256], {"standard": [], "comparison": [], "spheres": []}
    for spp in spps:
        r = em.render_reference(s, spp=spp, batches=16, seed=spp)
        for k in ses:
            ses[k].append(r.regions[k]["se"])
    for k, v in ses.items():
        slope = float(np.polyfit(np.log(spps), np.log(v), 1)[0])
        record(region=k, spp=spps, se=v, slope=slope)
        assert -0.75 < slope < -0.3, (k, v, slope)


def test_patch_estimates_not_dominated_by_rare_samples(record):
    """One sample per pixel, many independent renders: the largest single samples carry a small share of the mean."""
    s = snyder2005(width=32, height=32)
    r = em.render_reference(s, spp=256, batches=256, rfilter="box")  # 256 renders of 1 spp: one sample per pixel
    for name in ("standard", "comparison"):
        k = s.objects.index(s.get(name)) + 1
        samples = r.batches[:, r.ids == k].ravel().astype(np.float64)
        mean = samples.mean()
        top = np.sort(samples)[::-1]
        n = max(1, len(top) // 1000)
        share = top[:n].sum() / samples.sum()
        record(
            region=name,
            samples=int(len(samples)),
            mean=float(mean),
            max_over_mean=float(top[0] / mean),
            top_0p1pct_share=float(share),
        )
        assert share < 0.02, (name, share, top[0] / mean)
        assert top[0] / mean < 20
    assert math.isfinite(r.luminance.sum())
