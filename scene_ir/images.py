"""Image files: float32 linear luminance (or colour) EXR, 8-bit sRGB PNG, id maps.

Renderer-neutral (OpenEXR and imageio). Luminance and colour channels stay linear float32 in
EXR; only PNGs are tone-encoded, with the sRGB transfer curve. A colour PNG is display sRGB:
X, Y, Z or linear Rec. 709 R, G, B → linear Rec. 709 (:func:`display_rgb`) → clipped to [0, 1] →
sRGB-encoded → 8-bit RGB.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import SceneError

__all__ = [
    "srgb_encode",
    "srgb_decode",
    "to_srgb8",
    "display_rgb",
    "write_exr",
    "read_exr",
    "write_exr_channels",
    "read_exr_channels",
    "write_png",
    "write_ids_png",
]


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB encoding of linear values (clipped to [0, 1])."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """Inverse of :func:`srgb_encode` on [0, 1]."""
    e = np.asarray(encoded, dtype=np.float64)
    return np.where(e <= 0.04045, e / 12.92, np.power((e + 0.055) / 1.055, 2.4))


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """8-bit sRGB codes of linear luminance (values above 1 clip to 255)."""
    return np.round(srgb_encode(linear) * 255.0).astype(np.uint8)


def display_rgb(channels: tuple[str, ...], colour: np.ndarray) -> np.ndarray | None:
    """(H, W, 3) linear Rec. 709 RGB of a (C, H, W) image of ``channels`` (X, Y, Z or R, G, B), unclipped.

    None for channels that give no XYZ (L, M, S): such an image is shown by its Y.
    """
    c = np.asarray(colour, dtype=np.float64)
    if all(k in channels for k in "RGB"):
        return np.stack([c[channels.index(k)] for k in "RGB"], axis=-1)
    if all(k in channels for k in "XYZ"):
        from .colour import rgb_to_xyz

        xyz = np.stack([c[channels.index(k)] for k in "XYZ"], axis=-1)
        return xyz @ np.linalg.inv(rgb_to_xyz("linear-rec709")).T
    return None


def _openexr():
    try:
        import OpenEXR
    except ImportError:  # pragma: no cover
        raise SceneError("OpenEXR", "not installed; run: pip install openexr") from None
    return OpenEXR


def write_exr(path: Path | str, luminance: np.ndarray, extra_channels: dict[str, np.ndarray] | None = None) -> None:
    """Write (H, W) linear luminance as a float32 EXR with a single ``Y`` channel
    (plus any ``extra_channels``, e.g. a standard error, as float32)."""
    exr = _openexr()
    chans = {"Y": np.ascontiguousarray(luminance, dtype=np.float32)}
    for k, v in (extra_channels or {}).items():
        chans[k] = np.ascontiguousarray(v, dtype=np.float32)
    header = {"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage}
    with exr.File(header, chans) as f:
        f.write(str(path))


def write_exr_channels(path: Path | str, channels: dict[str, np.ndarray]) -> None:
    """Write several float32 channels (e.g. independent batches B0, B1, ...) to one EXR."""
    exr = _openexr()
    chans = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in channels.items()}
    with exr.File({"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage}, chans) as f:
        f.write(str(path))


def read_exr_channels(path: Path | str, *, separate: bool = False) -> dict[str, np.ndarray]:
    """All channels of an EXR as float32 arrays.

    OpenEXR joins ``R``, ``G``, ``B`` (``A``) into one (H, W, 3|4) ``RGB``/``RGBA`` entry unless ``separate``,
    which gives every channel (H, W) under its own name (a colour bundle's files).
    """
    exr = _openexr()
    p = Path(path)
    if not p.is_file():
        raise SceneError(str(p), "no such file")
    try:
        with exr.File(str(p), separate_channels=separate) as f:
            return {k: np.asarray(c.pixels, dtype=np.float32) for k, c in f.channels().items()}
    except Exception as exc:
        raise SceneError(str(p), f"not a readable EXR file ({exc})") from None


def read_exr(path: Path | str, channel: str = "Y") -> np.ndarray:
    """Read one channel of an EXR as float32 (H, W)."""
    chans = read_exr_channels(path, separate=True)
    if channel not in chans:
        raise SceneError(str(path), f"has no {channel!r} channel (has {', '.join(chans)})")
    return chans[channel]


def write_png(path: Path | str, luminance: np.ndarray) -> None:
    """Write linear luminance (H, W) as an 8-bit sRGB-encoded greyscale PNG, or linear Rec. 709 RGB (H, W, 3)
    (:func:`display_rgb`) as an 8-bit sRGB PNG; values are clipped to [0, 1]."""
    import imageio.v3 as iio

    iio.imwrite(str(path), to_srgb8(luminance), extension=".png")


def write_ids_png(path: Path | str, ids: np.ndarray) -> None:
    """Write an id map as a greyscale PNG of raw ids (8-bit up to 255 objects, else 16-bit)."""
    import imageio.v3 as iio

    dtype = np.uint8 if ids.max(initial=0) < 256 else np.uint16
    iio.imwrite(str(path), ids.astype(dtype), extension=".png")
