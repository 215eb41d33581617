"""The viewer's conflicting reflections (#19): objects named by ``reflected_lighting`` drawn from a second bake.

Three viewers of the 64² room in headless Chromium: the veridical room, the same room with its spheres
reflecting a room lit by the lamps mirrored about z = -5 (the conflict scene), and the reflected scene
itself (the alternative lamps as the room's own). The viewer is deterministic, so the comparisons are
exact, on pixels away from sphere outlines: there the tessellated sphere and the true sphere of the id
map can disagree about which surface is first (4 such pixels in this room).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from scene_ir import replace, scenefile
from scene_ir.ir import ReflectedLighting, Sphere, SphereLight
from scene_ir.raycast import id_map
from scene_ir.stats import interior
from scene_ir.views import reflected_scene
from scene_ir_app import view
from tests.helpers import issues_text, run_cli, validate_gltf

#: The conflict's lamps: the room's two lamps mirrored about z = -5.
CONFLICT_LAMPS = tuple(
    SphereLight(name=f"conflict_light_{side}", center=(x, 1.875, -3.375), radius=0.625, radiance=3.0)
    for side, x in (("left", -1.875), ("right", 1.875))
)


def conflict_of(scene):
    """``scene`` with every sphere reflecting the mirrored lamps (and the scene's own environment)."""
    spheres = tuple(o.name for o in scene.shapes if isinstance(o, Sphere))
    alt = ReflectedLighting(name="conflict", objects=spheres, lights=CONFLICT_LAMPS, environment=scene.environment)
    return replace(scene, reflected_lighting=alt)


def _need_browser() -> None:
    assert view.chromium_path(), "no Chromium: tools/setup.sh installs Debian's chromium when run as root"
    assert (view.NODE_TOOLS / "node_modules" / "playwright-core").is_dir(), "run tools/setup.sh (npm ci)"


def _viewer_of(scene):
    b, alt, _ = view.bakes(scene, os.environ["SCENE_IR_CACHE"])
    files = view.site_files(scene, b, None, alt)
    rep = view.snapshot_served(view.serve(files), frames=1)
    assert rep["error"] is None and rep["console"] == [], (rep["error"], rep["console"])
    return files, rep


@pytest.fixture(scope="module")
def conflict_viewers(small_room):
    """(conflict scene, its files, and the frames of the veridical, conflict and reflected-scene viewers)."""
    _need_browser()
    scene = conflict_of(small_room)
    files, rep = _viewer_of(scene)
    frames = {
        "veridical": _viewer_of(small_room)[1]["luminance"],
        "conflict": rep["luminance"],
        "reflected": _viewer_of(reflected_scene(scene))[1]["luminance"],
    }
    return scene, files, rep, frames


def _sphere_masks(scene):
    """Per sphere, its pixels in the id map; and the pixels within 1 px of any sphere (outlines included)."""
    ids, _ = id_map(scene)
    per = {o.name: ids == i + 1 for i, o in enumerate(scene.objects) if isinstance(o, Sphere)}
    anywhere = np.logical_or.reduce(list(per.values()))
    near = np.zeros_like(anywhere)
    pad = np.pad(anywhere, 1)
    for dy in range(3):
        for dx in range(3):
            near |= pad[dy : dy + anywhere.shape[0], dx : dx + anywhere.shape[1]]
    return ids, per, near


@pytest.mark.browser
def test_walls_and_patches_are_the_veridical_viewers(conflict_viewers):
    scene, _, _, f = conflict_viewers
    _, _, near = _sphere_masks(scene)
    away = ~near
    assert away.sum() > 0.9 * away.size
    np.testing.assert_array_equal(f["conflict"][away], f["veridical"][away])


@pytest.mark.browser
def test_spheres_are_the_reflected_scenes_viewers_and_not_the_veridical(conflict_viewers):
    """On sphere pixels that both id maps give to the same sphere (the reflected scene's lamps hide none here),
    the conflict viewer is the reflected scene's viewer exactly, and far from the veridical one."""
    scene, _, _, f = conflict_viewers
    ids, per, _ = _sphere_masks(scene)
    ids_alt, _ = id_map(reflected_scene(scene))
    name = {i + 1: o.name for i, o in enumerate(scene.objects)}
    name_alt = {i + 1: o.name for i, o in enumerate(reflected_scene(scene).objects)}
    same = np.vectorize(lambda a, b: name.get(a, "") == name_alt.get(b, "-"))(ids, ids_alt)
    spheres = np.logical_or.reduce(list(per.values()))
    inner = spheres & interior(ids) & same
    assert inner.sum() >= 40, inner.sum()
    np.testing.assert_array_equal(f["conflict"][inner], f["reflected"][inner])
    v, c = float(f["veridical"][spheres].mean()), float(f["conflict"][spheres].mean())
    assert c / v - 1 > 0.5, (v, c)  # measured: +198% (the mirrored lamps sit in front of the spheres)
    changed = [
        n for n, m in per.items() if m.any() and abs(f["conflict"][m].mean() / f["veridical"][m].mean() - 1) > 0.3
    ]
    assert len(changed) >= 6, changed  # measured: 7 of the 8 visible spheres move by more than 30%
    print({n: f"{f['conflict'][m].mean() / f['veridical'][m].mean() - 1:+.0%}" for n, m in per.items() if m.any()})


@pytest.mark.browser
def test_the_reflected_room_ships_valid_and_is_recorded(conflict_viewers):
    scene, files, rep, _ = conflict_viewers
    assert rep["info"]["reflected"] == "conflict"
    p = Path(os.environ["SCENE_IR_CACHE"]) / "viewer-reflected.glb"
    p.write_bytes(files["reflected.glb"])
    (report,) = validate_gltf([p])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0, issues_text(report)
    b, alt, _ = view.bakes(scene, os.environ["SCENE_IR_CACHE"])
    keys = [a.key for a in view.approximations(scene, b, alt)]
    assert "reflected-lighting" in keys and keys.count("plastic-coat") == 1


def test_the_own_room_is_the_veridical_bake():
    """The scene's own room drops the reflected lighting (its bake and cache entry are the veridical room's)."""
    from scene_ir import snyder2005
    from scene_ir.bake import BakeSettings, bake_key

    room = snyder2005(width=64, height=64)
    c = conflict_of(room)
    assert view.main_room(c) == room and view.main_room(room) is room
    assert bake_key(view.main_room(c), BakeSettings()) == bake_key(room, BakeSettings())
    with pytest.raises(ValueError, match="reflected_bake"):
        view.site_files(c, object())


@pytest.mark.slow  # `site` bakes both rooms in its own process unless the cache has them: 3-12 s
def test_site_carries_the_reflected_room(tmp_path, small_room):
    scene_file = tmp_path / "conflict.json"
    scenefile.save(conflict_of(small_room), scene_file)
    r = run_cli("site", scene_file, "-o", tmp_path / "site")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "site" / "reflected.glb").is_file()
    config = (tmp_path / "site" / "viewer.json").read_text()
    assert '"reflected.glb"' in config and "reflected lighting 'conflict' on sphere" in config
    assert "reflected lighting 'conflict'" in r.stdout
