"""Physically based materials (glTF metallic-roughness, UsdPreviewSurface) → IR ``Diffuse`` / ``Plastic`` / emitter.

Exact where the models agree:

* no specular layer (glTF ``KHR_materials_specular`` factor 0, or ``ior`` 1, or a UsdPreviewSurface
  specular colour 0) is Lambertian: ``Diffuse``, at any roughness;
* a black base, roughness 0 and metallic 0 is a smooth dielectric over black: ``Plastic`` with the file's
  ior (glTF's default 1.5).

Recorded where they differ: glTF's "matte" (roughness 1 with the default specular layer) keeps a rough
dielectric specular of F0 = ((ior − 1)/(ior + 1))², about 4%, which is dropped; a smooth coat over a
non-black base is mixed without the internal reflections Mitsuba's ``plastic`` models. Refused, unless
``approximate``: metals, intermediate roughness, partial specular weights, transparency, unlit materials
and extensions the IR has no model for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .checks import grey
from .shapes import Refused
from .source import SourceMaterial

__all__ = ["Surface", "classify"]


@dataclass(frozen=True)
class Surface:
    """What a material is in the IR: ``kind``, the base ``factor`` (linear Rec. 709 RGB, multiplies textures and
    vertex colours), the coat's indices, the emitted ``radiance`` (linear RGB), a description and the
    approximations made."""

    kind: Literal["diffuse", "plastic", "emitter"]
    factor: tuple[float, float, float] = (1.0, 1.0, 1.0)
    int_ior: float = 1.5
    ext_ior: float = 1.0
    radiance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    desc: str = ""
    notes: list[str] = field(default_factory=list)


def _f0(ior: float) -> float:
    return ((ior - 1.0) / (ior + 1.0)) ** 2


def _ior_of_f0(f0: float) -> float:
    r = math.sqrt(f0)
    return (1.0 + r) / (1.0 - r)


def _refuse_or_note(cond: bool, approximate: bool, refusal: str, note: str, notes: list[str]) -> None:
    if not cond:
        return
    if not approximate:
        raise Refused(refusal + " (import with --approximate to map it to the nearest scene-ir material)")
    notes.append(note)


def _gates(m: SourceMaterial, approximate: bool, notes: list[str]) -> None:
    who = f"material '{m.name}'"
    for feat in m.unsupported:
        _refuse_or_note(
            True, approximate, f"{who} uses {feat}, which scene-ir does not model", f"{who}: {feat} dropped", notes
        )
    if m.unlit:
        raise Refused(f"{who} is unlit (KHR_materials_unlit): it has no physical reflectance to import")
    _refuse_or_note(
        m.opacity < 1.0,
        approximate,
        f"{who} has opacity {m.opacity:g} (scene-ir surfaces are opaque)",
        f"{who}: opacity {m.opacity:g} read as opaque",
        notes,
    )


def _specular(m: SourceMaterial) -> tuple[float, float]:
    """(specular weight, ior) of the dielectric layer; weight 0 means none."""
    if m.specular_color is not None:  # UsdPreviewSurface specular workflow: F0 is the colour
        f0 = grey(m.specular_color, f"material '{m.name}' specularColor")
        return (0.0, 1.0) if f0 <= 0.0 else (1.0, _ior_of_f0(min(f0, 0.999)))
    if m.specular <= 0.0 or m.ior <= 1.0:
        return 0.0, 1.0
    return m.specular, m.ior


def _rgb(c) -> tuple[float, float, float]:
    return tuple(float(x) for x in np.asarray(c, dtype=np.float64)[:3])


def _show(c: tuple[float, float, float]) -> str:
    return f"{c[0]:.4g}" if c[0] == c[1] == c[2] else "(" + ", ".join(f"{x:.4g}" for x in c) + ")"


def _plastic(base: tuple[float, float, float], ior: float, exact: dict[str, float], notes: list[str]) -> Surface:
    """A smooth coat of relative index ``ior`` (the medium outside: scene-ir's own ext_ior, else 1)."""
    ext = float(exact.get("ext_ior", 1.0))
    if not (math.isfinite(ext) and ext >= 1.0):  # one bad number, one line (int_ior follows from it)
        raise Refused(f"scene-ir's record gives an ext_ior of {ext:g}; an index of refraction must be >= 1")
    desc = f"plastic (smooth dielectric, ior {ior * ext:.6g}/{ext:.6g})"
    return Surface("plastic", factor=base, int_ior=ior * ext, ext_ior=ext, desc=desc, notes=notes)


def classify(m: SourceMaterial, approximate: bool = False) -> Surface:
    """The IR surface for material ``m``, or :class:`Refused` (see the module docstring)."""
    notes: list[str] = []
    who = f"material '{m.name}'"
    _gates(m, approximate, notes)
    emission = _rgb(m.emission)
    exact = dict(m.exact)
    if "radiance" in exact and all(math.isclose(exact["radiance"], e, rel_tol=1e-6) for e in emission):
        emission = (float(exact["radiance"]),) * 3  # a scene-ir file: the float64 value beside the float32 colour
    base = _rgb(m.base_color)
    if max(emission) > 0.0:
        if max(base) > 0.0:
            notes.append(f"{who}: emitter's base colour {_show(base)} dropped (a scene-ir light reflects nothing)")
        return Surface("emitter", radiance=emission, desc=f"emitter, radiance {_show(emission)}", notes=notes)
    weight, ior = _specular(m)
    if m.metallic > 0.0:
        _refuse_or_note(
            True,
            approximate,
            f"{who} is a metal (metallic {m.metallic:g}): scene-ir models diffuse and plastic surfaces",
            f"{who}: metallic {m.metallic:g} read as a dielectric",
            notes,
        )
    if "plastic" in exact and m.roughness <= 0.0 and m.metallic <= 0.0:  # scene-ir's own plastic, any ior
        return _plastic(base, m.ior if m.specular_color is None else ior, exact, notes)
    if weight == 0.0:
        return Surface("diffuse", factor=base, desc="Lambertian (no specular layer)", notes=notes)
    _refuse_or_note(
        weight < 1.0,
        approximate,
        f"{who} has specular weight {weight:g} (between 0 and 1)",
        f"{who}: specular weight {weight:g} read as 1",
        notes,
    )
    smooth = m.roughness <= 0.0 or (approximate and m.roughness < 0.5)
    rough = m.roughness >= 1.0 or (approximate and m.roughness >= 0.5)
    if not (smooth or rough):
        raise Refused(
            f"{who} has roughness {m.roughness:g}: scene-ir models roughness 0 (a smooth coat, plastic) or a "
            "Lambertian surface (import with --approximate to map it to the nearest)"
        )
    if 0.0 < m.roughness < 1.0:
        notes.append(f"{who}: roughness {m.roughness:g} read as {0 if smooth else 1}")
    if rough:
        notes.append(
            f"{who}: rough dielectric specular layer dropped (F0 = {_f0(ior):.2%} at normal incidence, "
            f"ior {ior:g}); read as Lambertian"
        )
        return Surface("diffuse", factor=base, desc="Lambertian (rough specular dropped)", notes=notes)
    if max(base) > 0.0 and "plastic" not in exact:
        notes.append(
            f"{who}: smooth coat over base {_show(base)}: the file's model mixes the layers without the "
            "internal reflections of scene-ir's plastic"
        )
    return _plastic(base, ior, exact, notes)
