"""Count isinstance/issubclass tests on the IR's shape, material and light classes in the three floors (issue #30's goal)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

IR = {
    "Rectangle",
    "Sphere",
    "Disk",
    "SphereLight",
    "PointLight",
    "DirectionalLight",
    "Plastic",
    "Diffuse",
    "UniformEnvironment",
    "Shape",
    "Material",
    "Light",
    "SURFACES",
    "NO_SURFACE",
}


def names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)} | {
        n.attr for n in ast.walk(node) if isinstance(n, ast.Attribute)
    }


def main() -> int:
    hits = []
    for root in ("scene_ir", "exporters", "scene_ir_app"):
        for p in sorted(Path(root).rglob("*.py")):
            for node in ast.walk(ast.parse(p.read_text())):
                if (
                    isinstance(node, ast.Call)
                    and isinstance(node.func, ast.Name)
                    and node.func.id in ("isinstance", "issubclass")
                    and len(node.args) == 2
                    and names(node.args[1]) & IR
                ):
                    hits.append(f"{p}:{node.lineno}")
    print("\n".join(hits))
    print(f"{len(hits)} isinstance tests on IR shape, material or light classes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
