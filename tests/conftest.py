import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scene_ir import snyder2005  # noqa: E402

# Light bakes made by CLI runs in the tests go to a scratch folder, not the user's cache.
os.environ.setdefault("SCENE_IR_CACHE", str(Path(__import__("tempfile").mkdtemp(prefix="scene-ir-cache-"))))


@pytest.fixture(scope="session")
def room():
    """The default Snyder room, unchanged (512²)."""
    return snyder2005()


@pytest.fixture(scope="session")
def small_room():
    """The default room at 64² (small renders keep the suite fast)."""
    return snyder2005(width=64, height=64, spp=64)


def run_cli(*args, cwd=None):
    """Run the real console entry point in a subprocess; returns CompletedProcess."""
    import subprocess

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run(
        [sys.executable, "-m", "scene_ir_app.cli", *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="session")
def small_room_ref(small_room):
    """Path-traced reference of ``small_room``: 512 spp in 16 batches (shared by the bake and viewer tests)."""
    import exporters.mitsuba as em

    return em.render_reference(small_room, spp=512, batches=16, notice=lambda m: None)
