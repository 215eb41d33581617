"""Tiers that draw grey only refuse a colour scene in one line (issue #25: part 2 brings colour to them).

Each grey-only command is run through the real command line (``scene_ir_app.cli.main``) on a small room with one
RGB wall, one spectral lamp: exit 2, one ``error:`` line naming the object and the field, no traceback, and no
output file left behind. ``validate`` accepts the scene.
"""

from __future__ import annotations

import json

import pytest

from scene_ir import scenefile as sf
from scene_ir.snyder2005 import snyder2005
from scene_ir_app import cli

GREY_ONLY = {
    # an RGB cell in a spectral scene: the bake has no RGB-to-spectrum upsampling (the reference has Mitsuba's)
    "preview": (["preview", "{scene}", "-o", "{out}/p"], "the light bake needs a spectrum for every value"),
    # glTF, USD, the baked glTF and the viewer draw colour since issue #29 (tests/test_formats_colour.py,
    # tests/test_viewer_colour.py); like the preview, they bake, and the bake needs spectra in a spectral scene
    "baked": (["export", "{scene}", "-o", "{out}/x.glb", "--baked"], "the light bake needs a spectrum for every value"),
    "xml": (["export", "{scene}", "-o", "{out}/x.xml"], "the Mitsuba XML writer writes grey scenes only"),
    "site": (["site", "{scene}", "-o", "{out}/site"], "the light bake needs a spectrum for every value"),
}


@pytest.fixture(scope="module")
def colour_scene(tmp_path_factory) -> str:
    d = sf.to_data(snyder2005())
    d["version"] = 2
    d["camera"].update(width=16, height=16)
    d["shapes"][0]["material"]["checks"][0][0] = {"rgb": [0.8, 0.2, 0.1]}
    d["lights"][0]["radiance"] = {"blackbody": 3000.0, "luminance": d["lights"][0]["radiance"]}
    path = tmp_path_factory.mktemp("colour") / "colour.json"
    path.write_text(json.dumps(d))
    return str(path)


def test_validate_accepts_colour(colour_scene, capsys):
    assert cli.main(["validate", colour_scene]) == 0
    assert "ok:" in capsys.readouterr().out


@pytest.mark.parametrize("tier", list(GREY_ONLY))
def test_grey_only_tier_refuses_colour_in_one_line(tier, colour_scene, tmp_path, capsys):
    argv, message = GREY_ONLY[tier]
    out = tmp_path / "out"
    out.mkdir()
    code = cli.main([a.format(scene=colour_scene, out=out) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("error: rectangle 'floor': material.checks[0][0] is RGB")
    assert message in err[0] and "Traceback" not in err[0]
    assert list(out.iterdir()) == []
