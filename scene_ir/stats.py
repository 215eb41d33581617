"""Statistics of luminance images: region masks, interior erosion, batch means with standard errors, z-scores,
and the one batch loop (with its one seed scheme) every renderer uses.

A *region* is the set of pixels whose id (from :func:`scene_ir.raycast.id_map`)
is one object, or the union of a group of objects (walls, spheres, patches).
Its mean over independent renders ("batches") of equal sample count is the
estimate; the spread of the B batch means gives the standard error of that
mean, which stays right when a reconstruction filter correlates neighbouring
pixels.

Seed scheme
-----------
Batch ``b`` of a render with base seed ``s`` uses seed
``(s · 100 003 + b) mod 2³²`` (:func:`batch_seed`). It does not depend on how
many batches the render has, so a render that grows (``--target-se``, a
resumed study) keeps the batches it already has, and two base seeds share no
batch seed unless a render has more than 100 003 batches.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .ir import Scene
from .records import LegendEntry, RegionStat

__all__ = [
    "GROUPS",
    "PATCH_ROLES",
    "Region",
    "legend",
    "interior",
    "region_masks",
    "mean_se",
    "pixel_stats",
    "region_stats",
    "channel_region_stats",
    "chromaticity",
    "zscore",
    "patch_rel_se",
    "batch_seed",
    "Batches",
    "render_batches",
]

#: Roles of the two test patches, whose luminances an experiment reports.
PATCH_ROLES = ("standard_patch", "comparison_patch")

#: Region groups reported beside the objects: role -> group name.
GROUPS = {
    "wall": "walls",
    "sphere": "spheres",
    "standard_patch": "patches",
    "comparison_patch": "patches",
    "light": "lights",
}

SEED_STRIDE = 100_003


def legend(scene: Scene) -> dict[str, LegendEntry]:
    """id (as a string, JSON-friendly) -> what it shows; id 0 is 'background'."""
    out = {"0": LegendEntry("background", None, None)}
    for k, obj in enumerate(scene.objects, start=1):
        out[str(k)] = LegendEntry(obj.name, obj.role, obj.type)
    return out


def interior(ids: np.ndarray, margin: int = 1) -> np.ndarray:
    """Boolean mask of pixels whose neighbours within ``margin`` pixels (a square) all share their id.

    A pixel's footprint (and a reconstruction filter's) reaches past its
    centre: pixels next to an object's outline mix two regions.
    """
    ids = np.asarray(ids)
    keep = np.ones(ids.shape, dtype=bool)
    h, w = ids.shape
    pad = np.pad(ids, margin, mode="edge")
    for dy in range(-margin, margin + 1):
        for dx in range(-margin, margin + 1):
            keep &= pad[margin + dy : margin + dy + h, margin + dx : margin + dx + w] == ids
    return keep


@dataclass(frozen=True)
class Region:
    """Pixels of one object (``kind`` 'object') or one group of objects (``kind`` 'group')."""

    mask: np.ndarray
    kind: str
    role: str | None


def region_masks(scene: Scene, ids: np.ndarray, keep: np.ndarray | None = None) -> dict[str, Region]:
    """Every object's region and every group's (:data:`GROUPS`), optionally restricted to ``keep``.

    Objects come first in scene order, then the groups; a group whose name is
    also an object's name is left out.
    """
    out: dict[str, Region] = {}
    groups: dict[str, np.ndarray] = {}
    for k, obj in enumerate(scene.objects, start=1):
        m = ids == k
        if keep is not None:
            m &= keep
        out[obj.name] = Region(m, "object", obj.role)
        g = GROUPS.get(obj.role or "")
        if g:
            groups[g] = groups[g] | m if g in groups else m.copy()
    for g, m in groups.items():
        out.setdefault(g, Region(m, "group", None))
    return out


def mean_se(per_batch: np.ndarray) -> tuple[float, float | None]:
    """Mean of independent, equally weighted batch estimates and its standard error (None for one batch)."""
    x = np.asarray(per_batch, dtype=np.float64)
    if len(x) < 2:
        return float(x.mean()), None
    return float(x.mean()), float(x.std(ddof=1) / math.sqrt(len(x)))


def pixel_stats(batches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean and standard error of the mean over axis 0 of (B, H, W) batches.

    With one batch the standard error is unknown and returned as NaN.
    """
    b = np.asarray(batches, dtype=np.float64)
    mean = b.mean(axis=0)
    if b.shape[0] < 2:
        return mean, np.full(mean.shape, np.nan)
    return mean, b.std(axis=0, ddof=1) / math.sqrt(b.shape[0])


def region_stats(scene: Scene, ids: np.ndarray, batches: np.ndarray) -> dict[str, RegionStat]:
    """Mean luminance ± standard error for every object and group.

    Parameters
    ----------
    scene
        The scene; its ``objects`` define the ids.
    ids
        (H, W) integer id map, 0 = background, k = ``scene.objects[k-1]``.
    batches
        (B, H, W) or (H, W) linear luminance from B independent renders of
        equal sample count.

    Returns
    -------
    dict
        name -> :class:`scene_ir.records.RegionStat` (kind 'object' or
        'group', role, pixels, mean, se). ``se`` is the standard error of
        ``mean`` from the spread of the B batch means (None when B < 2);
        ``mean`` is None for a region no pixel shows.
    """
    b = np.asarray(batches, dtype=np.float64)
    if b.ndim == 2:
        b = b[None]
    if b.shape[1:] != ids.shape:
        raise ValueError(f"image shape {b.shape[1:]} does not match id map shape {ids.shape}")
    out: dict[str, RegionStat] = {}
    for name, reg in region_masks(scene, ids).items():
        n = int(reg.mask.sum())
        mean, se = mean_se(b[:, reg.mask].mean(axis=1)) if n else (None, None)
        out[name] = RegionStat(reg.kind, reg.role, n, mean, se)
    return out


def channel_region_stats(
    scene: Scene, ids: np.ndarray, batches: np.ndarray, channels: tuple[str, ...], luminance: np.ndarray | None = None
) -> dict[str, RegionStat]:
    """:func:`region_stats` of a multi-channel image: each channel's mean ± SE and the chromaticity, per region.

    Parameters
    ----------
    batches
        (B, C, H, W) independent renders of the C ``channels``.
    luminance
        (B, H, W) Y of the same batches when ``Y`` is not one of ``channels`` (an RGB or LMS render); without it, Y
        comes from the channels (``Y`` itself, or Rec. 709 R, G, B).

    ``mean``/``se`` are Y's, as in a luminance image. ``chromaticity`` is CIE (x, y) of the region's mean XYZ (from X,
    Y, Z or from R, G, B through the Rec. 709 matrix), each with the standard error of the per-batch values; it is
    None for channels that give no XYZ (L, M, S).
    """
    b = np.asarray(batches, dtype=np.float64)
    if b.ndim != 4 or b.shape[1] != len(channels) or b.shape[2:] != ids.shape:
        raise ValueError(f"batches of shape {b.shape} do not match {len(channels)} channels of {ids.shape}")
    y = _luminance_batches(b, channels) if luminance is None else np.asarray(luminance, dtype=np.float64)
    tri = _xyz_batches(b, channels)
    out: dict[str, RegionStat] = {}
    for name, reg in region_masks(scene, ids).items():
        n = int(reg.mask.sum())
        if not n:
            out[name] = RegionStat(reg.kind, reg.role, 0, None, None, {c: (None, None) for c in channels})
            continue
        per = b[:, :, reg.mask].mean(axis=2)  # (B, C)
        chans = {c: mean_se(per[:, k]) for k, c in enumerate(channels)}
        mean, se = mean_se(y[:, reg.mask].mean(axis=1))
        xy = None if tri is None else chromaticity(tri[:, :, reg.mask].mean(axis=2))
        out[name] = RegionStat(reg.kind, reg.role, n, mean, se, chans, xy)
    return out


def chromaticity(per_batch_xyz: np.ndarray) -> dict[str, tuple[float | None, float | None]]:
    """CIE (x, y) of the mean of (B, 3) per-batch XYZ, with the SE of the per-batch (x, y) (None for one batch)."""
    xyz = np.asarray(per_batch_xyz, dtype=np.float64)
    total = xyz.mean(axis=0).sum()
    if total <= 0:
        return {"x": (None, None), "y": (None, None)}
    sums = xyz.sum(axis=1)
    out = {}
    for k, key in enumerate("xy"):
        value = float(xyz[:, k].mean() / total)
        ok = sums > 0
        se = float(np.std(xyz[ok, k] / sums[ok], ddof=1) / math.sqrt(ok.sum())) if ok.sum() > 1 else None
        out[key] = (value, se)
    return out


def _luminance_batches(b: np.ndarray, channels: tuple[str, ...]) -> np.ndarray:
    if "Y" in channels:
        return b[:, channels.index("Y")]
    tri = _xyz_batches(b, channels)
    if tri is None:
        raise ValueError(f"channels {channels} give no luminance: pass it")
    return tri[:, 1]


def _xyz_batches(b: np.ndarray, channels: tuple[str, ...]) -> np.ndarray | None:
    """(B, 3, H, W) XYZ of the batches, or None when the channels hold no XYZ."""
    if all(c in channels for c in "XYZ"):
        return np.stack([b[:, channels.index(c)] for c in "XYZ"], axis=1)
    if all(c in channels for c in "RGB"):
        from .colour import rgb_to_xyz

        rgb = np.stack([b[:, channels.index(c)] for c in "RGB"], axis=1)
        return np.einsum("ij,bjhw->bihw", rgb_to_xyz("linear-rec709"), rgb)
    return None


def zscore(a: float, se_a: float | None, b: float, se_b: float | None) -> float | None:
    """(a − b) / √(se_a² + se_b²), or None when neither has an error bar."""
    se = math.hypot(se_a or 0.0, se_b or 0.0)
    return (a - b) / se if se > 0 else None


def patch_rel_se(scene: Scene, ids: np.ndarray, batches: np.ndarray) -> float:
    """Largest relative standard error of the patch regions' means (:data:`PATCH_ROLES`) over the batches."""
    worst = 0.0
    b = np.asarray(batches)
    for k, obj in enumerate(scene.objects, start=1):
        m = ids == k
        if obj.role in PATCH_ROLES and m.any():
            mean, se = mean_se(b[:, m].mean(axis=1))
            worst = max(worst, (se if se is not None else math.inf) / mean if mean > 0 else math.inf)
    return worst


def batch_seed(seed: int, b: int) -> int:
    """Seed of batch ``b`` of a render with base seed ``seed`` (see the module docstring).

    A render made of parts numbers its batches on, so every part has seeds of
    its own: ``--target-se`` round r, slot j is batch r·slots + j; the bench's
    rung r, batch j is batch r·batches + j (its denoised tier: r·repeats + j).
    """
    return (seed * SEED_STRIDE + b) % 2**32


@dataclass
class Batches:
    """Independent renders of ``spp_per_batch`` samples each, with their seeds and times (s)."""

    spp_per_batch: int = 0
    images: list[np.ndarray] = field(default_factory=list)
    seeds: list[int] = field(default_factory=list)
    times_s: list[float] = field(default_factory=list)

    def stack(self) -> np.ndarray:
        """(B, H, W) float32."""
        return np.stack(self.images).astype(np.float32, copy=False)


def render_batches(
    render: Callable[[int, int], np.ndarray],
    seed: int,
    spp_per_batch: int,
    count: int,
    *,
    first: int = 0,
    on_batch: Callable[[Batches], None] | None = None,
) -> Batches:
    """The batch loop: ``render(seed, spp)`` for batches b = first … first + count − 1, seeds :func:`batch_seed`.

    ``on_batch`` hears each finished batch (a progress bar).
    """
    out = Batches(spp_per_batch=spp_per_batch)
    for b in range(first, first + count):
        t0 = time.perf_counter()
        s = batch_seed(seed, b)
        out.images.append(np.asarray(render(s, spp_per_batch), dtype=np.float32))
        out.seeds.append(s)
        out.times_s.append(time.perf_counter() - t0)
        if on_batch:
            on_batch(out)
    return out
