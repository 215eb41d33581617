"""Fingerprints of every tier's output on four scenes, to show a refactoring changed no behaviour.

    python tools/behaviour_hashes.py OUT_DIR      # writes OUT_DIR/hashes.json (and the files it hashed)
    python tools/behaviour_hashes.py OUT_DIR --compare OLD/hashes.json

Scenes: the default room, the no-spheres room, the default room lit by one point light instead of its
lamps, and a stereo pair. For each: the scene file, the Mitsuba scene dict (the reference's input, plain
data), the id and check-cell maps of the ray caster, every export (XML, glb, glTF, USD text, baked glb),
the preview (EXR, id map, sidecar without timings) and a one-thread 32² reference (EXR and its batches).
Timings, versions and paths are dropped from sidecars before hashing.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from scene_ir.images import read_exr_channels
from scene_ir.ir import PointLight, replace
from scene_ir.scenefile import save
from scene_ir.snyder2005 import snyder2005

VOLATILE = (
    "_s",
    "created",
    "file",
    "time",
    "version",
    "date",
    "path",
    "cache",
    "host",
    "platform",
    "threads",
    "duration",
)


def scenes() -> dict[str, object]:
    room = snyder2005(width=96, height=96)
    point = replace(room, lights=(PointLight(name="bulb", position=(0.0, 1.5, -5.0), intensity=3.0),))
    return {
        "default": room,
        "nospheres": snyder2005(spheres=False, width=96, height=96),
        "point": point,
        "stereo": snyder2005(width=96, height=96, interocular=0.065, screen_distance=6.0),
    }


def _strip(node):
    if isinstance(node, dict):
        return {k: _strip(v) for k, v in node.items() if not any(w in k for w in VOLATILE)}
    if isinstance(node, list):
        return [_strip(v) for v in node]
    return node


def digest(path: Path) -> str:
    if path.suffix == ".exr":
        ch = read_exr_channels(path)
        h = hashlib.sha256()
        for k in sorted(ch):
            h.update(k.encode())
            h.update(np.ascontiguousarray(ch[k], dtype=np.float32).tobytes())
        return h.hexdigest()
    if path.suffix == ".json":
        data = _strip(json.loads(path.read_text()))
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _plain(node):
    if isinstance(node, dict):
        return {k: _plain(v) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [_plain(v) for v in node]
    if isinstance(node, np.ndarray):
        return {"array": node.astype(np.float64).tolist(), "dtype": str(node.dtype)}
    return node


def _cli(*args: str) -> None:
    r = subprocess.run([sys.executable, "-m", "scene_ir_app.cli", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"scene-ir {' '.join(args)} failed: {r.stderr.strip()}")


def fingerprint(name: str, scene, out: Path) -> dict[str, str]:
    from exporters.mitsuba.scene import to_mitsuba_dict
    from scene_ir.raycast import cell_map, id_map

    d = out / name
    d.mkdir(parents=True, exist_ok=True)
    f = d / "scene.json"
    save(scene, f)
    res: dict[str, str] = {"scene.json": digest(f)}
    mdict = json.dumps(_plain(to_mitsuba_dict(scene)), sort_keys=True)
    res["mitsuba_dict"] = hashlib.sha256(mdict.encode()).hexdigest()
    for fn, label in ((id_map, "id_map"), (cell_map, "cell_map")):
        arrs = fn(scene)
        res[label] = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrs)).hexdigest()
    for ext in ("xml", "glb", "gltf", "usda"):
        _cli("export", str(f), "-o", str(d / f"x.{ext}"))
    _cli("export", str(f), "-o", str(d / "baked.glb"), "--baked")
    _cli("preview", str(f), "-o", str(d / "prev"), "--no-cache")
    _cli(
        "render",
        str(f),
        "-o",
        str(d / "ref"),
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "8",
        "--batches",
        "2",
        "--threads",
        "1",
        "--quiet",
    )
    for p in sorted(d.iterdir()):
        if p.name != "scene.json" and p.is_file() and not p.name.endswith(".bin"):
            res[p.name] = digest(p)
    return res


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--compare")
    ap.add_argument("--only", help="comma-separated scene names")
    a = ap.parse_args()
    out = Path(a.out)
    wanted = a.only.split(",") if a.only else None
    result = {n: fingerprint(n, s, out) for n, s in scenes().items() if wanted is None or n in wanted}
    (out / "hashes.json").write_text(json.dumps(result, indent=1, sort_keys=True))
    if not a.compare:
        return 0
    old = json.loads(Path(a.compare).read_text())
    bad = 0
    for n, files in result.items():
        for k, v in files.items():
            ov = old.get(n, {}).get(k)
            status = "same" if ov == v else ("NEW" if ov is None else "DIFFERENT")
            bad += status == "DIFFERENT"
            if status != "same":
                print(f"{n}/{k}: {status}")
    print(f"{bad} outputs differ")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
