"""Every shape × material × light kind through every tier: handled, or refused in one line. Never a traceback.

A small scene per cell: a grey floor, one test object of the cell's shape and material, one light of the
cell's kind and a dim environment. Each tier is run through the real command line (``scene_ir_app.cli.main``
in-process, so the matrix stays fast): it must exit 0, or exit 2 with exactly one stderr line
``error: <object label>: ... <tier>`` naming the object and the tier, leaving no output file. An exception
out of ``main`` (a traceback) fails the cell.

Where a fast tier renders the cell, :func:`test_fast_tiers_agree_with_the_reference` compares its region
means with the reference (slow).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scene_ir import Camera, Diffuse, DirectionalLight, Plastic, PointLight, Rectangle, Scene, SphereLight
from scene_ir.images import read_exr
from scene_ir.ir import Disk, Sphere, UniformEnvironment
from scene_ir.scenefile import save
from scene_ir_app import cli
from tests.helpers import slow_except

SHAPES = ("rectangle", "sphere", "disk")
MATERIALS = ("diffuse", "plastic")
LIGHTS = ("sphere_light", "point_light", "directional_light")
CELLS = [(s, m, lt) for s in SHAPES for m in MATERIALS for lt in LIGHTS]
#: Representatives run by `make test-fast`: each shape, material and light kind at least once.
FAST = {
    ("rectangle", "plastic", "sphere_light"),
    ("disk", "diffuse", "point_light"),
    ("sphere", "plastic", "directional_light"),
}
SIZE = 24


def _material(kind: str):
    return Diffuse(reflectance=0.6) if kind == "diffuse" else Plastic(diffuse_reflectance=0.3)


def _object(shape: str, material: str):
    mat = _material(material)
    if shape == "rectangle":
        return Rectangle(
            name="thing", role="standard_patch", center=(0, 0.6, 0), u=(0.5, 0, 0), v=(0, 0.4, 0.1), material=mat
        )
    if shape == "sphere":
        return Sphere(name="thing", role="sphere", center=(0, 0.6, 0), radius=0.45, material=mat)
    return Disk(name="thing", role="standard_patch", center=(0, 0.6, 0), normal=(0, 0.25, 1), radius=0.5, material=mat)


def _light(kind: str):
    if kind == "sphere_light":
        # large enough that its mirror image in a plastic shape covers many pixels (the preview samples
        # pixel centres only: a sub-pixel highlight would alias)
        return SphereLight(name="lamp", center=(0.8, 2.2, 1.6), radius=0.45, radiance=4.0)
    if kind == "point_light":
        return PointLight(name="lamp", position=(0.8, 2.2, 1.6), intensity=3.0)
    return DirectionalLight(name="lamp", direction=(-0.3, -1.0, -0.8), irradiance=2.0)


def cell_scene(shape: str, material: str, light: str) -> Scene:
    floor = Rectangle(
        name="floor", role="wall", center=(0, 0, 0), u=(2, 0, 0), v=(0, 0, -2), material=Diffuse(reflectance=0.4)
    )
    cam = Camera(origin=(0.3, 1.4, 3.2), target=(0, 0.45, 0), fov_deg=45, width=SIZE, height=SIZE)
    return Scene(
        name="cell",
        shapes=(floor, _object(shape, material)),
        lights=(_light(light),),
        environment=UniformEnvironment(radiance=0.05),
        camera=cam,
    )


#: tier -> (command line after the scene file, the output it writes)
TIERS = {
    "render": (["render", "{scene}", "-o", "{out}/ref", "--spp", "16", "--batches", "2", "--quiet"], "ref.exr"),
    "preview": (["preview", "{scene}", "-o", "{out}/prev", "--no-cache"], "prev.exr"),
    "export-xml": (["export", "{scene}", "-o", "{out}/x.xml"], "x.xml"),
    "export-glb": (["export", "{scene}", "-o", "{out}/x.glb"], "x.glb"),
    "export-usda": (["export", "{scene}", "-o", "{out}/x.usda"], "x.usda"),
    "export-baked": (["export", "{scene}", "-o", "{out}/b.glb", "--baked"], "b.glb"),
    "site": (["site", "{scene}", "-o", "{out}/site"], "site"),
}


def run_tier(tier: str, scene_path: Path, out: Path, capsys) -> tuple[int, list[str]]:
    """Exit status and stderr lines of one tier's command (in-process; an exception propagates: a traceback)."""
    argv, _ = TIERS[tier]
    capsys.readouterr()
    try:
        code = cli.main([a.format(scene=scene_path, out=out) for a in argv])
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip() and not ln.startswith("notice:")]
    return code, err


def check_outcome(tier: str, code: int, err: list[str], out: Path) -> str:
    """'ok' or 'refused'; fails on anything else."""
    produced = out / TIERS[tier][1]
    if code == 0:
        assert produced.exists(), f"{tier}: exit 0 but {produced.name} is missing"
        return "ok"
    assert code == 2, f"{tier}: exit {code}: {err}"
    errors = [ln for ln in err if ln.startswith("error:")]
    assert len(errors) == 1, f"{tier}: a refusal is one line, got {err}"
    assert "'thing'" in errors[0] or "'lamp'" in errors[0] or "'floor'" in errors[0], errors[0]
    assert "not supported" not in errors[0] or " by " in errors[0], f"{tier}: the refusal names no tier: {errors[0]}"
    assert not produced.exists(), f"{tier}: refused but wrote {produced.name}"
    return "refused"


@pytest.mark.parametrize("cell", slow_except(CELLS, FAST))
def test_every_tier_handles_or_refuses_the_cell(cell, tmp_path, capsys):
    scene_path = tmp_path / "scene.json"
    save(cell_scene(*cell), scene_path)
    outcomes = {}
    for tier in TIERS:
        out = tmp_path / tier
        out.mkdir()
        code, err = run_tier(tier, scene_path, out, capsys)
        outcomes[tier] = check_outcome(tier, code, err, out)
    (tmp_path / "outcomes.json").write_text(json.dumps(outcomes))
    assert outcomes["render"] == "ok" and outcomes["export-xml"] == "ok", outcomes  # the reference renders all


def _region_mean(path: Path, ids: np.ndarray, k: int) -> float:
    img = read_exr(path)
    from scene_ir.stats import interior

    m = interior(ids, 1) & (ids == k)
    return float(img[m].mean()) if m.any() else math.nan


@pytest.mark.slow
@pytest.mark.parametrize("cell", CELLS)
def test_fast_tiers_agree_with_the_reference(cell, tmp_path, capsys):
    """Where the preview renders a cell, its object and floor means are within 12% of the reference's.

    The bound is the preview's documented per-region accuracy on scenes it was not tuned on (issue #26
    measured up to 7% on a free-standing patch); each cell prints its measured biases.
    """
    from scene_ir.raycast import id_map

    s = cell_scene(*cell)
    scene_path = tmp_path / "scene.json"
    save(s, scene_path)
    code, _ = run_tier("preview", scene_path, tmp_path, capsys)
    if code != 0:
        pytest.skip("the preview refuses this cell (checked by the matrix test)")
    assert (
        cli.main(["render", str(scene_path), "-o", str(tmp_path / "ref"), "--spp", "256", "--batches", "4", "--quiet"])
        == 0
    )
    ids, _ = id_map(s)
    for k, name in ((1, "floor"), (2, "thing")):
        ref, prev = _region_mean(tmp_path / "ref.exr", ids, k), _region_mean(tmp_path / "prev.exr", ids, k)
        if math.isnan(ref):
            continue
        bias = prev / ref - 1
        print(f"{cell} {name}: reference {ref:.4g}, preview {prev:.4g}, bias {bias:+.1%}")
        assert abs(bias) < 0.12, (cell, name, ref, prev)
