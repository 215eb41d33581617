"""A study's display images: each finished condition's image as the drive values of a display.

The image is the reference's (another tier's when there is none, in the order of :data:`DISPLAY_STEMS`),
one per eye for a stereo pair; every image of a study (or of studies run together) shares one scale factor.
A grey display shows luminance (a colour image's Y only); a colour display (:mod:`scene_ir.display_colour`)
shows XYZ (a grey image at the display white's chromaticity). An EXR with channels ``X``, ``Y``, ``Z`` (or
linear Rec. 709 ``R``, ``G``, ``B``) is a colour image.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scene_ir.ir import EYES
from scene_ir.outputs import atomic_outputs
from scene_ir.result import RenderResult
from scene_ir_app.tiers import TIERS

if TYPE_CHECKING:
    from scene_ir_app.study_runner import StudyResult

__all__ = [
    "DISPLAY_STEMS",
    "display_images",
    "read_display_source",
    "result_xyz",
    "drive_image",
    "shared_scale",
    "write_display",
]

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


def read_display_source(path: Path) -> RenderResult:
    """A display source EXR as a result: grey (its ``Y``), or colour when it has ``X, Y, Z`` or ``R, G, B``."""
    from scene_ir.colour import rgb_to_xyz
    from scene_ir.images import read_exr, read_exr_channels

    chans = read_exr_channels(path)
    for names in (("X", "Y", "Z"), ("R", "G", "B")):
        if all(n in chans for n in names):
            colour = np.stack([chans[n] for n in names])
            lum = chans["Y"] if "Y" in chans else np.tensordot(rgb_to_xyz("linear-rec709")[1], colour, 1)
            return RenderResult(luminance=lum.astype(np.float32), channels=names, colour=colour, name=path.name)
    return RenderResult(luminance=read_exr(path), name=path.name)


def display_images(
    out: Path, results: list[StudyResult]
) -> dict[tuple[int, str], list[tuple[str, Path, RenderResult]]]:
    """(study index, condition id) -> its display sources with their image, for every finished condition."""
    images = {}
    for i, result in enumerate(results):
        for r in result.rows:
            sources = _display_sources(out / result.folder / r["folder"]) if r["status"] != "failed" else []
            if sources:
                images[(i, r["id"])] = [(v, p, read_display_source(p)) for v, p in sources]
    return images


def result_xyz(result: RenderResult) -> np.ndarray | None:
    """(H, W, 3) XYZ (scene units) of a colour result (``X, Y, Z`` or linear Rec. 709 ``R, G, B``), else None."""
    from scene_ir.colour import rgb_to_xyz

    if result.colour is None:
        return None
    if all(n in result.channels for n in "XYZ"):
        return np.stack([result.channel(n) for n in "XYZ"], axis=-1).astype(np.float64)
    if all(n in result.channels for n in "RGB"):
        rgb = np.stack([result.channel(n) for n in "RGB"], axis=-1).astype(np.float64)
        return rgb @ rgb_to_xyz("linear-rec709").T
    return None


def drive_image(display: Any, result: RenderResult, k: float, seed: int = 0) -> tuple[np.ndarray, dict[str, Any]]:
    """(codes, record) of one image on a display with scale ``k`` (cd/m² per scene unit).

    Grey display: (H, W) codes of the luminance (a colour image's Y only, said in ``note``). Colour display:
    (H, W, 3) codes of its XYZ (a grey image, or one whose channels have no XYZ, at the display white's
    chromaticity, said in ``note``), with the out-of-gamut counts. 8-bit displays are dithered (seeded).
    """
    from scene_ir.display import ColourDisplay, drive_values, to_cd
    from scene_ir.display_colour import grey_xyz, to_xyz_cd, xyz_to_drive

    dither = display.bit_depth == 8
    xyz = result_xyz(result)
    if not isinstance(display, ColourDisplay):
        codes, clipped = drive_values(display, to_cd(display, result.luminance, k), dither=dither, seed=seed)
        entry: dict[str, Any] = {"clipped_fraction": clipped}
        if result.colour is not None:
            entry["note"] = f"grey display: the image's Y only (its {', '.join(result.channels)} colour is dropped)"
        return codes, entry
    note = None
    if xyz is None:
        xyz = grey_xyz(display, result.luminance)
        wx, wy = display.record()["white_xy"]
        why = "grey image" if result.colour is None else f"no XYZ in channels {', '.join(result.channels)}: Y only"
        note = f"{why}, shown at the display white's chromaticity (x, y) = ({wx:.4f}, {wy:.4f})"
    codes, gamut = xyz_to_drive(display, to_xyz_cd(display, xyz, k), dither=dither, seed=seed)
    entry = {"clipped_fraction": gamut.pop("clipped_fraction"), "out_of_gamut": gamut}
    if note:
        entry["note"] = note
    return codes, entry


def _record(display: Any, k: float) -> dict[str, Any]:
    """display.json's head: the display, the scale and how the images were made."""
    from scene_ir.display import ColourDisplay

    colour = isinstance(display, ColourDisplay)
    if colour:
        mapping = (
            "XYZ cd/m2 = black + k * XYZ; guns = M^-1 (XYZ cd/m2 - black), clipped to [0, 1] and counted per condition; "
            "k maps the 99.5th percentile of all conditions' Y to the white's luminance"
        )
    else:
        mapping = "cd/m2 = black + k * L; k maps the 99.5th percentile of all conditions' luminance to peak white"
    kind = "RGB " if colour else ""
    return {
        "display": display.record(),
        "scale_cd_m2_per_unit": k,
        "mapping": mapping,
        "encoding": f"8-bit {kind}PNG, dithered (uniform, seeded by condition)"
        if display.bit_depth == 8
        else f"16-bit {kind}PNG holding {display.bit_depth}-bit codes unscaled",
        "conditions": {},
    }


def _png_writer(arr: np.ndarray) -> Any:
    """A writer of drive codes: 8-bit grey or RGB, 16-bit grey (imageio) or 16-bit RGB (our own encoder)."""
    import imageio.v3 as iio

    from scene_ir.display_colour import write_rgb16_png

    if arr.ndim == 3 and arr.dtype == np.uint16:
        return lambda p: write_rgb16_png(p, arr)
    return lambda p: iio.imwrite(str(p), arr, extension=".png")


def write_display(out: Path, result: StudyResult, display: Any, scale: float | None = None) -> None:
    """Every finished condition's display image(s) with one scale factor; display.json records the mapping.

    The image is the reference's (the preview's when there is no reference),
    one per eye for a stereo pair (``display.left.png``, ``display.right.png``):
    16-bit PNG codes for 10- and 16-bit displays (RGB for a colour display),
    dithered 8-bit for 8-bit displays (:func:`drive_image`). ``scale`` (cd/m²
    per scene unit): the one several studies share (default: this study's own,
    :func:`scene_ir.display.study_scale`).
    """
    from scene_ir.display import study_scale

    images = {cid: srcs for (_, cid), srcs in display_images(out, [result]).items()}
    if not images:
        return
    lums = [img.luminance for srcs in images.values() for *_, img in srcs]
    k = scale if scale is not None else study_scale(display, lums)
    record = _record(display, k)
    folder = out / result.folder
    with atomic_outputs() as outs:
        for i, r in enumerate(result.rows):
            for view, src, img in images.get(r["id"], []):
                codes, drive = drive_image(display, img, k, seed=i)
                arr = codes.astype(np.uint8 if display.bit_depth == 8 else np.uint16)
                png = f"display{view}.png"
                outs.write(folder / r["folder"] / png, _png_writer(arr))
                entry = {"png": png, "source": src.name, **drive}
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

    images = [img.luminance for srcs in display_images(out, results).values() for *_, img in srcs]
    return study_scale(display, images) if images else None
