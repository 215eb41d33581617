"""Image files: float32 linear luminance EXR, 8-bit sRGB PNG, id maps.

Renderer-neutral (OpenEXR and imageio). Luminance stays linear float32 in
EXR; only PNGs are tone-encoded, with the sRGB transfer curve.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import SceneError

__all__ = [
    "srgb_encode",
    "srgb_decode",
    "to_srgb8",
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


def read_exr_channels(path: Path | str) -> dict[str, np.ndarray]:
    """All channels of an EXR as float32 arrays."""
    exr = _openexr()
    p = Path(path)
    if not p.is_file():
        raise SceneError(str(p), "no such file")
    try:
        with exr.File(str(p)) as f:
            return {k: np.asarray(c.pixels, dtype=np.float32) for k, c in f.channels().items()}
    except Exception as exc:
        raise SceneError(str(p), f"not a readable EXR file ({exc})") from None


def read_exr(path: Path | str, channel: str = "Y") -> np.ndarray:
    """Read one channel of an EXR as float32 (H, W)."""
    chans = read_exr_channels(path)
    if channel not in chans:
        raise SceneError(str(path), f"has no {channel!r} channel (has {', '.join(chans)})")
    return chans[channel]


def write_png(path: Path | str, luminance: np.ndarray) -> None:
    """Write linear luminance as an 8-bit sRGB-encoded greyscale PNG."""
    import imageio.v3 as iio

    iio.imwrite(str(path), to_srgb8(luminance), extension=".png")


def write_ids_png(path: Path | str, ids: np.ndarray) -> None:
    """Write an id map as a greyscale PNG of raw ids (8-bit up to 255 objects, else 16-bit)."""
    import imageio.v3 as iio

    dtype = np.uint8 if ids.max(initial=0) < 256 else np.uint16
    iio.imwrite(str(path), ids.astype(dtype), extension=".png")
