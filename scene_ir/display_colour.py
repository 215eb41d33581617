"""Colour displays: scene XYZ -> cd/m² XYZ on a calibrated colour monitor -> per-gun drive codes.

A colour display file (JSON) describes the monitor by its primaries' chromaticities and its white::

    {"primaries": {"R": [0.64, 0.33], "G": [0.30, 0.60], "B": [0.15, 0.06]},
     "white": {"x": 0.3127, "y": 0.3290, "cd_m2": 120.0},
     "black_cd_m2": 0.3, "bit_depth": 10, "gamma": 2.2}

or by the primaries' measured spectra (``nm`` strictly increasing; one list per gun at full drive)::

    {"primary_spectra": {"units": "W/sr/m2/nm", "nm": [380, 385, ...], "R": [...], "G": [...], "B": [...]},
     "black_xyz": [0.28, 0.3, 0.33], "bit_depth": 16, "lut": {"R": [...], "G": [...], "B": [...]}}

Fields
------
primaries
    CIE 1931 (x, y) of each gun at full drive (the other guns at code 0).
white
    All guns at full drive: ``x``, ``y`` and ``cd_m2`` (its luminance). With ``primary_spectra`` the white is
    their sum: give ``{"cd_m2": ...}`` only, and only for ``"units": "relative"``.
primary_spectra
    Spectral radiance of each gun at full drive (the other guns at code 0), ``"units"`` either
    ``"W/sr/m2/nm"`` (absolute: XYZ in cd/m² = 683 lm/W · Σ L(λ) x̄ȳz̄(λ) · 1 nm on
    :data:`scene_ir.colour.GRID_NM`, linear interpolation, zero outside the samples) or ``"relative"`` (one
    common arbitrary scale for the three guns, fixed by ``white.cd_m2``).
black_xyz, black_cd_m2
    The light at drive (0, 0, 0): XYZ in cd/m², or a luminance in cd/m² at the white's chromaticity (default 0).
gamma
    One exponent, or ``[r, g, b]``: a gun's output is (code / (2^bits − 1))^gamma of its full-drive output.
lut
    ``{"R": [...], "G": [...], "B": [...]}``: each 2^bits non-decreasing values, one per code, in any units
    proportional to the gun's light (cd/m² measured with the other guns at 0, or relative output); each is
    normalised to 0 at code 0 and 1 at the top code.
bit_depth
    8, 10 or 16 bits per gun.

Every measured primary (and the white) includes the black level once, so the display's matrix ``M`` (columns:
XYZ cd/m² per unit gun intensity) is each primary's XYZ at full drive minus black, and a pixel of gun
intensities g in [0, 1]³ shows ``XYZ = black + M·g``. :func:`xyz_to_drive` inverts it, clips the guns that
leave [0, 1] (counted per reason, never silently) and encodes each gun through its inverse gamma or LUT.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError

__all__ = [
    "GUNS",
    "ColourDisplay",
    "is_colour_description",
    "parse_colour_display",
    "grey_xyz",
    "to_xyz_cd",
    "gun_output",
    "drive_to_xyz",
    "xyz_to_drive",
    "write_rgb16_png",
    "read_rgb16_png",
]

GUNS = ("R", "G", "B")
#: Gun intensities within this of [0, 1] count as in gamut (floating-point rounding, not colour).
GAMUT_EPS = 1e-9
_UNITS = ("W/sr/m2/nm", "relative")
#: Luminous efficacy (lm/W) of the photopic curve's peak: cd/m² per W·sr⁻¹·m⁻² weighted by ȳ.
KM = 683.0
_FIELDS = {"primaries", "primary_spectra", "white", "black_xyz", "black_cd_m2", "bit_depth", "gamma", "lut"}


@dataclass(frozen=True, eq=False)
class ColourDisplay:
    """A calibrated colour display.

    Attributes
    ----------
    matrix
        (3, 3) XYZ (cd/m²) per unit intensity of each gun (columns R, G, B): the primaries minus black.
    black_xyz
        (3,) XYZ (cd/m²) at drive (0, 0, 0).
    bit_depth
        8, 10 or 16 bits per gun.
    gamma
        Per-gun exponents, or None with a LUT.
    lut
        (3, 2^bit_depth) relative output of each gun per code (0 at code 0, 1 at the top), or None.
    source
        How the primaries were given: ``'chromaticities'`` or ``'spectra (<units>)'``.
    """

    matrix: np.ndarray
    black_xyz: np.ndarray
    bit_depth: int
    gamma: tuple[float, float, float] | None = None
    lut: np.ndarray | None = None
    source: str = "chromaticities"

    @property
    def codes(self) -> int:
        return 2**self.bit_depth

    @property
    def white_xyz(self) -> np.ndarray:
        """(3,) XYZ (cd/m²) at full drive on every gun."""
        return self.black_xyz + self.matrix.sum(axis=1)

    @property
    def peak_white_cd_m2(self) -> float:
        return float(self.white_xyz[1])

    @property
    def black_cd_m2(self) -> float:
        return float(self.black_xyz[1])

    @property
    def white_direction(self) -> np.ndarray:
        """(3,) XYZ of the guns' sum with Y = 1: the chromaticity a grey image is shown at."""
        s = self.matrix.sum(axis=1)
        return s / s[1]

    def record(self) -> dict[str, Any]:
        """What display.json says of it (cd/m²; each primary's (x, y) at full drive, black included)."""
        w = self.white_xyz
        d: dict[str, Any] = {
            "kind": "colour",
            "primaries_from": self.source,
            "primaries_xy": {g: _xy(self.matrix[:, i] + self.black_xyz) for i, g in enumerate(GUNS)},
            "white_xy": _xy(w),
            "peak_white_cd_m2": float(w[1]),
            "black_cd_m2": self.black_cd_m2,
            "black_xyz_cd_m2": [float(v) for v in self.black_xyz],
            "matrix_xyz_cd_m2_per_gun": [[float(v) for v in row] for row in self.matrix],
            "bit_depth": self.bit_depth,
        }
        d.update({"gamma": list(self.gamma)} if self.gamma is not None else {"lut_entries": self.codes})
        return d


def _xy(v: np.ndarray) -> list[float]:
    s = float(np.sum(v))
    return [float(v[0]) / s, float(v[1]) / s]


def _xyz_of_xy(x: float, y: float) -> np.ndarray:
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


# --------------------------------------------------------------------------- parsing


def _num(where: str, v: Any, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise SceneError(where, f"expected a {'positive' if positive else 'non-negative'} number (got {v!r})")
    return float(v)


def _list(where: str, v: Any, n: int | None = None) -> list[Any]:
    if not isinstance(v, list) or (n is not None and len(v) != n):
        raise SceneError(where, f"expected a list of {n} numbers" if n else "expected a list of numbers")
    return v


def _obj(where: str, data: Any, key: str, keys: tuple[str, ...]) -> dict[str, Any]:
    v = data.get(key)
    if not isinstance(v, dict):
        raise SceneError(f"{where}: {key}", f"missing or not an object with {', '.join(keys)}")
    extra, missing = set(v) - set(keys), [k for k in keys if k not in v]
    if extra or missing:
        what = f"unknown field {sorted(extra)[0]!r}" if extra else f"missing {missing[0]!r}"
        raise SceneError(f"{where}: {key}", f"{what} (expected {', '.join(keys)})")
    return v


def is_colour_description(data: Any) -> bool:
    """Whether a display file's JSON describes a colour display (it names primaries)."""
    return isinstance(data, dict) and ("primaries" in data or "primary_spectra" in data)


def _black(data: dict[str, Any], where: str, direction: np.ndarray) -> np.ndarray:
    """Black XYZ (cd/m²): ``black_xyz``, or ``black_cd_m2`` along ``direction`` (XYZ with Y = 1)."""
    if "black_xyz" in data and "black_cd_m2" in data:
        raise SceneError(where, "give at most one of black_xyz and black_cd_m2")
    if "black_xyz" in data:
        v = _list(f"{where}: black_xyz", data["black_xyz"], 3)
        return np.array([_num(f"{where}: black_xyz[{i}]", x) for i, x in enumerate(v)])
    return _num(f"{where}: black_cd_m2", data.get("black_cd_m2", 0.0)) * direction


def _from_chromaticities(data: dict[str, Any], where: str) -> tuple[np.ndarray, np.ndarray]:
    """(matrix, black) of primaries given by (x, y) and a white given by (x, y, cd/m²)."""
    prim = _obj(where, data, "primaries", GUNS)
    cols = []
    for g in GUNS:
        x, y = (_num(f"{where}: primaries: {g}", v) for v in _list(f"{where}: primaries: {g}", prim[g], 2))
        if y <= 0 or x + y > 1:
            raise SceneError(f"{where}: primaries: {g}", f"({x}, {y}) is not a chromaticity (need y > 0, x + y <= 1)")
        cols.append(_xyz_of_xy(x, y))
    c = np.stack(cols, axis=1)
    white = _obj(where, data, "white", ("x", "y", "cd_m2"))
    wx, wy = _num(f"{where}: white: x", white["x"]), _num(f"{where}: white: y", white["y"], positive=True)
    if wx + wy > 1:
        raise SceneError(f"{where}: white", f"({wx}, {wy}) is not a chromaticity (need x + y <= 1)")
    w = _xyz_of_xy(wx, wy) * _num(f"{where}: white: cd_m2", white["cd_m2"], positive=True)
    black = _black(data, where, _xyz_of_xy(wx, wy))
    if np.linalg.cond(c) > 1e8:
        raise SceneError(f"{where}: primaries", "singular: the three chromaticities lie on one line")
    scale = np.linalg.solve(c, w + 2.0 * black)
    if np.any(scale <= 0):
        raise SceneError(f"{where}: white", "lies outside the triangle of the primaries (or below their black)")
    return c * scale - black[:, None], black


def _spectra(data: dict[str, Any], where: str) -> tuple[str, np.ndarray]:
    """(units, (3, 3) XYZ of each gun's spectrum with the CIE 1931 2° observer, Σ over 1 nm, columns R, G, B)."""
    from .colour import GRID_NM, cmfs

    sp = _obj(where, data, "primary_spectra", ("units", "nm", *GUNS))
    at = f"{where}: primary_spectra"
    if sp["units"] not in _UNITS:
        raise SceneError(f"{at}: units", f"expected one of {', '.join(_UNITS)} (got {sp['units']!r})")
    nm = np.array([_num(f"{at}: nm[{i}]", v) for i, v in enumerate(_list(f"{at}: nm", sp["nm"]))])
    if len(nm) < 2 or np.any(np.diff(nm) <= 0):
        raise SceneError(f"{at}: nm", "expected two or more strictly increasing wavelengths")
    cols = []
    for g in GUNS:
        vals = np.array([_num(f"{at}: {g}[{i}]", v) for i, v in enumerate(_list(f"{at}: {g}", sp[g], len(nm)))])
        cols.append(np.interp(GRID_NM, nm, vals, left=0.0, right=0.0) @ cmfs("xyz"))
    return sp["units"], np.stack(cols, axis=1)


def _from_spectra(data: dict[str, Any], where: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(matrix, black, source) of primaries given by spectra (absolute, or relative with the white's cd/m²)."""
    units, xyz = _spectra(data, where)
    total = xyz.sum(axis=1)
    if not total[1] > 0:
        raise SceneError(f"{where}: primary_spectra", "the guns give no light")
    black = _black(data, where, total / total[1])
    if units == "relative":
        cd = _num(f"{where}: white: cd_m2", _obj(where, data, "white", ("cd_m2",))["cd_m2"], positive=True)
        xyz = xyz * (cd + 2.0 * black[1]) / total[1]
    elif "white" in data:
        raise SceneError(f"{where}: white", "absolute spectra give the white themselves: leave it out")
    else:
        xyz = xyz * KM
    return xyz - black[:, None], black, f"spectra ({units})"


def _transfer(data: dict[str, Any], where: str, bits: int) -> tuple[tuple[float, float, float] | None, Any]:
    """(per-gun gamma, None) or (None, (3, 2^bits) normalised LUT)."""
    if ("gamma" in data) == ("lut" in data):
        raise SceneError(where, "give exactly one of gamma and lut")
    if "gamma" in data:
        g = data["gamma"]
        vals = _list(f"{where}: gamma", g, 3) if isinstance(g, list) else [g] * 3
        return tuple(_num(f"{where}: gamma", v, positive=True) for v in vals), None  # type: ignore[return-value]
    lut = _obj(where, data, "lut", GUNS)
    rows = []
    for g in GUNS:
        at = f"{where}: lut: {g}"
        v = np.array([_num(f"{at}[{i}]", x) for i, x in enumerate(_list(at, lut[g], 2**bits))])
        down = np.flatnonzero(np.diff(v) < 0)
        if len(down):
            raise SceneError(at, f"not monotonic: code {int(down[0]) + 1} gives less than code {int(down[0])}")
        if not v[-1] > v[0]:
            raise SceneError(at, "the top code must give more light than code 0")
        rows.append((v - v[0]) / (v[-1] - v[0]))
    return None, np.stack(rows)


def parse_colour_display(data: dict[str, Any], where: str = "display") -> ColourDisplay:
    """Validate a colour display description (see the module docstring); errors name the field."""
    unknown = set(data) - _FIELDS
    if unknown:
        raise SceneError(f"{where}: {sorted(unknown)[0]}", "unknown field")
    bits = data.get("bit_depth")
    if isinstance(bits, bool) or bits not in (8, 10, 16):
        raise SceneError(f"{where}: bit_depth", f"expected 8, 10 or 16 (got {bits!r})")
    if "primaries" in data and "primary_spectra" in data:
        raise SceneError(where, "give exactly one of primaries and primary_spectra")
    if "primaries" in data:
        matrix, black = _from_chromaticities(data, where)
        source = "chromaticities"
    else:
        matrix, black, source = _from_spectra(data, where)
    dim = [g for i, g in enumerate(GUNS) if not matrix[1, i] > 0]
    if dim:
        raise SceneError(f"{where}: {dim[0]}", "the primary is no brighter than black")
    if np.linalg.cond(matrix) > 1e8:
        raise SceneError(f"{where}: primaries", "singular: the primaries' XYZ are linearly dependent")
    gamma, lut = _transfer(data, where, bits)
    for a in (matrix, black) + ((lut,) if lut is not None else ()):
        a.setflags(write=False)
    return ColourDisplay(matrix, black, bits, gamma=gamma, lut=lut, source=source)


# --------------------------------------------------------------------------- mapping


def grey_xyz(display: ColourDisplay, luminance: np.ndarray) -> np.ndarray:
    """(H, W, 3) XYZ of a grey image (luminance Y) at the display white's chromaticity."""
    return np.asarray(luminance, dtype=np.float64)[..., None] * display.white_direction


def to_xyz_cd(display: ColourDisplay, xyz: np.ndarray, k: float) -> np.ndarray:
    """(…, 3) XYZ (cd/m²) the display should show: black + k·XYZ (not yet limited to its gamut)."""
    return display.black_xyz + k * np.asarray(xyz, dtype=np.float64)


def gun_output(display: ColourDisplay, codes: np.ndarray) -> np.ndarray:
    """(…, 3) relative intensity in [0, 1] of each gun for drive codes (…, 3)."""
    c = np.asarray(codes, dtype=np.int64)
    if display.lut is not None:
        return np.stack([display.lut[i][c[..., i]] for i in range(3)], axis=-1)
    return (c / (display.codes - 1)) ** np.asarray(display.gamma)


def drive_to_xyz(display: ColourDisplay, codes: np.ndarray) -> np.ndarray:
    """(…, 3) XYZ (cd/m²) the display shows for drive codes (…, 3): black + M·g(codes)."""
    return display.black_xyz + gun_output(display, codes) @ display.matrix.T


def _encode(display: ColourDisplay, guns: np.ndarray, dither: bool, seed: int) -> np.ndarray:
    """Drive codes of gun intensities in [0, 1]: nearest code (or dithered: floor of the fractional code + U(0, 1))."""
    top = display.codes - 1
    noise = np.random.default_rng(seed).uniform(0.0, 1.0, guns.shape) if dither else None
    if display.lut is None:
        v = guns ** (1.0 / np.asarray(display.gamma)) * top
        v = np.floor(v + noise) if noise is not None else np.round(v)
        return np.clip(v, 0, top).astype(np.uint16)
    out = np.empty(guns.shape, dtype=np.uint16)
    for i in range(3):
        lut, f = display.lut[i], guns[..., i]
        if noise is not None:
            out[..., i] = np.clip(np.floor(np.interp(f, lut, np.arange(top + 1.0)) + noise[..., i]), 0, top)
            continue
        j = np.clip(np.searchsorted(lut, f), 1, top)
        out[..., i] = np.where(np.abs(lut[j - 1] - f) <= np.abs(lut[j] - f), j - 1, j)
    return out


def xyz_to_drive(
    display: ColourDisplay, xyz_cd: np.ndarray, dither: bool = False, seed: int = 0
) -> tuple[np.ndarray, dict[str, Any]]:
    """(codes (…, 3) uint16, record): the drive codes that show XYZ (cd/m²) ``xyz_cd`` (…, 3).

    Gun intensities ``M⁻¹·(XYZ − black)`` outside [0, 1] (beyond :data:`GAMUT_EPS`) are clipped to it and
    counted: the record gives the number of pixels with a gun below 0, above 1, either (a pixel can be both),
    non-finite pixels (shown black), per gun, and the clipped fraction of all pixels.
    """
    xyz_cd = np.asarray(xyz_cd, dtype=np.float64)
    guns = (xyz_cd - display.black_xyz) @ np.linalg.inv(display.matrix).T
    bad = ~np.isfinite(guns).all(axis=-1)
    guns = np.where(bad[..., None], 0.0, guns)
    below, above = guns < -GAMUT_EPS, guns > 1.0 + GAMUT_EPS
    n = int(np.prod(guns.shape[:-1]))
    out = int(((below | above).any(axis=-1) | bad).sum())
    record = {
        "pixels": n,
        "below_0": int(below.any(axis=-1).sum()),
        "above_1": int(above.any(axis=-1).sum()),
        "out_of_gamut": out,
        "not_finite": int(bad.sum()),
        "per_gun": {
            g: {"below_0": int(below[..., i].sum()), "above_1": int(above[..., i].sum())} for i, g in enumerate(GUNS)
        },
        "clipped_fraction": out / n if n else 0.0,
    }
    return _encode(display, np.clip(guns, 0.0, 1.0), dither, seed), record


# --------------------------------------------------------------------------- 16-bit RGB PNG


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def write_rgb16_png(path: str | Path, codes: np.ndarray) -> None:
    """Write (H, W, 3) codes (at most 65535) as a 16-bit RGB PNG, values unscaled.

    Pillow can neither write these nor read them without dropping to 8 bits: :func:`read_rgb16_png` reads them.
    """
    a = np.ascontiguousarray(codes, dtype=">u2")
    h, w, _ = a.shape
    raw = b"".join(b"\x00" + a[r].tobytes() for r in range(h))
    head = struct.pack(">IIBBBBB", w, h, 16, 2, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", head) + _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b"")
    Path(path).write_bytes(data)


def read_rgb16_png(path: str | Path) -> np.ndarray:
    """(H, W, 3) uint16 codes of a PNG written by :func:`write_rgb16_png` (unfiltered rows only)."""
    data = Path(path).read_bytes()
    pos, head, idat = 8, b"", b""
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        head, idat = (body, idat) if kind == b"IHDR" else (head, idat + body if kind == b"IDAT" else idat)
        pos += 12 + n
    w, h, bits, ctype = struct.unpack(">IIBB", head[:10])
    if (bits, ctype) != (16, 2):
        raise SceneError(str(path), f"not a 16-bit RGB PNG (bit depth {bits}, colour type {ctype})")
    rows = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * 6)
    if np.any(rows[:, 0]):
        raise SceneError(str(path), "filtered PNG rows are not supported")
    return rows[:, 1:].copy().view(">u2").reshape(h, w, 3).astype(np.uint16)
