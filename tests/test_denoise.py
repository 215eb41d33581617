"""The denoised tier (#13): biased and opt-in, but it must beat the raw render it starts from."""

from __future__ import annotations

import json

import numpy as np
import pytest

import exporters.mitsuba as em
from scene_ir import scenefile
from tests.helpers import run_cli

pytestmark = pytest.mark.slow  # OIDN and the shared 512-spp reference: about 4 s


def _rel_mse(img, ref):
    m = ref > 0
    return float(np.mean((img[m] - ref[m]) ** 2) / np.mean(ref[m] ** 2))


def test_denoised_render_beats_its_raw_render(small_room, small_room_ref):
    """64² room at 16 spp: OIDN cuts the whole-image relative MSE against the 512-spp reference at least 3×."""
    den = em.render_denoised(small_room, spp=16, batches=4, notice=lambda m: None)
    raw = em.render_reference(small_room, spp=16, batches=4, rfilter="box", notice=lambda m: None)
    ref = small_room_ref.luminance
    e_raw, e_den = _rel_mse(raw.luminance, ref), _rel_mse(den.luminance, ref)
    print(f"rel MSE raw {e_raw:.3e}, denoised {e_den:.3e}")
    assert e_den * 3 < e_raw
    assert den.stderr is None and den.batches is None and den.meta["denoised"] is True
    assert den.meta["raw_regions"]["standard"]["se"] > 0  # the undenoised render's error bars are kept
    albedo, normal = em.render_guides(small_room, spp=4)
    assert albedo.shape == (64, 64, 3) and np.allclose(np.linalg.norm(normal[32, 32]), 1.0, atol=1e-3)


def test_render_denoise_cli_writes_no_standard_errors(tmp_path, small_room):
    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    r = run_cli("render", scene_file, "-o", tmp_path / "d", "--spp", "8", "--batches", "2", "--denoise", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "denoised with OIDN" in r.stdout and "undenoised render's patches" in r.stdout
    assert (tmp_path / "d.exr").is_file() and not (tmp_path / "d.se.exr").exists()
    assert not (tmp_path / "d.batches.exr").exists()
    meta = json.loads((tmp_path / "d.json").read_text())
    assert meta["denoised"] is True and "not applicable" in meta["standard_errors"]
    assert meta["rfilter"] == "box" and meta["approximations"][0]["item"] == "denoising"
    assert meta["regions"]["standard"]["se"] is None
    r = run_cli("render", scene_file, "-o", tmp_path / "e", "--denoise", "--target-se", "0.01")
    assert r.returncode == 2 and r.stderr.startswith("error: --denoise:") and not (tmp_path / "e.exr").exists()
