"""The three floors: every import runs downward (checked on the source, by AST).

* ``scene_ir/`` (the core) imports no exporter, no application module and no
  renderer, GUI, plotting, browser or container library.
* ``exporters/<target>.py`` imports the core and third-party libraries, never
  another exporter and never the application.
* ``scene_ir_app/`` may import anything below it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Top-level modules the core must never import (renderers, exporters' libraries, GUI, plotting, browser, cluster).
CORE_FORBIDDEN = {
    "exporters",
    "scene_ir_app",
    "mitsuba",
    "drjit",
    "pyrender",
    "pxr",
    "OpenGL",
    "pygltflib",
    "matplotlib",
    "tqdm",
    "dask",
    "distributed",
    "playwright",
    "tkinter",
    "PyQt5",
    "PySide6",
}


def imports(source: str, module: str) -> list[tuple[int, str]]:
    """(line, absolute dotted name) of every import in ``source``, lazy ones inside functions included.

    ``module`` is the dotted name of the file itself, used to resolve relative imports.
    """
    out = []
    package = module.rsplit(".", 1)[0] if "." in module else module
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:  # from . import a, b
                    out += [(node.lineno, f"{target}.{a.name}") for a in node.names]
                    continue
            else:
                target = node.module or ""
            out.append((node.lineno, target))
    return out


def violations(path: Path, root: Path = ROOT) -> list[str]:
    """Upward or sideways imports in one source file of the project under ``root``."""
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    module = ".".join(parts)
    floor = parts[0]
    text = path.read_text(encoding="utf-8")
    bad = []
    for line, name in imports(text, module if rel.name != "__init__" else module + ".__init__"):
        top = name.split(".")[0]
        where = f"{path.relative_to(root)}:{line}: imports {name}"
        if floor == "scene_ir" and top in CORE_FORBIDDEN:
            bad.append(where + " (the core imports nothing above it)")
        elif floor == "exporters" and len(parts) > 1:
            if top == "scene_ir_app":
                bad.append(where + " (exporters never import the application)")
            elif top == "exporters" and name.split(".")[:2] != parts[:2]:
                bad.append(where + " (exporters never import each other)")
    return bad


def test_every_import_runs_downward():
    files = [p for floor in ("scene_ir", "exporters") for p in sorted((ROOT / floor).rglob("*.py"))]
    assert len(files) > 10
    found = [v for f in files for v in violations(f)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize(
    "path, source, expect",
    [
        ("scene_ir/x.py", "import mitsuba", "the core"),
        ("scene_ir/x.py", "def f():\n    from exporters.gltf import to_gltf", "the core"),
        ("scene_ir/x.py", "from matplotlib import pyplot", "the core"),
        ("scene_ir/sub/x.py", "from ...exporters import gltf", "the core"),
        ("exporters/gltf.py", "from exporters.usd import to_usd", "each other"),
        ("exporters/gltf.py", "from . import usd", "each other"),
        ("exporters/gltf.py", "from .preview import bake", "each other"),
        ("exporters/gltf.py", "import exporters", "each other"),
        ("exporters/gltf.py", "from scene_ir_app.cli import main", "application"),
    ],
)
def test_the_rule_can_fail(tmp_path, path, source, expect):
    """A planted upward or sideways import is reported (the check is not vacuous)."""
    f = tmp_path / path
    f.parent.mkdir(parents=True)
    f.write_text(source)
    found = violations(f, tmp_path)
    assert found and expect in found[0], found


@pytest.mark.parametrize(
    "path, source",
    [
        ("scene_ir/x.py", "import numpy\nfrom .ir import Scene\nfrom scene_ir.errors import SceneError"),
        ("exporters/gltf.py", "from scene_ir.ir import Scene\nimport pygltflib\nfrom exporters.gltf import decode"),
        ("scene_ir_app/cli.py", "from exporters.mitsuba import render_reference"),
    ],
)
def test_allowed_imports_pass(tmp_path, path, source):
    f = tmp_path / path
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(source)
    assert violations(f, tmp_path) == []


def command_imports(path: Path, root: Path = ROOT) -> list[str]:
    """Imports of another command module (``scene_ir_app/cmd_*.py``) in one command module."""
    rel = path.relative_to(root).with_suffix("")
    module = ".".join(rel.parts)
    bad = []
    for line, name in imports(path.read_text(encoding="utf-8"), module):
        parts = name.split(".")
        other = [p for p in parts[1:] if p.startswith("cmd_")]
        if parts[0] == "scene_ir_app" and other and other[0] != rel.name:
            bad.append(f"{path.relative_to(root)}:{line}: imports {name} (no command imports another)")
    return bad


def test_no_command_imports_another():
    files = sorted((ROOT / "scene_ir_app").glob("cmd_*.py"))
    assert len(files) >= 6
    found = [v for f in files for v in command_imports(f)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize(
    "source, bad",
    [
        ("from .cmd_comparison import response_files", True),
        ("def f():\n    from scene_ir_app.cmd_bench import cmd_bench", True),
        ("from . import cmd_view", True),
        ("from .cli_args import say\nfrom .tiers import tier", False),
        ("from .cmd_render import add_render", False),  # itself
    ],
)
def test_the_command_rule_can_fail(tmp_path, source, bad):
    f = tmp_path / "scene_ir_app" / "cmd_render.py"
    f.parent.mkdir(parents=True)
    f.write_text(source)
    assert bool(command_imports(f, tmp_path)) is bad
