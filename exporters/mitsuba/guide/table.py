"""The guide as plain data: a spatial grid of cells, each with a piecewise-constant distribution of directions.

Space: the scene's bounding box cut into ``res`` = (nx, ny, nz) equal voxels; each voxel holds six cells, one
per *facet*: the axis and sign of the dominant component of the surface normal turned towards the incoming
ray (``facet = 2·axis + (component < 0)``). Both faces of a two-sided partition, and the floor and wall that
meet in one voxel, so get cells of their own.

Directions: the cylindrical equal-area map of the unit sphere, (cos θ, φ) = (2u − 1, 2πv) with θ measured
from world +z; ``nz`` × ``nphi`` bins of equal solid angle 4π / (nz·nphi) sr each. Bin ``b = iz·nphi + iphi``.
A cell's distribution is the probability of each bin; the density of a direction ω in bin b is
``prob[cell, b] · N / (4π)`` per sr, exactly (uniform within a bin, which the map makes uniform in solid angle).

Nothing here imports Mitsuba: :mod:`exporters.mitsuba.guided` turns a :class:`GuideTable` into Dr.Jit arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FACETS", "GuideTable", "facet_normals"]

#: Cells per voxel: one per dominant normal axis and sign.
FACETS = 6


def facet_normals() -> np.ndarray:
    """The six facets' unit normals, (6, 3): +x, −x, +y, −y, +z, −z."""
    out = np.zeros((FACETS, 3))
    for f in range(FACETS):
        out[f, f // 2] = -1.0 if f % 2 else 1.0
    return out


@dataclass(frozen=True, eq=False)
class GuideTable:
    """A spatially varying directional distribution (see the module docstring).

    Attributes
    ----------
    bmin, bmax
        Corners of the box the voxels tile, scene units, (3,).
    res
        Voxels along x, y, z.
    nz, nphi
        Directional bins along cos θ and along φ.
    prob
        (cells, nz·nphi) probabilities, each row summing to 1; cell = 6·voxel + facet,
        voxel = (ix·ny + iy)·nz + iz.
    meta
        How it was made (seeds, paths, floor, ...), for the sidecar and the bench.
    """

    bmin: np.ndarray
    bmax: np.ndarray
    res: tuple[int, int, int]
    nz: int
    nphi: int
    prob: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        cells = int(np.prod(self.res)) * FACETS
        if self.prob.shape != (cells, self.bins):
            raise ValueError(f"guide: prob has shape {self.prob.shape}, expected {(cells, self.bins)}")
        if not np.all(np.isfinite(self.prob)) or np.any(self.prob < 0):
            raise ValueError("guide: prob must be finite and non-negative")
        if not np.allclose(self.prob.sum(axis=1), 1.0, atol=1e-6):
            raise ValueError("guide: every cell's probabilities must sum to 1")

    @property
    def bins(self) -> int:
        """Directional bins per cell."""
        return self.nz * self.nphi

    @property
    def cells(self) -> int:
        """Cells (voxels × 6 facets)."""
        return self.prob.shape[0]

    @property
    def bin_solid_angle_sr(self) -> float:
        """Solid angle of one directional bin, sr."""
        return 4.0 * math.pi / self.bins

    # ------------------------------------------------------------------ geometry of cells and bins

    def voxel_centers(self) -> np.ndarray:
        """World centre of every voxel, (voxels, 3), in the voxel order of the cells."""
        axes = [
            self.bmin[k] + (np.arange(self.res[k]) + 0.5) * (self.bmax[k] - self.bmin[k]) / self.res[k]
            for k in range(3)
        ]
        g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        return g.reshape(-1, 3)

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """(positions, facet normals) of every cell, each (cells, 3)."""
        p = np.repeat(self.voxel_centers(), FACETS, axis=0)
        n = np.tile(facet_normals(), (len(p) // FACETS, 1))
        return p, n

    def bin_of(self, d: np.ndarray) -> np.ndarray:
        """Bin index of unit directions ``d`` (..., 3)."""
        z = np.clip(d[..., 2], -1.0, 1.0)
        iz = np.clip(np.floor((z + 1.0) * 0.5 * self.nz), 0, self.nz - 1).astype(np.int64)
        phi = np.mod(np.arctan2(d[..., 1], d[..., 0]), 2 * math.pi)
        ip = np.clip(np.floor(phi / (2 * math.pi) * self.nphi), 0, self.nphi - 1).astype(np.int64)
        return iz * self.nphi + ip

    def bin_centers(self) -> np.ndarray:
        """Unit direction at the centre (in the map) of every bin, (bins, 3)."""
        iz, ip = np.divmod(np.arange(self.bins), self.nphi)
        z = (iz + 0.5) / self.nz * 2.0 - 1.0
        phi = (ip + 0.5) / self.nphi * 2 * math.pi
        s = np.sqrt(1.0 - z * z)
        return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)

    def pdf(self, cell: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Density of directions ``d`` in cells ``cell``, per sr."""
        return self.prob[cell, self.bin_of(d)] / self.bin_solid_angle_sr

    # ------------------------------------------------------------------ construction

    @classmethod
    def uniform(
        cls, bmin: Any, bmax: Any, res: tuple[int, int, int], nz: int = 8, nphi: int = 16, **meta: Any
    ) -> GuideTable:
        """Every cell uniform over the sphere (density 1/(4π) per sr)."""
        cells = int(np.prod(res)) * FACETS
        prob = np.full((cells, nz * nphi), 1.0 / (nz * nphi))
        return cls(np.asarray(bmin, float), np.asarray(bmax, float), tuple(int(r) for r in res), nz, nphi, prob, meta)

    @classmethod
    def from_records(
        cls,
        bmin: Any,
        bmax: Any,
        res: tuple[int, int, int],
        nz: int,
        nphi: int,
        cell: np.ndarray,
        bin_: np.ndarray,
        value: np.ndarray,
        floor: float = 0.1,
        **meta: Any,
    ) -> GuideTable:
        """A guide from training records: ``value`` (an estimate of ∫ L·cos over the bin: the radiance
        arriving along the sampled direction times its cosine, divided by the direction's density) summed per
        (cell, bin), normalised per cell, then mixed with the uniform distribution: ``(1 − floor)·h + floor/N``.
        Cells without records stay uniform.
        """
        n = nz * nphi
        cells = int(np.prod(res)) * FACETS
        ok = np.isfinite(value) & (value > 0)
        flat = cell[ok].astype(np.int64) * n + bin_[ok].astype(np.int64)
        h = np.bincount(flat, weights=value[ok].astype(np.float64), minlength=cells * n).reshape(cells, n)
        tot = h.sum(axis=1, keepdims=True)
        has = tot[:, 0] > 0
        prob = np.full((cells, n), 1.0 / n)
        prob[has] = (1.0 - floor) * h[has] / tot[has] + floor / n
        meta = {**meta, "floor": floor, "cells_with_records": int(has.sum()), "records": int(ok.sum())}
        return cls(np.asarray(bmin, float), np.asarray(bmax, float), tuple(int(r) for r in res), nz, nphi, prob, meta)

    def pointing(self, towards: np.ndarray, cosine: float = 0.9) -> GuideTable:
        """A guide of the same grid whose every cell puts all its mass in the bins within ``acos(cosine)`` of
        ``towards[cell]`` (unit vectors, (cells, 3)); a cell with no such bin gets the single nearest bin.
        For tests: e.g. all mass pointing away from the light."""
        dots = towards @ self.bin_centers().T  # (cells, bins)
        mask = dots >= cosine
        none = ~mask.any(axis=1)
        mask[none, np.argmax(dots[none], axis=1)] = True
        prob = mask / mask.sum(axis=1, keepdims=True)
        return GuideTable(self.bmin, self.bmax, self.res, self.nz, self.nphi, prob, {"kind": "pointing"})

    # ------------------------------------------------------------------ files

    def save(self, path: Path | str) -> None:
        """Write the guide as an ``.npz`` (float32 probabilities; meta as JSON text)."""
        import json

        with Path(path).open("wb") as f:
            np.savez(
                f,
                bmin=self.bmin,
                bmax=self.bmax,
                res=np.asarray(self.res),
                dirs=np.asarray([self.nz, self.nphi]),
                prob=self.prob.astype(np.float64),
                meta=np.asarray(json.dumps(self.meta)),
            )

    @classmethod
    def load(cls, path: Path | str) -> GuideTable:
        """Read a guide written by :meth:`save`."""
        import json

        with np.load(Path(path)) as z:
            nz, nphi = (int(v) for v in z["dirs"])
            return cls(
                z["bmin"], z["bmax"], tuple(int(r) for r in z["res"]), nz, nphi, z["prob"], json.loads(str(z["meta"]))
            )
