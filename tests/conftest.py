"""Fixtures shared by the suite (helpers that are not fixtures live in tests/helpers.py)."""

import os
import re
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scene_ir import Diffuse, replace, snyder2005  # noqa: E402
from tests.helpers import FAILURES  # noqa: E402
from tests.third_party import threejs, usd_dcc  # noqa: E402
from tests.third_party.trimesh_writer import write_trimesh_glb  # noqa: E402

# Light bakes made by CLI runs in the tests go to a scratch folder, not the user's cache.
os.environ.setdefault("SCENE_IR_CACHE", str(Path(__import__("tempfile").mkdtemp(prefix="scene-ir-cache-"))))


#: Fixtures that start something a marker names: a test that uses one must carry that marker.
_FIXTURE_MARKERS = {"threejs_out": "browser", "viewer": "browser", "bench": "browser"}


def pytest_collection_modifyitems(config, items):
    """Refuse a test that starts Chromium through a fixture without the ``browser`` marker, so that
    ``make test-fast`` (``-m "not slow and not browser and not dask"``) never starts a browser by accident."""
    bad = [
        f"{item.nodeid} (fixture {f!r} needs @pytest.mark.{m})"
        for item in items
        for f, m in _FIXTURE_MARKERS.items()
        if f in getattr(item, "fixturenames", ()) and item.get_closest_marker(m) is None
    ]
    if bad:
        raise pytest.UsageError("tests without the marker their fixtures need:\n  " + "\n  ".join(bad))


@pytest.fixture(scope="session")
def room():
    """The default Snyder room, unchanged (512²)."""
    return snyder2005()


@pytest.fixture(scope="session")
def small_room():
    """The default room at 64² (small renders keep the suite fast)."""
    return snyder2005(width=64, height=64, spp=64)


@pytest.fixture
def failure_dir(request):
    """Where this test's render comparison writes its images if it fails (``test-failures/<test id>/``, removed
    when the test starts, so what is there is always its latest failure). Nothing is written when it passes."""
    nodeid = request.node.nodeid.removeprefix("tests/").replace(".py::", "__")
    d = FAILURES / re.sub(r"[^\w.-]+", "_", nodeid).strip("_")
    shutil.rmtree(d, ignore_errors=True)
    return d


@pytest.fixture(scope="session")
def small_room_ref(small_room):
    """Path-traced reference of ``small_room``: 512 spp in 16 batches (shared by the bake and viewer tests)."""
    import exporters.mitsuba as em

    return em.render_reference(small_room, spp=512, batches=16, notice=lambda m: None)


# --------------------------------------------------------------------------- files written by other tools
# (tests/third_party/): made once per session, used by the writers' own tests and the importer's.


def _linear_colour_room(room):
    """The room with the standard patch at reflectance 0.5 (the default room's uniform values are all 1)."""
    shapes = tuple(replace(s, material=Diffuse(reflectance=0.5)) if s.name == "standard" else s for s in room.shapes)
    return replace(room, shapes=shapes)


@pytest.fixture(scope="session")
def threejs_out(room, tmp_path_factory):
    """Every three.js variant (plus "linear_color", a 0.5 patch) from one headless-Chromium run: (paths, report)."""
    paths, report = threejs.all_variants(
        room, tmp_path_factory.mktemp("threejs"), {"linear_color": _linear_colour_room(room)}
    )
    print(
        f"three.js r{report['three']}: {report['wall_s']:.2f} s for {len(paths)} files "
        f"(browser start to page ready {report['launch_ms'] / 1000:.2f} s), console {report['console']}"
    )
    return paths, report


@pytest.fixture(scope="session")
def trimesh_out(room, tmp_path_factory):
    d = tmp_path_factory.mktemp("trimesh")
    return write_trimesh_glb(room, d / "room.glb"), write_trimesh_glb(room, d / "raw.glb", raw_emissive=True)


@pytest.fixture(scope="session")
def usd_out(room, tmp_path_factory):
    d = tmp_path_factory.mktemp("usd")
    out = {v: usd_dcc.write_dcc_usd(room, d / f"{v}.usda", variant=v) for v in usd_dcc.VARIANTS}
    out["y_up_m"] = usd_dcc.write_dcc_usd(room, d / "y_up_m.usdc", up_axis="Y", meters_per_unit=1.0)
    return out
