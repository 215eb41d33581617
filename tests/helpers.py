"""Shared test helpers: scene comparison within float32 and the Khronos glTF validator."""

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
VALIDATOR = ROOT / "tools" / "node" / "validate_gltf.mjs"

F32 = 2.0**-23  # float32 relative precision


def close(a, b, rtol=4 * F32, atol=1e-12):
    return math.isclose(float(a), float(b), rel_tol=rtol, abs_tol=atol)


def assert_scene_close(a, b, rtol=4 * F32):
    """Scenes equal up to float32 rounding of every number (names, roles, structure exactly)."""
    da, db = a.model_dump(), b.model_dump()
    _cmp(da, db, "scene", rtol)


def _cmp(x, y, path, rtol):
    if isinstance(x, dict):
        assert isinstance(y, dict) and set(x) == set(y), (path, set(x) ^ set(y) if isinstance(y, dict) else y)
        for k in x:
            _cmp(x[k], y[k], f"{path}.{k}", rtol)
    elif isinstance(x, (list, tuple)):
        assert isinstance(y, (list, tuple)) and len(x) == len(y), (path, len(x), y)
        if x and all(isinstance(v, float) for v in x):  # a vector: tolerance relative to its size
            scale = max(abs(v) for v in x)
            for i, (p, q) in enumerate(zip(x, y, strict=True)):
                assert isinstance(q, float) and abs(p - q) <= rtol * scale + 1e-12, (f"{path}[{i}]", x, y)
            return
        for i, (p, q) in enumerate(zip(x, y, strict=True)):
            _cmp(p, q, f"{path}[{i}]", rtol)
    elif isinstance(x, float) and not isinstance(x, bool):
        assert isinstance(y, (int, float)) and close(x, y, rtol), (path, x, y)
    else:
        assert x == y, (path, x, y)


def validate_gltf(paths):
    """Run the Khronos glTF-Validator (installed by tools/setup.sh) on files; returns the reports."""
    node = shutil.which("node")
    assert node, "node is missing: tools/setup.sh installs nodejs"
    assert (ROOT / "tools" / "node" / "node_modules" / "gltf-validator").is_dir(), (
        "gltf-validator is missing: run tools/setup.sh (npm ci --prefix tools/node)"
    )
    out = subprocess.run([node, str(VALIDATOR), *map(str, paths)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def issues_text(report):
    return "; ".join(f"{m['code']} {m.get('pointer', '')} {m['message']}" for m in report["issues"]["messages"])


def mat4_from_gltf(node):
    return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T
