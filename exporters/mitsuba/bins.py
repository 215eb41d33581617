"""The comparison response's bins and their AOV names, without Mitsuba: what :mod:`.stimulus` (the integrator,
which imports Mitsuba) and :mod:`.response` (which names the files) share, so that importing the response module
does not load the renderer."""

from __future__ import annotations

__all__ = ["BAND_NM", "CHANNELS", "SPLITS", "split_names"]

#: AOV names: light of the paths with k = 0, 1, 2 and ≥ 3 diffuse reflections off the comparison patch.
CHANNELS = ("C0", "C1", "C2", "C3")
#: How the AOVs split each bin: luminance, per RGB channel, or per (box band, response function).
SPLITS = ("Y", "RGB", "bands")
#: Wavelength range of the box bands, nm (Mitsuba's spectral range, :data:`scene_ir.colour.GRID_NM`'s ends).
BAND_NM = (360.0, 830.0)


def split_names(split: str, bands: int = 0, srfs: tuple[str, ...] = ()) -> list[str]:
    """The AOV names of a ``split``: C0 … C3; C0_R, C0_G, …; or C0_b00X, C0_b00Y, … (bin, band, response)."""
    if split == "Y":
        return list(CHANNELS)
    if split == "RGB":
        return [f"{c}_{x}" for c in CHANNELS for x in "RGB"]
    return [f"{c}_b{j:02d}{f}" for c in CHANNELS for j in range(bands) for f in srfs]
