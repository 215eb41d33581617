"""Display-ready stimuli: scene luminance -> cd/m² on a calibrated monitor -> drive values.

This module is the grey (mono) display; a file that names ``primaries`` or ``primary_spectra`` describes a
colour display instead (:mod:`scene_ir.display_colour`), which :func:`parse_display` and :func:`load_display`
also read.

A display file (JSON) describes the monitor::

    {"peak_white_cd_m2": 120.0, "black_cd_m2": 0.3, "bit_depth": 10, "gamma": 2.2}

or, measured, a look-up table of the luminance (cd/m²) each drive code gives,
``"lut_cd_m2": [...]`` with 2^bit_depth non-decreasing values (its first and
last entries are then the black level and the peak white).

Scene luminance L maps to cd/m² as ``black + k·L`` with one scale factor k for
a whole study (:func:`study_scale`), so that conditions stay comparable; cd/m²
maps to the drive value whose luminance is nearest (gamma: the inverse power
law, rounded; LUT: the nearest entry). 8-bit output may be dithered (uniform
random noise of one code before rounding, seeded); 10- and 16-bit codes are
stored unscaled in 16-bit PNGs.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .display_colour import ColourDisplay, drive_to_xyz, is_colour_description, parse_colour_display, xyz_to_drive
from .errors import SceneError, read_text

__all__ = [
    "Display",
    "ColourDisplay",
    "load_display",
    "parse_display",
    "study_scale",
    "to_cd",
    "drive_values",
    "cd_of_drive",
    "xyz_to_drive",
    "drive_to_xyz",
]


@dataclass(frozen=True)
class Display:
    """A calibrated display: black and peak (cd/m²), bit depth, and a gamma or a LUT (cd/m² per code)."""

    black_cd_m2: float
    peak_white_cd_m2: float
    bit_depth: int
    gamma: float | None = None
    lut_cd_m2: tuple[float, ...] | None = None

    @property
    def codes(self) -> int:
        return 2**self.bit_depth

    def record(self) -> dict[str, Any]:
        d = {"black_cd_m2": self.black_cd_m2, "peak_white_cd_m2": self.peak_white_cd_m2, "bit_depth": self.bit_depth}
        d.update({"gamma": self.gamma} if self.gamma is not None else {"lut_entries": len(self.lut_cd_m2 or ())})
        return d


def _number(where: str, v: Any, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise SceneError(where, f"expected a {'positive' if positive else 'non-negative'} number (got {v!r})")
    return float(v)


def parse_display(data: Any, where: str = "display") -> Display | ColourDisplay:
    """Validate a display description, grey or colour (:func:`scene_ir.display_colour.parse_colour_display`);
    errors name the field."""
    if not isinstance(data, dict):
        raise SceneError(where, "must be a JSON object")
    if is_colour_description(data):
        return parse_colour_display(data, where)
    unknown = set(data) - {"peak_white_cd_m2", "black_cd_m2", "bit_depth", "gamma", "lut_cd_m2"}
    if unknown:
        raise SceneError(f"{where}: {sorted(unknown)[0]}", "unknown field")
    bits = data.get("bit_depth")
    if bits not in (8, 10, 16):
        raise SceneError(f"{where}: bit_depth", f"expected 8, 10 or 16 (got {bits!r})")
    if ("gamma" in data) == ("lut_cd_m2" in data):
        raise SceneError(where, "give exactly one of gamma and lut_cd_m2")
    if "lut_cd_m2" in data:
        lut = data["lut_cd_m2"]
        if not isinstance(lut, list) or len(lut) != 2**bits:
            raise SceneError(f"{where}: lut_cd_m2", f"expected {2**bits} values for {bits} bits")
        vals = tuple(_number(f"{where}: lut_cd_m2[{i}]", v) for i, v in enumerate(lut))
        if any(b < a for a, b in zip(vals, vals[1:], strict=False)) or vals[-1] <= vals[0]:
            raise SceneError(f"{where}: lut_cd_m2", "must be non-decreasing from black to a brighter peak")
        return Display(vals[0], vals[-1], bits, lut_cd_m2=vals)
    black = _number(f"{where}: black_cd_m2", data.get("black_cd_m2", 0.0))
    peak = _number(f"{where}: peak_white_cd_m2", data.get("peak_white_cd_m2"), positive=True)
    if peak <= black:
        raise SceneError(f"{where}: peak_white_cd_m2", f"must exceed black_cd_m2 ({peak} <= {black})")
    return Display(black, peak, bits, gamma=_number(f"{where}: gamma", data["gamma"], positive=True))


def load_display(path: str | Path) -> Display | ColourDisplay:
    try:
        data = json.loads(read_text(path))
    except ValueError as exc:
        raise SceneError(str(path), f"not valid JSON ({exc})") from None
    return parse_display(data, str(path))


def study_scale(display: Display | ColourDisplay, luminances: list[np.ndarray], percentile: float = 99.5) -> float:
    """The study's one scale factor k (cd/m² per scene luminance unit).

    The ``percentile`` of scene luminance over every condition's pixels is
    mapped to the peak white: conditions keep their luminance ratios and at
    most (100 − percentile)% of all pixels clip. For a colour display L is Y
    and the peak white and black are the luminances of its white and black.
    """
    vals = np.concatenate([np.asarray(x, dtype=np.float64).ravel() for x in luminances])
    top = float(np.percentile(vals, percentile))
    if not top > 0:
        raise SceneError("display", "the study's images are black: no scale factor")
    return (display.peak_white_cd_m2 - display.black_cd_m2) / top


def to_cd(display: Display, luminance: np.ndarray, k: float) -> np.ndarray:
    """cd/m² the display should show: black + k·L (not yet limited to what it can show)."""
    return display.black_cd_m2 + k * np.asarray(luminance, dtype=np.float64)


def cd_of_drive(display: Display, codes: np.ndarray) -> np.ndarray:
    """cd/m² the display shows for drive codes."""
    c = np.asarray(codes, dtype=np.int64)
    if display.lut_cd_m2 is not None:
        return np.asarray(display.lut_cd_m2)[c]
    x = c / (display.codes - 1)
    return display.black_cd_m2 + (display.peak_white_cd_m2 - display.black_cd_m2) * x**display.gamma


def drive_values(display: Display, cd: np.ndarray, dither: bool = False, seed: int = 0) -> tuple[np.ndarray, float]:
    """(codes, clipped fraction): the drive code for each cd/m² value, and the fraction outside the display's range."""
    cd = np.asarray(cd, dtype=np.float64)
    clipped = float(np.mean((cd > display.peak_white_cd_m2) | (cd < display.black_cd_m2)))
    top = display.codes - 1
    if display.lut_cd_m2 is not None:
        lut = np.asarray(display.lut_cd_m2)
        i = np.clip(np.searchsorted(lut, cd), 1, top)
        codes = np.where(np.abs(lut[i - 1] - cd) <= np.abs(lut[i] - cd), i - 1, i)
        return codes.astype(np.uint16), clipped
    x = np.clip((cd - display.black_cd_m2) / (display.peak_white_cd_m2 - display.black_cd_m2), 0.0, 1.0)
    v = x ** (1.0 / display.gamma) * top
    if dither:
        v = np.floor(v + np.random.default_rng(seed).uniform(0.0, 1.0, v.shape))
    else:
        v = np.round(v)
    return np.clip(v, 0, top).astype(np.uint16), clipped
