"""A study's display images: each finished condition's luminance as the drive values of a display.

The image is the reference's (another tier's when there is none, in the order of :data:`DISPLAY_STEMS`),
one per eye for a stereo pair; every image of a study (or of studies run together) shares one scale factor.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scene_ir.ir import EYES
from scene_ir.outputs import atomic_outputs
from scene_ir_app.tiers import TIERS

if TYPE_CHECKING:
    from scene_ir_app.study_runner import StudyResult

__all__ = ["DISPLAY_STEMS", "display_images", "shared_scale", "write_display"]

#: Bundle stems a condition's display image is taken from, first found first: the reference, then the others.
DISPLAY_STEMS = tuple(TIERS[n].stem for n in ("reference", "denoised", "preview", "viewer"))


def _display_sources(folder: Path) -> list[tuple[str, Path]]:
    """(view suffix, image) of a condition's display images: the reference's (the preview's when there is none),
    ``[("", ref.exr)]`` for one camera and ``[(".left", …), (".right", …)]`` for a stereo pair."""
    for stem in DISPLAY_STEMS:
        if (folder / f"{stem}.exr").is_file():
            return [("", folder / f"{stem}.exr")]
        eyes = [(f".{eye}", folder / f"{stem}.{eye}.exr") for eye in EYES]
        if all(p.is_file() for _, p in eyes):
            return eyes
    return []


def display_images(out: Path, results: list[StudyResult]) -> dict[tuple[int, str], list[tuple[str, Path, Any]]]:
    """(study index, condition id) -> its display sources with their luminance, for every finished condition."""
    from scene_ir.images import read_exr

    images = {}
    for i, result in enumerate(results):
        for r in result.rows:
            sources = _display_sources(out / result.folder / r["folder"]) if r["status"] != "failed" else []
            if sources:
                images[(i, r["id"])] = [(v, p, read_exr(p)) for v, p in sources]
    return images


def write_display(out: Path, result: StudyResult, display: Any, scale: float | None = None) -> None:
    """Every finished condition's display image(s) with one scale factor; display.json records the mapping.

    The image is the reference's luminance (the preview's when there is no
    reference), one per eye for a stereo pair (``display.left.png``,
    ``display.right.png``): 16-bit PNG codes for 10- and 16-bit displays,
    dithered 8-bit for 8-bit displays. ``scale`` (cd/m² per scene unit): the
    one several studies share (default: this study's own,
    :func:`scene_ir.display.study_scale`).
    """
    import imageio.v3 as iio

    from scene_ir.display import drive_values, study_scale, to_cd

    images = {cid: srcs for (_, cid), srcs in display_images(out, [result]).items()}
    if not images:
        return
    k = scale if scale is not None else study_scale(display, [img for srcs in images.values() for *_, img in srcs])
    record: dict[str, Any] = {
        "display": display.record(),
        "scale_cd_m2_per_unit": k,
        "mapping": "cd/m2 = black + k * L; k maps the 99.5th percentile of all conditions' luminance to peak white",
        "encoding": "8-bit PNG, dithered (uniform, seeded by condition)"
        if display.bit_depth == 8
        else f"16-bit PNG holding {display.bit_depth}-bit codes unscaled",
        "conditions": {},
    }
    folder = out / result.folder
    with atomic_outputs() as outs:
        for i, r in enumerate(result.rows):
            for view, src, lum in images.get(r["id"], []):
                codes, clipped = drive_values(display, to_cd(display, lum, k), dither=display.bit_depth == 8, seed=i)
                arr = codes.astype(np.uint8 if display.bit_depth == 8 else np.uint16)
                png = f"display{view}.png"
                outs.write(folder / r["folder"] / png, lambda p, a=arr: iio.imwrite(str(p), a, extension=".png"))
                entry = {"png": png, "source": src.name, "clipped_fraction": clipped}
                r.setdefault("display", entry if not view else {})
                if view:
                    r["display"][view[1:]] = entry
            if r["id"] in images:
                record["conditions"][r["id"]] = r["display"]
        text = json.dumps(record, indent=1)
        outs.write(folder / "display.json", lambda p: p.write_text(text, encoding="utf-8"))


def shared_scale(out: Path, results: list[StudyResult], display: Any) -> float | None:
    """One display scale factor for every study's images (the 99.5th percentile over all of them)."""
    from scene_ir.display import study_scale

    images = [img for srcs in display_images(out, results).values() for *_, img in srcs]
    return study_scale(display, images) if images else None
