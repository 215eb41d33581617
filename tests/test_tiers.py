"""The tier registry: every renderer by name, one entry point ``render(scene, options) -> RenderResult``."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import run_cli

from exporters.mitsuba.options import ReferenceOptions
from exporters.preview import PreviewOptions
from scene_ir.errors import SceneError
from scene_ir.result import RenderResult
from scene_ir.snyder2005 import snyder2005
from scene_ir_app.study_design import parse_design
from scene_ir_app.tiers import TIERS, ViewerOptions, tier


def quiet(msg: str) -> None:
    pass


@pytest.fixture(scope="module")
def tiny():
    return snyder2005(width=16, height=16)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One bake cache for the module's previews (the room's bake is the slow part)."""
    return tmp_path_factory.mktemp("bakes")


def test_names():
    assert list(TIERS) == ["reference", "denoised", "preview", "viewer"]
    assert all(tier(n).name == n for n in TIERS)
    assert len({t.stem for t in TIERS.values()}) == len(TIERS)
    assert [n for n, t in TIERS.items() if t.error_bars] == ["reference"]


def test_unknown_tier_is_one_line():
    with pytest.raises(SceneError) as e:
        tier("mitsuba", "--tier")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("--tier:") and "'mitsuba'" in msg
    assert all(n in msg for n in TIERS)


def test_design_names_tiers():
    base = {"study": {"name": "s", "builder": "snyder2005"}, "factors": {"standard_depth": [0.5]}}
    d = parse_design({**base, "outputs": {"tiers": ["preview", "reference"], "reference": {"spp": 8}}})
    assert d.outputs.tier_names == ("preview", "reference")
    assert d.record()["tiers"] == ["preview", "reference"]
    # the default, as before: the reference (spp 256), no preview; and no "tiers" key in the manifest
    assert parse_design(base).outputs.tier_names == ("reference",)
    assert "tiers" not in parse_design(base).record()
    assert parse_design({**base, "outputs": {"preview": True}}).outputs.tier_names == ("preview",)
    with pytest.raises(SceneError) as e:
        parse_design({**base, "outputs": {"tiers": ["reference", "pbrt"], "reference": {"spp": 8}}}, "d.toml")
    msg = str(e.value)
    assert "\n" not in msg and "outputs.tiers" in msg and "'pbrt'" in msg and "preview" in msg
    with pytest.raises(SceneError, match="needs a table"):
        parse_design({**base, "outputs": {"tiers": ["reference"]}})


def test_study_cli_refuses_unknown_tier(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text(
        '[study]\nname = "s"\nbuilder = "snyder2005"\n[factors]\nstandard_depth = [0.5]\n'
        '[outputs]\ntiers = ["reference", "raytracer"]\nreference = { spp = 4 }\n'
    )
    r = run_cli("study", f, "-o", tmp_path / "out", "--dry-run")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "raytracer" in r.stderr and "viewer" in r.stderr
    assert not (tmp_path / "out").exists()


def test_wrong_options_type(tiny):
    with pytest.raises(TypeError, match="PreviewOptions"):
        tier("preview").render(tiny, ReferenceOptions())


def _check(result: RenderResult, scene) -> None:
    assert isinstance(result, RenderResult)
    assert result.luminance.shape == (16, 16) and result.luminance.dtype == np.float32
    assert np.isfinite(result.luminance).all() and result.luminance.max() > 0
    assert result.ids.shape == (16, 16) and set(np.unique(result.ids)) <= set(range(len(scene.objects) + 1))
    assert result.regions and result.legend


def test_reference_tier(tiny):
    r = tier("reference").render(tiny, ReferenceOptions(spp=8, batches=2, notice=quiet))
    _check(r, tiny)
    assert r.batches.shape == (2, 16, 16) and r.stderr is not None and r.meta["spp"] == 8
    assert r.response is None


def test_denoised_tier(tiny):
    r = tier("denoised").render(tiny, ReferenceOptions(spp=8, batches=2, notice=quiet))
    _check(r, tiny)
    assert r.stderr is None and r.meta["denoised"]
    with pytest.raises(SceneError, match="fixed spp"):
        tier("denoised").render(tiny, ReferenceOptions(spp=8, comparison_response=True))


def test_reference_tier_response(tiny):
    r = tier("reference").render(tiny, ReferenceOptions(spp=8, batches=2, comparison_response=True, notice=quiet))
    _check(r, tiny)
    assert r.response.batches.shape[:2] == (2, 4)
    # the image is the channels' sum
    assert np.allclose(r.response.mean.sum(axis=0), r.luminance, rtol=1e-4, atol=1e-6)


@pytest.mark.slow
def test_preview_tier(tiny, cache):
    r = tier("preview").render(tiny, PreviewOptions(notice=quiet, cache_dir=cache))
    _check(r, tiny)
    assert r.meta["bake_cache"] in ("miss", "hit")
    assert tier("preview").render(tiny, PreviewOptions(cache_dir=cache)).meta["bake_cache"] == "hit"


@pytest.mark.slow
def test_stereo_views(cache):
    pair = snyder2005(width=16, height=16, interocular=0.065, screen_distance=6.0)
    views = tier("preview").render_views(pair, PreviewOptions(notice=quiet, cache_dir=cache))
    assert list(views) == ["left", "right"]
    assert not np.array_equal(views["left"].luminance, views["right"].luminance)


@pytest.mark.browser
def test_viewer_tier(tiny, cache):
    r = tier("viewer").render(tiny, ViewerOptions(frames=2, cache_dir=cache))
    _check(r, tiny)
    assert r.meta["frames_timed"] >= 1
