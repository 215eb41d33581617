"""Broken glTF and USD files from elsewhere never crash the importer: a seeded, deterministic mutation fuzz.

Every mutated file either imports (a :class:`scene_ir.Scene`) or raises :class:`scene_ir.SceneError` with one
line; any other exception fails the test, which prints each failing mutation (its base file, case number
and what was changed) so that it can be replayed with :func:`mutated_file`.

The bases are files the project writes (``exporters.export`` of the 32² Snyder room and of small hand-made
scenes) and third-party ones (trimesh's GLB writer, the DCC-style USD writer, Blender's room in
``tests/data/blender``). The mutations are those of ``tests/test_scenefile.py``'s loader fuzz (delete, set,
add keys), plus glTF's own: duplicate or swap list entries (accessors), numbers set to 0, −1, huge, NaN,
inf or off by one, wrong types, truncated or flipped bytes of the binary chunk and of the whole GLB; and
USD's: numbers in attribute lines, deleted, duplicated or swapped lines, wrong value types, arrays one
element short or long, truncated text. Case k of a base always makes the same file (``random.Random`` seeded
by the base's name and k).

The fast part (unmarked) runs a few cases of the small bases; the ``slow`` part runs over 1,000 in all.
"""

from __future__ import annotations

import base64
import json
import math
import random
import re
import shutil
import struct
import traceback
from pathlib import Path
from typing import Any

import pytest

import exporters
from scene_ir import (
    Camera,
    Diffuse,
    Plastic,
    PointLight,
    Rectangle,
    Scene,
    SceneError,
    Sphere,
    SphereLight,
    UniformEnvironment,
    snyder2005,
)
from tests.helpers import run_cli, slow_except

BLENDER = Path(__file__).resolve().parent / "data" / "blender"

# --------------------------------------------------------------------------- the base files


def _camera(width: int = 16, height: int = 16) -> Camera:
    return Camera(
        origin=(0, 0, 1), target=(0, 0, -3), up=(0, 1, 0), fov_deg=40, fov_axis="y", width=width, height=height
    )


def quad_scene() -> Scene:
    """One grey quad under a uniform environment."""
    floor = Rectangle(name="floor", center=(0, 0, -3), u=(1, 0, 0), v=(0, 1, 0), material=Diffuse(reflectance=0.5))
    return Scene(name="quad", shapes=(floor,), environment=UniformEnvironment(radiance=1.0), camera=_camera())


def small_scene(point: bool = True) -> Scene:
    """A 2×2 checker wall, a plastic sphere, a sphere light (and a point light): every kind of object, small."""
    wall = Rectangle(
        name="wall",
        role="wall",
        center=(0, 0, -4),
        u=(1, 0, 0),
        v=(0, 1, 0),
        material=Diffuse(checks=((0.2, 0.8), (0.8, 0.2))),
    )
    ball = Sphere(
        name="ball", role="sphere", center=(0.5, 0, -3), radius=0.3, material=Plastic(diffuse_reflectance=0.3)
    )
    lights: tuple = (SphereLight(name="bulb", center=(0, 1, -3), radius=0.1, radiance=50.0),)
    if point:
        lights += (PointLight(name="dot", position=(0, 0.5, -2), intensity=2.0),)
    return Scene(name="small", shapes=(wall, ball), lights=lights, camera=_camera(12, 10))


_SCENES = {"quad": quad_scene, "small": small_scene, "snyder": lambda: snyder2005(width=32, height=32)}


def _write_base(folder: Path, name: str) -> Path:
    """Write the base file ``name`` (e.g. ``small.usda``, ``trimesh.glb``, ``blender.usda``) into ``folder``."""
    stem, ext = name.split(".")
    p = folder / name
    if stem in _SCENES:
        exporters.export(_SCENES[stem](), p)
    elif stem == "trimesh":
        from tests.third_party.trimesh_writer import write_trimesh_glb

        write_trimesh_glb(small_scene(point=False), p)
    elif stem == "dcc":
        from tests.third_party.usd_dcc import write_dcc_usd

        write_dcc_usd(small_scene(point=False), p)
    elif ext == "glb":
        shutil.copy(BLENDER / "room.glb", p)
    else:
        from pxr import Sdf

        shutil.copytree(BLENDER / "textures", folder / "textures", dirs_exist_ok=True)
        Sdf.Layer.FindOrOpen(str(BLENDER / "room.usdc")).Export(str(p))
    return p


class Bases(dict):
    """Base file name → path, each written into ``folder`` the first time it is asked for."""

    def __init__(self, folder: Path) -> None:
        super().__init__()
        self.folder = folder

    def __missing__(self, name: str) -> Path:
        self[name] = _write_base(self.folder, name)
        return self[name]


@pytest.fixture(scope="module")
def bases(tmp_path_factory) -> Bases:
    return Bases(tmp_path_factory.mktemp("bases"))


# --------------------------------------------------------------------------- glTF mutations

NUMBERS = (0, -1, 1, 2**31, 2**32 + 1, 1e300, -1e300, 1e-300, math.nan, math.inf, -math.inf)
WRONG = ("x", None, [], {}, True, [1, 2], {"a": 1})


def _split_glb(data: bytes) -> tuple[dict[str, Any], bytes]:
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + n])
    binary = b""
    if len(data) > 20 + n + 8:
        m = struct.unpack_from("<I", data, 20 + n)[0]
        binary = data[28 + n : 28 + n + m]
    return doc, binary


def _glb(doc: dict[str, Any], binary: bytes) -> bytes:
    js = json.dumps(doc).encode()  # NaN and Infinity stay as JSON's extensions: a reader must refuse them
    js += b" " * (-len(js) % 4)
    chunks = struct.pack("<I4s", len(js), b"JSON") + js
    if binary:
        binary += b"\0" * (-len(binary) % 4)
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _paths(node: Any, prefix: tuple = ()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list) and len(node) <= 64:
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def _new_value(rng: random.Random, old: Any) -> Any:
    if isinstance(old, (int, float)) and not isinstance(old, bool) and math.isfinite(old) and rng.random() < 0.5:
        return rng.choice([old + 1, old - 1, -old, old * 1000, int(old) + 2**31])
    if isinstance(old, list) and old and rng.random() < 0.5:
        return old[:-1] if rng.random() < 0.5 else old + [old[-1]]
    return rng.choice(NUMBERS + WRONG)


def _mutate_json(rng: random.Random, doc: dict[str, Any]) -> str:
    """One change anywhere in the document (a top-level entry chosen first, evenly); returns what it did."""
    top = rng.choice(sorted(doc))
    paths = [p for p in _paths(doc[top], (top,))]
    path = rng.choice(paths)
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    last, old = path[-1], parent[path[-1]]
    op = rng.choice(["delete", "set", "set", "set", "duplicate", "swap", "add"])
    if op == "delete":
        del parent[last]
    elif op == "duplicate" and isinstance(parent, list):
        parent.insert(rng.randrange(len(parent) + 1), json.loads(json.dumps(old)))
    elif op == "duplicate":
        parent[rng.choice(sorted(parent))] = json.loads(json.dumps(old))
    elif op == "swap" and isinstance(parent, list) and len(parent) > 1:
        j = rng.randrange(len(parent))
        parent[last], parent[j] = parent[j], parent[last]
        return f"swap {list(path)} with [{j}]"
    elif op == "add" and isinstance(old, dict):
        old[rng.choice(["byteStride", "bufferView", "sparse", "matrix", "mesh", "camera", "children", "x"])] = (
            rng.choice(NUMBERS + WRONG)
        )
    else:
        op = "set"
        parent[last] = _new_value(rng, old)
        return f"set {list(path)} = {parent[last]!r} (was {old!r})"[:200]
    return f"{op} {list(path)}"


def _swap_accessors(rng: random.Random, doc: dict[str, Any]) -> str:
    acc = doc.get("accessors") or []
    if len(acc) < 2:
        return "swap accessors (fewer than two)"
    i, j = rng.sample(range(len(acc)), 2)
    acc[i], acc[j] = acc[j], acc[i]
    return f"swap accessors[{i}] and [{j}]"


def _mutate_bytes(rng: random.Random, data: bytes) -> tuple[bytes, str]:
    b = bytearray(data)
    if not b:
        return bytes(b), "bytes (none)"
    op = rng.choice(["truncate", "flip", "word", "nan"])
    if op == "truncate":
        n = rng.randrange(len(b))
        return bytes(b[:n]), f"truncate to {n} of {len(b)} bytes"
    at = rng.randrange(len(b)) & ~3
    if op == "flip":
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return bytes(b), "flip bits"
    word = b"\xff\xff\xff\xff" if op == "word" else struct.pack("<f", rng.choice([math.nan, math.inf, -math.inf]))
    b[at : at + 4] = word
    return bytes(b[: len(data)]), f"{op} at byte {at}"


def mutate_gltf(rng: random.Random, data: bytes, glb: bool) -> tuple[bytes, str]:
    """A mutated .glb (``glb``) or .gltf: the JSON, the binary buffer, or (GLB) the whole file's bytes."""
    if glb:
        doc, binary = _split_glb(data)
    else:
        doc = json.loads(data)
        uri = doc["buffers"][0]["uri"]
        binary = base64.b64decode(uri.split(",", 1)[1])
    kind = rng.choice(["json", "json", "json", "json2", "swap", "bin", "bin", "file"])
    what = []
    if kind in ("json", "json2"):
        what += [_mutate_json(rng, doc) for _ in range(1 if kind == "json" else rng.randint(2, 4))]
    elif kind == "swap":
        what.append(_swap_accessors(rng, doc))
    elif kind == "bin":
        binary, w = _mutate_bytes(rng, binary)
        what.append(f"binary chunk: {w}")
    if glb:
        out = _glb(doc, binary)
    else:
        if binary and isinstance(doc.get("buffers"), list) and doc["buffers"] and isinstance(doc["buffers"][0], dict):
            doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
        out = json.dumps(doc).encode()
    if kind == "file":
        out, w = _mutate_bytes(rng, out)
        what.append(f"whole file: {w}")
    return out, "; ".join(what)


# --------------------------------------------------------------------------- USD mutations

_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w.])")
#: Value types swapped for others the parser still accepts with the same values (the schema's type is lost).
_RETYPE = {
    "int[]": ("float[]", "double[]", "uint[]", "int64[]"),
    "point3f[]": ("float3[]", "double3[]", "normal3f[]", "color3f[]"),
    "float3[]": ("double3[]", "point3f[]"),
    "normal3f[]": ("float3[]", "double3[]"),
    "texCoord2f[]": ("float2[]", "double2[]"),
    "color3f[]": ("float3[]", "double3[]"),
    "color3f": ("float3", "double3", "vector3f"),
    "float": ("double", "half"),
    "double": ("float",),
    "matrix4d": ("matrix4d[]",),
    "float2": ("double2", "texCoord2f"),
}
_BAD_NUMBERS = ("0", "-1", "1e300", "-1e300", "nan", "inf", "-inf", "1e-300", "2147483648", '"x"')


def _usda_number(rng: random.Random, line: str) -> tuple[str, str] | None:
    found = list(_NUMBER.finditer(line))[:64]
    if not found:
        return None
    m = rng.choice(found)
    old = float(m.group())
    new = rng.choice([rng.choice(_BAD_NUMBERS), repr(old + 1), repr(old - 1), repr(-old)])
    return line[: m.start()] + new + line[m.end() :], f"{m.group()} -> {new}"


def _usda_retype(rng: random.Random, line: str) -> tuple[str, str] | None:
    words = line.split()
    for w in words[:3]:
        if w in _RETYPE:
            new = rng.choice(_RETYPE[w])
            return line.replace(f"{w} ", f"{new} ", 1), f"type {w} -> {new}"
    return None


def _usda_array(rng: random.Random, line: str) -> tuple[str, str] | None:
    if "[" not in line or "," not in line:
        return None
    if rng.random() < 0.5:  # one element short
        cut = line.rfind(",")
        return line[:cut] + line[line.find("]", cut) :], "last array element dropped"
    first = line.index("[") + 1
    end = line.find(",", first)
    return line[:first] + line[first:end] + ", " + line[first:], "first array element doubled"


def mutate_usda(rng: random.Random, text: str) -> tuple[str, str]:
    """A mutated .usda text: a number, a line, a value type, an array's length, or a truncation."""
    if rng.random() < 0.06:
        n = rng.randrange(len(text))
        return text[:n], f"truncate to {n} of {len(text)} characters"
    lines = text.split("\n")
    attrs = [i for i, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith(("#", "doc"))]
    while True:
        i = rng.choice(attrs)
        op = rng.choice(["number", "number", "number", "number", "delete", "duplicate", "swap", "type", "array"])
        if op in ("number", "type", "array"):
            done = {"number": _usda_number, "type": _usda_retype, "array": _usda_array}[op](rng, lines[i])
            if done is None:
                continue
            lines[i], what = done
        elif op == "delete":
            what = f"delete {lines.pop(i).strip()[:60]!r}"
        elif op == "duplicate":
            lines.insert(i, lines[i])
            what = "duplicate"
        else:
            j = rng.choice(attrs)
            lines[i], lines[j] = lines[j], lines[i]
            what = f"swap with line {j + 1}"
        return "\n".join(lines), f"line {i + 1}: {what}"


# --------------------------------------------------------------------------- running cases


def mutated_file(base: Path, k: int, folder: Path) -> tuple[Path, str]:
    """Case ``k`` of ``base``: the mutated file (written in ``folder``, beside the base's textures) and what
    was changed."""
    rng = random.Random(f"{base.name}:{k}")
    out = folder / f"m{k}_{base.name}"
    if base.suffix == ".usda":
        text, what = mutate_usda(rng, base.read_text())
        out.write_text(text)
    else:
        data, what = mutate_gltf(rng, base.read_bytes(), base.suffix == ".glb")
        out.write_bytes(data)
    return out, what


def attempt(path: Path) -> str | None:
    """None when ``path`` imports to a Scene or raises a one-line SceneError; else what went wrong."""
    try:
        scene = exporters.import_scene(path)
    except SceneError as exc:
        msg = str(exc)
        return None if msg.strip() and "\n" not in msg else f"SceneError of {msg.count(chr(10)) + 1} lines: {msg!r}"
    except Exception as exc:  # the point of the test: any other exception is a crash
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        return f"{type(exc).__name__}: {str(exc)[:200]} (at {Path(frame.filename).name}:{frame.lineno})"
    return None if isinstance(scene, Scene) else f"returned a {type(scene).__name__}, not a Scene"


def run_cases(base: Path, cases: range, folder: Path) -> list[str]:
    """The failures (one line each, with the mutation) of ``cases`` of ``base``."""
    failures = []
    for k in cases:
        path, what = mutated_file(base, k, folder)
        bad = attempt(path)
        if bad:
            failures.append(f"{base.name} case {k} [{what}]: {bad}")
        path.unlink()
    return failures


#: (base file, number of cases): about 1,100 in all. The Snyder room and Blender's room take a second or two
#: each to recognise, so they get fewer cases; the small scenes most.
PLAN = {
    "quad.glb": 200,
    "quad.gltf": 100,
    "quad.usda": 160,
    "small.glb": 180,
    "small.gltf": 60,
    "small.usda": 120,
    "trimesh.glb": 120,
    "dcc.usda": 100,
    "snyder.glb": 12,
    "snyder.gltf": 12,
    "snyder.usda": 8,
    "blender.glb": 16,
    "blender.usda": 16,
}
#: The fast part: the first cases of the small bases (a few seconds).
FAST = {
    "quad.glb": 12,
    "quad.gltf": 6,
    "quad.usda": 8,
    "small.glb": 6,
    "small.usda": 4,
    "trimesh.glb": 4,
    "dcc.usda": 4,
}
CHUNK = 40


def _chunks() -> list:
    out = []
    for name, n in PLAN.items():
        fast = FAST.get(name, 0)
        if fast:
            out.append(pytest.param(name, 0, fast, id=f"{name}-fast"))
        for start in range(fast, n, CHUNK):
            stop = min(start + CHUNK, n)
            out.append(pytest.param(name, start, stop, id=f"{name}-{start}", marks=pytest.mark.slow))
    return out


def test_plan_has_over_a_thousand_files():
    assert sum(PLAN.values()) >= 1000 and all(FAST[k] <= PLAN[k] for k in FAST)


@pytest.mark.parametrize("name,start,stop", _chunks())
def test_mutated_files_import_or_fail_in_one_line(bases, tmp_path, name, start, stop):
    """Guards against crashes (any exception but SceneError) and multi-line errors on broken files."""
    base = bases[name]
    folder = base.parent if name.startswith("blender") else tmp_path  # Blender's textures lie beside it
    failures = run_cases(base, range(start, stop), folder)
    assert not failures, f"{len(failures)} of {stop - start} mutated files crashed the importer:\n" + "\n".join(
        failures
    )


def test_mutations_are_deterministic(bases, tmp_path):
    a = [mutated_file(bases["small.glb"], k, tmp_path)[1] for k in range(5)]
    b = [mutated_file(bases["small.glb"], k, tmp_path)[1] for k in range(5)]
    assert a == b and len(set(a)) > 1


# --------------------------------------------------------------------------- the CLI, for a handful


CLI_CASES = [("quad.glb", 3), ("quad.usda", 1), ("small.gltf", 2), ("trimesh.glb", 0)]


@pytest.mark.parametrize("name,k", slow_except(CLI_CASES, set(CLI_CASES[:2]), unpack=True))
def test_cli_on_mutated_files(bases, tmp_path, name, k):
    """Through the real command: exit 0 with the scene written, or exit 2, one ``error:`` line, nothing written."""
    path, what = mutated_file(bases[name], k, tmp_path)
    out = tmp_path / "out.json"
    r = run_cli("import", path, "-o", out)
    assert "Traceback" not in r.stderr, (what, r.stderr)
    if r.returncode == 0:
        assert out.is_file()
    else:
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), (what, r.stderr)
        assert not out.exists()
