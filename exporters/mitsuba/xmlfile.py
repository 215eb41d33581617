"""The Mitsuba XML scene file, with each check grid as a small float32 EXR beside it.

``mitsuba.load_file`` renders it to the same image as the dict for the same
seed (load it with ``optimize=False``, see :func:`exporters.mitsuba.load`).

Mitsuba's XML names built-in plugins only, so a scene with reflected lighting (rendered by our
``stimuluspath`` integrator) is written without it, with ``path``, and the record says so.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.colour import require_grey
from scene_ir.ir import Scene, replace
from scene_ir.outputs import atomic_outputs
from scene_ir.records import Approximation, ApproximationRecord
from scene_ir.views import reflected_approximations

from .scene import to_live, to_mitsuba_dict
from .variant import resolve_variant, variant_scope

__all__ = ["write_xml", "write"]


def write_xml(scene: Scene, path: str | os.PathLike[str], *, variant: str | None = None, **options: Any) -> list[Path]:
    """Write ``scene`` as a Mitsuba XML file; check grids go to ``<stem>_textures/<name>.exr``.

    ``variant``: the one whose parser writes the file (None: the active one, ``auto`` when none is);
    ``options``: :func:`exporters.mitsuba.to_mitsuba_dict`'s. All files appear together or not at all.
    Returns the paths written.
    """
    require_grey(scene, "the Mitsuba XML writer", "writes")  # colour renders through the reference only (#25)
    path = Path(path)
    tex_dir = path.with_name(path.stem + "_textures")
    grids = [s for s in scene.shapes if not s.material.is_uniform]
    rel = {s.name: f"{tex_dir.name}/{s.name}.exr" for s in grids}
    plain = to_mitsuba_dict(replace(scene, reflected_lighting=None), textures=rel, **options)
    written: list[Path] = []
    with variant_scope(resolve_variant(variant)) as mi, atomic_outputs() as outs:
        for s in grids:
            arr = np.ascontiguousarray(s.material.grid, dtype=np.float32)
            written.append(outs.write(tex_dir / f"{s.name}.exr", lambda p, a=arr: _write_exr_mi(mi, a, p)))
        parsed = mi.parser.parse_dict(mi.parser.ParserConfig(mi.variant()), to_live(plain, mi))
        written.append(outs.write(path, lambda p: mi.parser.write_file(parsed, str(p))))
    return written


#: What the XML file does differently from the IR, registered per kind (:class:`ApproximationRecord`).
RECORD = ApproximationRecord("Mitsuba XML")


def write(scene: Scene, path: str | os.PathLike[str]) -> list[Approximation]:
    """Write the Mitsuba XML scene (see :func:`write_xml`); returns the approximations record."""
    write_xml(scene, path)
    return RECORD(scene)


@RECORD.entry(scene=lambda s: s.reflected_lighting is not None)
def _reflected_approximation(scene: Scene) -> list[Approximation]:
    """The record's entry for a scene with reflected lighting."""
    return reflected_approximations(
        scene,
        "left out: Mitsuba's XML names built-in plugins only, and the stimuluspath integrator that renders it "
        "is ours; the file is rendered with path",
        f"{', '.join(scene.reflected_lighting.objects)} reflect the scene's own lighting in this file; "
        "`scene-ir render` of the scene file renders the reflected lighting exactly",
    )


@RECORD.entry()
def _float32(scene: Scene) -> list[Approximation]:
    return [
        Approximation(
            "check-grids",
            "check grids",
            "float32 EXR textures beside the XML (Mitsuba's precision)",
            "float32 rounding, relative error < 6e-8",
        ),
        Approximation("transforms", "transforms", "Mitsuba stores transforms as float32", "float32 rounding"),
    ]


def _write_exr_mi(mi: Any, arr: np.ndarray, p: Path) -> None:
    # Mitsuba picks the format from the extension: write to a .exr name, then move.
    tmp = p.with_name(p.name + ".exr")
    mi.Bitmap(arr).write(str(tmp))
    os.replace(tmp, p)
