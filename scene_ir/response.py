"""The comparison patch's response, renderer-neutral: which patch, and the image at any of its albedos.

A render split by k, the number of diffuse reflections off the comparison patch
(:mod:`exporters.mitsuba.stimulus`), gives images C_k; the image with the
patch at albedo α is I(α) = Σ_k C_k · r^k with r = α/α₀, α₀ the patch's albedo
when rendered. The last channel holds k ≥ its index, lumped, and is scaled by
r^index (exact when those paths are negligible, as for a flat patch they are:
a path must leave and come back to it between two of its reflections).

**Colour.** A colour response (its record has ``split``) holds, per bin k, components m: one per film band
(``Y``; ``R``, ``G``, ``B`` of an rgb variant) or, in a spectral render, one per (box band j of N over
360–830 nm, film response S_f). :func:`colour_factors` gives each (k, m) its factor for a patch reflectance
R: (ρ_c/ρ0_c)^k per RGB channel (exact: an rgb variant multiplies channel-wise), and in bands the S_f-weighted
average of (R/R0)^k over band j on the 1 nm grid (exact for R = R0; otherwise exact up to the light's variation
within a band, the banding error). :func:`synthesize_colour` sums C·factor into film bands and maps them to the
render's channels by the record's matrix (the render's own exact linear map).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError
from .ir import Diffuse, Scene

__all__ = [
    "comparison_patch",
    "patch_value",
    "check_albedo",
    "parse_reflectance",
    "value_json",
    "colour_factors",
    "synthesize",
    "synthesize_batches",
    "synthesize_colour",
    "band_of",
    "RESPONSE_BANDS",
]

#: Box bands of a spectral response over 360–830 nm (29.4 nm each): the banding error with ColorChecker patches
#: is ΔE00 ≤ 0.09 under D65, ≤ 0.36 under A (docs/colour.md).
RESPONSE_BANDS = 16
#: Film response function -> (cmfs table, column) (the specfilm's bands, :mod:`exporters.mitsuba.channels`).
_SRFS = {"X": ("xyz", 0), "Y": ("xyz", 1), "Z": ("xyz", 2), "L": ("lms", 0), "M": ("lms", 1), "S": ("lms", 2)}
#: A spectrum's RGB on an RGB response: the linear Rec. 709 RGB of its XYZ under the equal-energy white.
SPECTRUM_AS_RGB = "spectrum on an RGB response: its linear Rec. 709 RGB under the equal-energy white (E = 1)"


def comparison_patch(scene: Scene) -> tuple[str, float]:
    """Name and albedo α₀ of the scene's one comparison patch (a shape of uniform Diffuse material, α₀ > 0).

    Any shape will do: the split by reflections off the patch only needs its albedo to scale every
    reflection the same way, which a uniform Lambertian material does whatever its shape. A colour patch
    gives its luminous albedo Y (each of its channels or bands must be > 0: :func:`patch_value`).
    """
    name, value = patch_value(scene)
    from .colour import luminance

    return name, luminance(value)


def patch_value(scene: Scene) -> tuple[str, Any]:
    """Name and IR reflectance value (a number, RGB or a spectrum) of the scene's one comparison patch."""
    patches = [o for o in scene.objects if o.role == "comparison_patch"]
    if len(patches) != 1:
        raise SceneError("comparison response", f"needs one object of role comparison_patch (found {len(patches)})")
    p = patches[0]
    mat = getattr(p, "material", None)
    if not isinstance(mat, Diffuse) or not mat.is_uniform:
        raise SceneError(p.label, "the comparison patch must be a shape of uniform Diffuse material")
    value = mat.reflectance
    from .colour import is_grey

    if is_grey(value):
        albedo = float(value)
        if not albedo > 0:
            raise SceneError(p.label, f"the comparison patch's albedo must be > 0 to scale it (got {albedo:g})")
        return p.name, albedo
    parts = value.in_space("linear-rec709") if value.model == "rgb" else value.on_grid()
    if not np.all(parts > 0):
        what = "RGB channel (in linear Rec. 709)" if value.model == "rgb" else "wavelength of 360-830 nm"
        raise SceneError(p.label, f"the comparison patch's reflectance must be > 0 in every {what} to scale it")
    return p.name, value


def check_albedo(albedo: float) -> float:
    """``albedo`` as a float, or a one-line :class:`SceneError` outside [0, 1]."""
    a = float(albedo)
    if not (math.isfinite(a) and 0.0 <= a <= 1.0):
        raise SceneError("--albedo", f"must be in [0, 1] (got {albedo})")
    return a


def synthesize(channels: np.ndarray, albedo: float, albedo0: float) -> np.ndarray:
    """I(α) = Σ_k C_k · (α/α₀)^k of channels (..., K, H, W) (C0 … C_{K−1}), float32 (..., H, W)."""
    c = np.asarray(channels, dtype=np.float32)
    r = np.float32(check_albedo(albedo) / albedo0)
    out = c[..., -1, :, :].copy()
    for k in range(c.shape[-3] - 2, -1, -1):  # Horner: C0 + r (C1 + r (C2 + ...))
        out *= r
        out += c[..., k, :, :]
    return out


def synthesize_batches(batches: np.ndarray, albedo: float, albedo0: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel mean and standard error of I(α) from (B, K, H, W) batches (B ≥ 2), float32 (H, W) each."""
    b = synthesize(batches, albedo, albedo0).astype(np.float64)
    if len(b) < 2:
        raise SceneError("comparison response", "needs at least 2 batches for standard errors")
    mean = b.mean(axis=0)
    se = b.std(axis=0, ddof=1) / math.sqrt(len(b))
    return mean.astype(np.float32), se.astype(np.float32)


def parse_reflectance(text: str, where: str = "--reflectance") -> Any:
    """A reflectance from the command line: ``0.4``, ``r,g,b`` (linear Rec. 709), JSON as in a scene file
    (``{"rgb": [...], "space": ...}``, ``{"spectrum": [[nm, v], ...]}``) or the name of a file holding that JSON."""
    from pydantic import TypeAdapter, ValidationError

    from .colour import Reflectance

    raw = text.strip()
    obj: Any = None
    if raw[:1] in ("{", "["):
        obj = _json(raw, text, where)
    else:
        try:
            obj = [float(x) for x in raw.split(",")]
        except ValueError:
            if not Path(raw).is_file():
                raise SceneError(where, f"is a number, r,g,b, JSON or a JSON file (no such file {raw!r})") from None
            obj = _json(Path(raw).read_text(encoding="utf-8", errors="replace"), text, where)
    if isinstance(obj, list):
        if len(obj) not in (1, 3):
            raise SceneError(where, f"is one number or three (r,g,b) (got {len(obj)})")
        obj = obj[0] if len(obj) == 1 else {"rgb": obj}
    if isinstance(obj, (int, float)) and not isinstance(obj, bool):
        if not (math.isfinite(obj) and 0.0 <= obj <= 1.0):
            raise SceneError(where, f"must be in [0, 1] (got {obj})")
        return float(obj)
    try:
        return TypeAdapter(Reflectance).validate_python(obj)
    except ValidationError as exc:
        e = exc.errors()[0]
        loc = ".".join(str(x) for x in e["loc"] if not str(x).endswith(("-value", "-spectrum")))
        raise SceneError(where, f"{loc + ': ' if loc else ''}{e['msg']}") from None


def _json(raw: str, text: str, where: str) -> Any:
    try:
        return json.loads(raw)
    except ValueError:
        raise SceneError(where, f"is not valid JSON ({text[:60]!r})") from None


def value_json(value: Any) -> Any:
    """A reflectance value as the JSON a scene file has."""
    from .colour import is_grey

    return float(value) if is_grey(value) else value.model_dump(mode="json")


def band_of(bands: int) -> np.ndarray:
    """Box band index (0 … bands−1) of each wavelength of :data:`scene_ir.colour.GRID_NM`."""
    from .colour import GRID_NM

    width = (GRID_NM[-1] - GRID_NM[0]) / bands
    return np.clip(np.floor((GRID_NM - GRID_NM[0]) / width).astype(int), 0, bands - 1)


def _rgb(value: Any, record: dict) -> tuple[np.ndarray, list[str]]:
    """Linear Rec. 709 RGB of a reflectance on an RGB response, and the approximations made."""
    from .colour import GRID_NM, integrate, is_grey, rgb_to_xyz

    if is_grey(value):
        return np.full(3, float(value)), []
    if value.model == "rgb":
        return np.asarray(value.in_space("linear-rec709"), dtype=np.float64), []
    m = rgb_to_xyz("linear-rec709")
    white = np.linalg.solve(m, integrate(np.ones_like(GRID_NM)))
    return np.linalg.solve(m, integrate(value.on_grid())) / white, [SPECTRUM_AS_RGB]


def _on_grid(value: Any, where: str) -> np.ndarray:
    from .colour import is_grey, spectrum_on_grid

    if not is_grey(value) and value.model == "rgb":
        raise SceneError(
            where, "is RGB but the response is spectral (per band): give a grey value or a spectrum {'spectrum': ...}"
        )
    return spectrum_on_grid(value)


def colour_factors(record: dict, value: Any, where: str = "--reflectance") -> tuple[np.ndarray, list[str]]:
    """(K, M) factors of a colour response's components for the patch at reflectance ``value``, and the
    approximations made (one line each); module docstring."""
    from .colour import cmfs, is_grey

    k = np.arange(len(record["channels"]), dtype=np.float64)[:, None]
    value0 = record["reflectance0"]
    split = record["split"]
    if split == "Y":
        if not is_grey(value):
            raise SceneError(
                where,
                "the response is luminance (film Y): give a grey value, or render the scene "
                "with an RGB patch or in a spectral variant for a colour patch",
            )
        return (float(value) / float(value0)) ** k * np.ones((1, 1)), []
    if split == "RGB":
        rho, approx = _rgb(value, record)
        rho0, _ = _rgb(parse_reflectance(json.dumps(value0), "reflectance0"), record)
        return (rho / rho0)[None, :] ** k, approx
    ratio = _on_grid(value, where) / _on_grid(parse_reflectance(json.dumps(value0), "reflectance0"), "reflectance0")
    band = band_of(int(record["bands"]))
    out = []
    for kk in range(len(record["channels"])):
        rk = ratio**kk
        row = []
        for j in range(int(record["bands"])):
            inside = band == j
            for f in record["film_bands"]:
                table, col = _SRFS[f]
                w = cmfs(table)[inside, col]
                row.append(float((w * rk[inside]).sum() / w.sum()) if w.sum() > 0 else float(rk[inside].mean()))
        out.append(row)
    return np.asarray(out), []


def synthesize_colour(batches: np.ndarray, record: dict, factors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The render's channels (…, C, H, W) and Y (…, H, W), float64, at the ``factors`` (:func:`colour_factors`)
    from a colour response's batches (…, K, M, H, W)."""
    c = np.asarray(batches, dtype=np.float64)
    film_bands = list(record["film_bands"])
    comps = record["components"]
    onehot = np.zeros((len(comps), len(film_bands)))
    for m, name in enumerate(comps):
        onehot[m, film_bands.index(name[-1])] = 1.0
    film = np.einsum("...kmhw,km,mf->...fhw", c, factors, onehot)
    to = np.asarray(record["to_channels"], dtype=np.float64)  # (F, 1 + C): Y, then the channels
    out = np.einsum("...fhw,fc->...chw", film, to)
    return out[..., 1:, :, :], out[..., 0, :, :]
