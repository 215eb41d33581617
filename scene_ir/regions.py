"""Per-region statistics of luminance images, with Monte Carlo error bars.

A *region* is the set of pixels whose id (from :func:`scene_ir.raycast.id_map`)
is one object. Its mean over independent renders ("batches") of equal sample
count is the reference value; the spread of the batch means gives the
standard error of that mean, which stays right when a reconstruction filter
correlates neighbouring pixels.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .ir import Scene

__all__ = ["region_stats", "pixel_stats", "legend", "interior", "GROUPS"]

#: Region groups reported beside the objects: role -> group name.
GROUPS = {
    "wall": "walls",
    "sphere": "spheres",
    "standard_patch": "patches",
    "comparison_patch": "patches",
    "light": "lights",
}


def legend(scene: Scene) -> dict[str, dict[str, Any]]:
    """id (as a string, JSON-friendly) -> {name, role, type}; id 0 is 'background'."""
    out: dict[str, dict[str, Any]] = {"0": {"name": "background", "role": None, "type": None}}
    for k, obj in enumerate(scene.objects, start=1):
        out[str(k)] = {"name": obj.name, "role": obj.role, "type": obj.type}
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


def pixel_stats(batches: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean and standard error of the mean over axis 0 of (B, H, W) batches.

    With one batch the standard error is unknown and returned as NaN.
    """
    b = np.asarray(batches, dtype=np.float64)
    mean = b.mean(axis=0)
    if b.shape[0] < 2:
        return mean, np.full(mean.shape, np.nan)
    se = b.std(axis=0, ddof=1) / math.sqrt(b.shape[0])
    return mean, se


def _masks(scene: Scene, ids: np.ndarray) -> dict[str, tuple[np.ndarray, str | None, str]]:
    masks: dict[str, tuple[np.ndarray, str | None, str]] = {}
    groups: dict[str, np.ndarray] = {}
    for k, obj in enumerate(scene.objects, start=1):
        m = ids == k
        masks[obj.name] = (m, obj.role, "object")
        g = GROUPS.get(obj.role or "")
        if g:
            groups[g] = groups.get(g, np.zeros_like(m)) | m
    for g, m in groups.items():
        if g not in masks:
            masks[g] = (m, None, "group")
    return masks


def region_stats(scene: Scene, ids: np.ndarray, batches: np.ndarray) -> dict[str, dict[str, Any]]:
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
        name -> {kind: 'object'|'group', role, pixels, mean, se}. ``se`` is
        the standard error of ``mean`` from the spread of the B batch means
        (None when B < 2); ``mean`` is None for a region no pixel shows.
    """
    b = np.asarray(batches, dtype=np.float64)
    if b.ndim == 2:
        b = b[None]
    if b.shape[1:] != ids.shape:
        raise ValueError(f"image shape {b.shape[1:]} does not match id map shape {ids.shape}")
    out: dict[str, dict[str, Any]] = {}
    for name, (m, role, kind) in _masks(scene, ids).items():
        n = int(m.sum())
        entry: dict[str, Any] = {"kind": kind, "role": role, "pixels": n, "mean": None, "se": None}
        if n:
            per_batch = b[:, m].mean(axis=1)
            entry["mean"] = float(per_batch.mean())
            if len(per_batch) > 1:
                entry["se"] = float(per_batch.std(ddof=1) / math.sqrt(len(per_batch)))
        out[name] = entry
    return out
