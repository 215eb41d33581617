"""Guided path tracing (#20): the guide's densities are exact, and any guide leaves the estimate unbiased."""

from __future__ import annotations

import math

import numpy as np
import pytest

import exporters.mitsuba as em
from exporters.mitsuba.guide import GuideTable
from scene_ir.raycast import id_map
from scene_ir.stats import batch_seed, interior, mean_se, region_masks
from tests.hard.test_lights import expected, plane_and_light
from tests.hard.test_seams import closed_box
from tests.helpers import images_on_failure, white_furnace, z_threshold

#: Base seed of the guided renders' batches here (batch b: scene_ir.stats.batch_seed(RENDER_SEED, b)).
RENDER_SEED = 31


def random_table(seed: int = 3, res=(2, 1, 3), nz: int = 4, nphi: int = 6) -> GuideTable:
    """A guide with random, very uneven probabilities (some bins empty)."""
    rng = np.random.default_rng(seed)
    t = GuideTable.uniform((-1, -1, -1), (1, 2, 3), res, nz, nphi)
    p = rng.gamma(0.3, size=t.prob.shape) * (rng.random(t.prob.shape) > 0.2)
    p[:, 0] += 1e-3
    return GuideTable(t.bmin, t.bmax, t.res, nz, nphi, p / p.sum(axis=1, keepdims=True))


def test_table_density_integrates_to_one_and_round_trips(tmp_path):
    """Every cell's density integrates to 1 over the sphere (uniform-sphere Monte Carlo, 4 SE), bins' centres
    map back to their bins, and save/load keeps every probability."""
    t = random_table()
    rng = np.random.default_rng(0)
    d = rng.normal(size=(200_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    bound = z_threshold(t.cells)
    for c in range(t.cells):
        est = t.pdf(np.full(len(d), c), d) * 4 * math.pi  # E[pdf / (1/4π)] = ∫ pdf = 1
        m, se = est.mean(), est.std(ddof=1) / math.sqrt(len(est))
        assert abs(m - 1.0) < bound * se, (c, m, se)
    assert np.array_equal(t.bin_of(t.bin_centers()), np.arange(t.bins))
    t.save(tmp_path / "g.npz")
    back = GuideTable.load(tmp_path / "g.npz")
    assert np.array_equal(back.prob, t.prob) and back.res == t.res and (back.nz, back.nphi) == (t.nz, t.nphi)
    with pytest.raises(ValueError, match="sum to 1"):
        GuideTable(t.bmin, t.bmax, t.res, t.nz, t.nphi, t.prob * 2)


def test_from_records_floor_and_empty_cells():
    """Records summed per (cell, bin), normalised, mixed with ``floor`` of uniform; cells without records uniform."""
    t = GuideTable.from_records(
        (0, 0, 0),
        (1, 1, 1),
        (1, 1, 1),
        2,
        2,
        np.array([0, 0, 0]),
        np.array([1, 1, 3]),
        np.array([1.0, 2.0, 1.0]),
        floor=0.2,
    )
    assert t.prob[0] == pytest.approx([0.05, 0.8 * 0.75 + 0.05, 0.05, 0.8 * 0.25 + 0.05])
    assert np.allclose(t.prob[1:], 0.25) and t.meta["cells_with_records"] == 1


def test_drjit_guide_samples_its_own_density():
    """Dr.Jit sampling draws each bin with its probability (z-test per bin of one uneven cell), the directions
    are unit vectors inside the chosen bin, and the Dr.Jit density equals the table's."""
    em.choose_variant("auto", notice=lambda m: None)
    import drjit as dr
    import mitsuba as mi

    from exporters.mitsuba.guided import DrGuide

    t = random_table()
    g = DrGuide(t)
    n, cell = 400_000, 7
    rng = np.random.default_rng(1)
    u1, u2 = rng.random(n, dtype=np.float32), rng.random((2, n), dtype=np.float32)
    c = mi.UInt32(np.full(n, cell, np.uint32))
    d = g.sample(c, mi.Float(u1), mi.Point2f(u2[0], u2[1]))
    dn = np.stack([np.asarray(d.x), np.asarray(d.y), np.asarray(d.z)], axis=-1).astype(np.float64)
    assert np.allclose(np.linalg.norm(dn, axis=1), 1.0, atol=1e-5)
    counts = np.bincount(t.bin_of(dn), minlength=t.bins)
    p = t.prob[cell]
    se = np.sqrt(n * p * (1 - p)) + 1e-9
    assert np.all(np.abs(counts - n * p) < z_threshold(t.bins) * se + 1), (counts, n * p)
    pdf = np.asarray(g.pdf(c, d))
    assert np.allclose(pdf, t.pdf(np.full(n, cell), dn), rtol=1e-5)
    dr.eval()


# --------------------------------------------------------------------------- renders


def _load(scene, spp, alpha, rfilter=None, **props):
    """The Mitsuba scene of ``scene`` with the ``guidedpath`` integrator (guide set afterwards)."""
    em.choose_variant("auto", notice=lambda m: None)
    extra = {"rfilter": rfilter} if rfilter else {}
    d = em.to_mitsuba_dict(scene, spp=spp, integrator="guidedpath", **extra)
    d["integrator"].update({"alpha": alpha, **props})
    return em.load(d)


def guided_batches(sc, table, spp, count, seed=RENDER_SEED):
    """``count`` batches of ``spp`` with ``table`` as the guide: (images (count, H, W) float64, seeds)."""
    import mitsuba as mi

    if table is not None:
        sc.integrator().set_guide(table)
    seeds = [batch_seed(seed, b) for b in range(count)]
    imgs = np.stack([np.asarray(mi.render(sc, spp=spp, seed=s))[..., 0] for s in seeds]).astype(np.float64)
    return imgs, seeds


def trained(sc, **kw):
    from exporters.mitsuba.guided import train_guide

    return train_guide(sc, **{"passes": 2, "paths": 2**15, "voxels": 8, **kw})


@pytest.fixture(scope="module")
def room_guide(small_room):
    """A guide trained on the 64² room: 2 passes of 2^15 paths (training seeds of its own)."""
    return trained(_load(small_room, 4, 0.5))


def room_regions(scene):
    ids, _ = id_map(scene)
    return {
        name: reg
        for name, reg in region_masks(scene, ids, interior(ids, 2)).items()
        if reg.mask.sum() >= 4 and (reg.role in ("wall", "standard_patch", "comparison_patch") or name == "spheres")
    }


def assert_agrees_with_path(scene, ref, b, failure_dir, label):
    """Every wall, both patches and the sphere group within min(z_threshold(regions), 4) SE of ``ref``."""
    regions = room_regions(scene)
    bound = min(z_threshold(len(regions)), 4.0)
    with images_on_failure(failure_dir, ref, b.mean(axis=0), label):
        for name, reg in regions.items():
            m, se = mean_se(b[:, reg.mask].mean(axis=1))
            rm, rse = mean_se(ref.batches[:, reg.mask].mean(axis=1))
            z = (m - rm) / np.hypot(se, rse)
            assert abs(z) < bound, (name, m, se, rm, rse, z)
        assert {"standard", "comparison", "back", "spheres"} <= set(regions)


@pytest.mark.slow
@pytest.mark.parametrize("props", [{}, {"guide_depth": 1}], ids=["every-vertex", "first-vertex"])
def test_guided_agrees_with_mitsuba_path(small_room, small_room_ref, room_guide, props, failure_dir):
    """64² room, 16 batches of 32 spp with the trained guide (α 0.5): every region within 4 SE of Mitsuba's
    ``path`` (512 spp, 16 batches); training seeds are none of the batches' seeds."""
    from exporters.mitsuba.guided import train_seeds

    sc = _load(small_room, 32, 0.5, **props)
    b, seeds = guided_batches(sc, room_guide, 32, 16)
    assert not set(seeds) & set(train_seeds(8)) and room_guide.meta["seeds"] == train_seeds(2)
    assert not set(small_room_ref.meta["seeds"]) & set(train_seeds(8))
    assert_agrees_with_path(small_room, small_room_ref, b, failure_dir, "guidedpath")


def away_from_lamps(scene, table):
    """The wrong guide: every cell's mass within 25° of the direction pointing away from its nearest lamp."""
    p, _ = table.cell_centers()
    lamps = np.array([lt.center for lt in scene.lights])
    near = lamps[np.argmin(np.linalg.norm(p[:, None] - lamps[None], axis=-1), axis=1)]
    away = p - near
    away /= np.linalg.norm(away, axis=1, keepdims=True)
    return table.pointing(away, cosine=math.cos(math.radians(25)))


@pytest.mark.slow
def test_wrong_guide_stays_unbiased_only_slower(small_room, small_room_ref, room_guide, failure_dir):
    """All of every cell's guide mass pointing away from the lamps: still within 4 SE of ``path`` in every
    region, with more per-pixel variance than the trained guide at the same spp (measured 6.8× here: 6.1e-4 against 9.0e-5)."""
    sc = _load(small_room, 32, 0.5)
    wrong = away_from_lamps(small_room, room_guide)
    b, _ = guided_batches(sc, wrong, 32, 16)
    assert_agrees_with_path(small_room, small_room_ref, b, failure_dir, "wrong_guide")
    good, _ = guided_batches(sc, room_guide, 32, 16, seed=RENDER_SEED + 1)
    assert b.var(axis=0, ddof=1).mean() > good.var(axis=0, ddof=1).mean()


@pytest.mark.slow
def test_batches_stay_independent(small_room, room_guide):
    """A guide trained on its own seeds, used by 16 batches of other seeds: the batches' deviations from their
    mean (box filter: pixels independent), in per-pixel SE units, correlate across pixels as independent
    batches do, −1/(B−1) on average (within 0.02, about 4 SE for 64² pixels and 120 pairs)."""
    sc = _load(small_room, 8, 0.5, rfilter="box")
    b, _ = guided_batches(sc, room_guide, 8, 16)
    sd = b.std(axis=0, ddof=1)
    keep = sd > 0
    z = (b - b.mean(axis=0))[:, keep] / sd[keep]
    r = np.corrcoef(z)
    pairs = r[np.triu_indices(len(b), 1)]
    assert abs(pairs.mean() + 1 / (len(b) - 1)) < 0.02, pairs.mean()


@pytest.mark.slow
def test_furnace_interreflection_and_closed_box(failure_dir):
    """The hard cases, guided (α 0.5, trained guides): the white furnace shows L = 0.7 (z_threshold(1)); a sphere
    light over a white plane gives the analytic irradiance (0.5%, as tests/hard); a closed box lets no light in."""
    furnace = white_furnace(0.7)
    sc = _load(furnace, 64, 0.5, rfilter="box")
    b, _ = guided_batches(sc, trained(sc, voxels=4), 64, 8)
    ids, _ = id_map(furnace)
    m, se = mean_se(b[:, ids > 0].mean(axis=1))
    assert abs(m - 0.7) < z_threshold(1) * se + 1e-6, (m, se)

    lamp = plane_and_light(0.5, 0.55, 2.0)
    sc = _load(lamp, 64, 0.5, rfilter="box")
    b, _ = guided_batches(sc, trained(sc, voxels=4), 64, 8)
    exp, c = expected(lamp), slice(4, 20)
    with images_on_failure(failure_dir, exp, b.mean(axis=0), "guidedpath"):
        assert b.mean(axis=0)[c, c].mean() == pytest.approx(exp[c, c].mean(), rel=5e-3)

    box = closed_box(size=24)
    sc = _load(box, 16, 0.5, rfilter="box")
    b, _ = guided_batches(sc, trained(sc, voxels=4), 16, 4)
    assert b.max() == 0.0


# --------------------------------------------------------------------------- render --guided


@pytest.mark.slow
def test_render_guided_cli_agrees_with_path_and_records_its_guide(tmp_path, small_room, small_room_ref, failure_dir):
    """``render --guided`` on the 64² room, 16 batches of 16 spp: the sidecar names ``guidedpath`` with α, the
    guide's training (paths scaled to the render: 64² × 256 / 16 = 2^16 per pass) and its seeds, none of them a
    batch seed; every region within 4 SE of Mitsuba's ``path``; the guide's training time is in ``wall_s``."""
    from exporters.mitsuba.options import GUIDE_ALPHA, GUIDE_TRAINING
    from scene_ir import scenefile
    from scene_ir.bundle import read_bundle
    from tests.helpers import run_cli

    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    r = run_cli("render", scene_file, "-o", tmp_path / "g", "--spp", "256", "--guided", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "guided: guide trained in" in r.stdout
    out = read_bundle(tmp_path / "g.exr")
    m = out.meta
    assert m["integrator"] == "guidedpath" and m["integrator_props"] == {"alpha": GUIDE_ALPHA}
    g = m["guide"]
    assert g["paths"] == 2**16 and g["passes"] == GUIDE_TRAINING["passes"] and g["nphi"] == GUIDE_TRAINING["nphi"]
    assert g["records"] > 0 and 0 < g["train_s"] < m["wall_s"] - m["render_s"]
    assert len(g["seeds"]) == g["passes"] and not set(g["seeds"]) & set(m["seeds"])
    assert out.batches.shape[0] == 16
    assert_agrees_with_path(small_room, small_room_ref, out.batches.astype(np.float64), failure_dir, "render_guided")


def test_guided_render_refuses_a_seed_whose_batches_reuse_the_training_seeds(small_room):
    """A base seed that gives batch 3 the first training seed: a one-line error before any training."""
    from exporters.mitsuba.guided import train_seeds
    from scene_ir.errors import SceneError

    seed = (train_seeds(1)[0] - 3) * pow(100003, -1, 2**32) % 2**32
    assert batch_seed(seed, 3) == train_seeds(1)[0]
    opts = em.MitsubaOptions(integrator="guidedpath")
    with pytest.raises(SceneError, match="training seed"):
        em.render_reference(small_room, spp=16, seed=seed, options=opts, notice=lambda m: None)


def test_guide_training_scales_with_the_render():
    """A sixteenth of the render's samples per pass, within [2^15, 2^20]; a target-SE render counts as 64 spp."""
    from exporters.mitsuba.options import GUIDE_TRAINING, MIN_GUIDE_PATHS, guide_training

    assert guide_training(64 * 64, 256)["paths"] == 2**16
    assert guide_training(16 * 16, 4)["paths"] == MIN_GUIDE_PATHS
    assert guide_training(512 * 512, 4096)["paths"] == GUIDE_TRAINING["paths"] == 2**20
    assert guide_training(128 * 128, None)["paths"] == 128 * 128 * 64 // 16
    assert {k: v for k, v in guide_training(1, 1).items() if k != "paths"} == {
        k: v for k, v in GUIDE_TRAINING.items() if k != "paths"
    }


@pytest.mark.slow
def test_guided_target_se_reaches_its_target_and_records_the_guide(small_room):
    """``--target-se`` with the guided integrator: the target is met and the sidecar keeps the guide's record
    (2^15 paths per pass for 64², counted as 64 spp)."""
    opts = em.MitsubaOptions(integrator="guidedpath", integrator_props=(("alpha", 0.7),))
    r = em.render_reference(small_room, options=opts, target_se=0.02, batches=4, notice=lambda m: None)
    m = r.meta.to_json()
    assert m["achieved_patch_rel_se"] <= 0.02 and m["guide"]["paths"] == 2**15 and m["guide"]["records"] > 0
    assert not set(m["guide"]["seeds"]) & set(m["seeds"])
