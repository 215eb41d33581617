"""Scene files: exact JSON round trip, published JSON Schema, loader errors."""

import json
import math
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scene_ir.scenefile as sf
from scene_ir import (
    Camera,
    Diffuse,
    Plastic,
    Rectangle,
    RenderHints,
    Scene,
    SceneError,
    Sphere,
    SphereLight,
    UniformEnvironment,
    dumps,
    load,
    loads,
    scene_hash,
)

SCHEMA_FILE = Path(__file__).resolve().parents[1] / "scene_ir" / "schema" / "scene-v1.schema.json"

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
unit = st.floats(min_value=0.0, max_value=1.0)
positive = st.floats(min_value=1e-6, max_value=1e3)
vec = st.tuples(finite, finite, finite)


@st.composite
def rectangles(draw, name):
    # axis-aligned pairs of half-edges are exactly perpendicular
    a, b = draw(st.sampled_from([(0, 1), (0, 2), (1, 2)]))
    u = [0.0, 0.0, 0.0]
    v = [0.0, 0.0, 0.0]
    u[a] = draw(positive) * draw(st.sampled_from([-1, 1]))
    v[b] = draw(positive) * draw(st.sampled_from([-1, 1]))
    if draw(st.booleans()):
        rows, cols = draw(st.integers(1, 4)), draw(st.integers(1, 4))
        mat = Diffuse(
            checks=tuple(tuple(draw(unit) for _ in range(cols)) for _ in range(rows)), two_sided=draw(st.booleans())
        )
    else:
        mat = Diffuse(reflectance=draw(unit), two_sided=draw(st.booleans()))
    role = draw(st.sampled_from([None, "wall", "standard_patch", "comparison_patch"]))
    return Rectangle(name=name, role=role, center=draw(vec), u=tuple(u), v=tuple(v), material=mat)


@st.composite
def spheres(draw, name):
    if draw(st.booleans()):
        mat = Plastic(
            diffuse_reflectance=draw(unit), int_ior=draw(st.floats(1.1, 3.0)), ext_ior=draw(st.floats(1.0, 1.1))
        )
    else:
        mat = Diffuse(reflectance=draw(unit))
    return Sphere(name=name, role="sphere", center=draw(vec), radius=draw(positive), material=mat)


@st.composite
def scenes(draw):
    n = draw(st.integers(0, 4))
    shapes = tuple(draw(st.one_of(rectangles(f"s{i}"), spheres(f"s{i}"))) for i in range(n))
    lights = tuple(
        SphereLight(name=f"l{i}", center=draw(vec), radius=draw(positive), radiance=draw(st.floats(0, 1e4)))
        for i in range(draw(st.integers(0, 2)))
    )
    env = draw(st.one_of(st.none(), st.builds(UniformEnvironment, radiance=st.floats(0, 10))))
    cam = Camera(
        origin=(0.0, 0.0, 1.0),
        target=draw(st.tuples(finite, finite, st.just(-3.0))),
        up=(0.0, 1.0, 0.0),
        fov_deg=draw(st.floats(1, 170)),
        fov_axis=draw(st.sampled_from(["x", "y"])),
        width=draw(st.integers(1, 4096)),
        height=draw(st.integers(1, 4096)),
    )
    hints = RenderHints(
        spp=draw(st.integers(1, 100000)),
        max_depth=draw(st.sampled_from([-1, 1, 5])),
        seed=draw(st.integers(0, 2**31 - 1)),
    )
    return Scene(name="gen", shapes=shapes, lights=lights, environment=env, camera=cam, render=hints)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_round_trip_is_exact(scene):
    text = dumps(scene)
    back = loads(text)
    assert back == scene
    assert dumps(back) == text
    assert scene_hash(back) == scene_hash(scene)


def test_round_trip_default_room(room, tmp_path):
    p = tmp_path / "room.json"
    sf.save(room, p)
    assert load(p) == room
    # bit-exact floats, e.g. the 8-bit check values k/255
    assert load(p).get("floor").material.checks == room.get("floor").material.checks


def test_published_schema_is_current():
    """The committed schema file is what the code generates (regenerate with `scene-ir schema -o`)."""
    assert json.loads(SCHEMA_FILE.read_text()) == sf.json_schema()


def test_schema_accepts_room_and_rejects_bad(room):
    schema = json.loads(SCHEMA_FILE.read_text())
    data = json.loads(dumps(room))
    jsonschema.validate(data, schema)
    bad = json.loads(dumps(room))
    bad["shapes"][0]["colour"] = 1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
    bad = json.loads(dumps(room))
    bad["lights"][0]["radius"] = "big"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


def mutate(room, fn):
    data = json.loads(dumps(room))
    fn(data)
    return json.dumps(data)


@pytest.mark.parametrize(
    "fn,fragments",
    [
        (lambda d: d["shapes"][3].__setitem__("foo", 1), ["shapes[3] rectangle 'left'", "foo", "Extra inputs"]),
        (lambda d: d["shapes"][3]["center"].__setitem__(1, "x"), ["shapes[3] rectangle 'left'", "center[1]", "'x'"]),
        (lambda d: d["shapes"][0]["u"].__setitem__(0, True), ["rectangle 'floor'", "u[0]"]),
        (lambda d: d["camera"].__setitem__("width", 1.5), ["camera.width", "1.5"]),
        (lambda d: d["camera"].__setitem__("width", "64"), ["camera.width", "'64'"]),
        (lambda d: d["environment"].__setitem__("radiance", "0.1"), ["environment.radiance"]),
        (lambda d: d["lights"][1].__setitem__("radius", -1), ["lights[1] sphere_light 'light_right'", "radius"]),
        (lambda d: d["lights"][1].__setitem__("name", "floor"), ["name is used twice"]),
        (lambda d: d["shapes"][0].__setitem__("type", "box"), ["shapes[0]", "'box'"]),
        (lambda d: d["shapes"][0].__delitem__("center"), ["rectangle 'floor'", "center", "Field required"]),
        (lambda d: d.__setitem__("shapes", 5), ["shapes", "array"]),
        (
            lambda d: d["shapes"][5]["material"]["checks"][0].__setitem__(0, 1.5),
            ["shapes[5] rectangle 'mid_left'", "material", "checks[0][0]"],
        ),
        (lambda d: d.__setitem__("version", 3), ["version"]),
        (lambda d: d.__setitem__("format", "gltf"), ["format"]),
    ],
)
def test_loader_errors_name_the_place(room, fn, fragments):
    with pytest.raises(SceneError) as info:
        loads(mutate(room, fn), source="room.json")
    msg = str(info.value)
    assert msg.startswith("room.json: ") and "\n" not in msg
    for f in fragments:
        assert f in msg, (f, msg)


@pytest.mark.parametrize(
    "text,frag",
    [
        ("", "not valid JSON"),
        ('{"a": NaN}', "NaN is not allowed"),
        ('{"a": Infinity}', "Infinity"),
        ("[1, 2]", "JSON object"),
        ('{"format": "scene-ir", "version": 1', "not valid JSON"),
    ],
)
def test_loader_rejects_broken_text(text, frag):
    with pytest.raises(SceneError, match=frag):
        loads(text)


def test_truncated_file(room, tmp_path):
    p = tmp_path / "cut.json"
    p.write_text(dumps(room)[:5000])
    with pytest.raises(SceneError, match="not valid JSON"):
        load(p)


def test_huge_and_binary_files(tmp_path, monkeypatch):
    p = tmp_path / "big.json"
    p.write_text(" " * 2000)
    monkeypatch.setattr(sf, "MAX_FILE_BYTES", 1000)
    with pytest.raises(SceneError, match="limited to 1000"):
        load(p)
    b = tmp_path / "x.json"
    b.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(SceneError, match="not a UTF-8"):
        load(b)
    with pytest.raises(SceneError, match="No such file"):
        load(tmp_path / "missing.json")


def test_non_finite_never_written(room):
    text = dumps(room)
    assert "NaN" not in text and "Infinity" not in text
    assert _finite_tree(json.loads(text))
    assert math.isfinite(json.loads(text)["environment"]["radiance"])


def _finite_tree(x):
    if isinstance(x, float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(_finite_tree(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite_tree(v) for v in x)
    return True


def test_explicit_none_where_the_default_is_not_none_round_trips(room):
    """A light's role None is not its default ('light'): the file must say so (found by tests/hard's fuzz)."""
    from scene_ir import replace

    scene = replace(room, lights=(replace(room.lights[0], role=None), *room.lights[1:]))
    data = json.loads(dumps(scene))
    assert data["lights"][0]["role"] is None and data["lights"][1]["role"] == "light"
    assert loads(dumps(scene)) == scene
    assert scene_hash(room) == scene_hash(loads(dumps(room)))


def break_several(d):
    """Four independent mistakes in four objects (and a second one in the camera)."""
    d["shapes"][2]["material"] = {"type": "diffuse", "reflectance": 1.5}
    d["shapes"][3]["center"][1] = "x"
    d["lights"][1]["radius"] = -1
    d["camera"]["shift_x"] = 1e9
    d["camera"]["width"] = 0
    d["render"]["spp"] = 0


def test_loader_lists_every_error(room):
    """Every invalid value is listed, one line each with the path to the field, in file order."""
    with pytest.raises(SceneError) as info:
        loads(mutate(room, break_several), source="room.json")
    lines = str(info.value).split("\n")
    assert lines == [
        "room.json: shapes[2] rectangle 'back': material: reflectance must lie in [0, 1] (got 1.5)",
        "room.json: shapes[3] rectangle 'left': center[1]: Input should be a valid number (got 'x')",
        "room.json: lights[1] sphere_light 'light_right': radius must be > 0 (got -1.0)",
        "room.json: camera: width must lie in [1, 16384] (got 0)",
        "room.json: camera: shift_x must lie in [-1, 1] (got 1000000000.0): beyond, the image window no longer "
        "overlaps the centred one",
        "room.json: render: spp must lie in [1, 16777216] (got 0)",
    ]
    assert info.value.lines == tuple(lines)


def test_bounded_values_are_in_the_schema(room):
    """The new bounds are in the published schema too, so a schema validator refuses what the loader refuses."""
    validator = jsonschema.Draft202012Validator(sf.json_schema())
    for fn in (
        lambda d: d["camera"].__setitem__("shift_x", 1e9),
        lambda d: d["camera"].__setitem__("width", 10**5),
        lambda d: d["render"].__setitem__("spp", 2**25),
    ):
        data = json.loads(mutate(room, fn))
        assert not validator.is_valid(data)
        with pytest.raises(SceneError):
            sf.from_data(data)
    assert validator.is_valid(json.loads(dumps(room)))
    defs = sf.json_schema()["$defs"]
    assert "overlaps" in defs["Camera"]["properties"]["shift_x"]["description"]
