"""Bad input at every entry point: one-line error, exit status 2, nothing written; and a loader fuzz test."""

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scene_ir import SceneError, dumps, loads, snyder2005
from tests.helpers import run_cli, slow_except

GOOD = json.loads(dumps(snyder2005(width=8, height=8, spp=4)))


def mutated(path, value):
    d = json.loads(json.dumps(GOOD))
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return json.dumps(d)


BAD = {
    "nan": lambda: json.dumps(GOOD).replace('"radiance": 0.05', '"radiance": NaN'),
    "inf": lambda: json.dumps(GOOD).replace('"radius": 0.25', '"radius": Infinity', 1),
    "negative_radius": lambda: mutated(["lights", 0, "radius"], -1.0),
    "zero_radius": lambda: mutated(["shapes", 12, "radius"], 0.0),
    "zero_area": lambda: mutated(["shapes", 0, "u"], [0.0, 0.0, 0.0]),
    "degenerate": lambda: mutated(["shapes", 0, "v"], [2.5, 0.0, 0.0]),
    "reflectance": lambda: mutated(["shapes", 8, "material", "reflectance"], 1.5),
    "radiance": lambda: mutated(["lights", 1, "radiance"], -3.0),
    "duplicate": lambda: mutated(["lights", 1, "name"], "floor"),
    "unknown_key": lambda: mutated(["camera", "zoom"], 2),
    "wrong_type": lambda: mutated(["camera", "fov_deg"], "wide"),
    "missing": lambda: mutated(["camera"], KeyError),
    "truncated": lambda: json.dumps(GOOD)[:777],
    "not_json": lambda: "\x00\x01binary",
}
COMMANDS = {
    "validate": lambda f, out: ("validate", f),
    "render": lambda f, out: ("render", f, "-o", out / "ref", "--spp", "4"),
    "preview": lambda f, out: ("preview", f, "-o", out / "prev"),
    "export_glb": lambda f, out: ("export", f, "-o", out / "x.glb"),
    "export_usda": lambda f, out: ("export", f, "-o", out / "x.usda"),
    "export_xml": lambda f, out: ("export", f, "-o", out / "x.xml"),
    "compare": lambda f, out: ("compare", out / "a.exr", out / "b.exr", "--scene", f, "-o", out / "cmp"),
}
PAIRS = [
    (c, b) for c in COMMANDS for b in BAD if c == "validate" or b in ("nan", "zero_area", "duplicate", "truncated")
]
# One subprocess each (about 0.5 s): `make test-fast` runs every command once (with the NaN scene), `make test`
# the whole matrix (the other 31 pairs are marked slow).
FAST_PAIRS = {(c, b) for c, b in PAIRS if b == "nan"}


@pytest.mark.parametrize("command,bad", slow_except(PAIRS, FAST_PAIRS, unpack=True))
def test_every_command_rejects_bad_scenes(tmp_path, command, bad):
    """Guards against tracebacks, exit codes other than 2, and half-written outputs."""
    f = tmp_path / "bad.json"
    f.write_text(BAD[bad]())
    out = tmp_path / "out"
    before = sorted(p.name for p in tmp_path.rglob("*"))
    r = run_cli(*COMMANDS[command](f, out))
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


OTHER_BAD = [
    ("import", "missing.glb", "-o", "x.json"),
    ("import", "bad.usdc", "-o", "x.json"),
    ("import", "bad.glb", "-o", "x.json"),
    ("compare", "missing.exr", "missing.exr", "--scene", "good.json", "-o", "c"),
    ("compare", "bad.glb", "bad.glb", "--scene", "good.json", "-o", "c"),
    ("bench", "--quick", "-o", "b", "--ladder", "x,y"),
    ("bench", "--quick", "-o", "b", "--ladder", "2"),
    ("render", "good.json", "-o", "sub/file.txt/ref"),
    ("export", "good.json", "-o", "/proc/nope/x.glb"),
    ("snyder2005", "-o", "s.json", "--width", "0"),
    ("render", "good.json", "-o", "r", "--target-se", "abc"),
]
# `make test-fast`: the first case of each command
FAST_OTHER = {next(a for a in OTHER_BAD if a[0] == c) for c in dict.fromkeys(a[0] for a in OTHER_BAD)}


@pytest.mark.parametrize("args", slow_except(OTHER_BAD, FAST_OTHER))
def test_other_bad_input(tmp_path, args):
    (tmp_path / "good.json").write_text(json.dumps(GOOD))
    (tmp_path / "bad.usdc").write_bytes(b"PXR-USDC garbage")
    (tmp_path / "bad.glb").write_bytes(b"glTF\x02\x00\x00\x00\xff")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "file.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**6), 10**6) | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=6), c, max_size=3),
    max_leaves=6,
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


ALL_PATHS = [p for p in _paths(GOOD) if p]


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(st.sampled_from(ALL_PATHS), st.sampled_from(["set", "delete", "add"]), json_values),
        min_size=1,
        max_size=4,
    ),
    st.one_of(st.none(), st.integers(0, 40000)),
)
def test_loader_fuzz(mutations, cut):
    """Random mutations of a valid scene file: it loads a valid scene or fails with a one-line SceneError."""
    d = json.loads(json.dumps(GOOD))
    for path, op, value in mutations:
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            last = path[-1]
            if op == "set":
                node[last] = value
            elif op == "delete":
                del node[last]
            elif isinstance(node, dict):
                node[f"x_{last}"] = value
        except (KeyError, IndexError, TypeError):
            continue
    text = json.dumps(d)
    if cut is not None:
        text = text[:cut]
    try:
        scene = loads(text, source="fuzz.json")
    except SceneError as exc:
        lines = str(exc).split("\n")  # one line per problem, each naming the file
        assert all(line.startswith("fuzz.json: ") for line in lines) and len(lines) == len(exc.problems)
    else:
        assert loads(dumps(scene)) == scene
