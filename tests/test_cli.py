"""The command-line contract: outputs, sidecar, and bad input -> exit 2, one line, nothing on disk."""

import json
import os

import imageio.v3 as iio
import numpy as np
import pytest

from scene_ir import dumps, load, snyder2005
from scene_ir.images import read_exr, srgb_decode
from scene_ir.raycast import id_map
from tests.helpers import run_cli, slow_except


def files_under(path):
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    r = run_cli("snyder2005", "-o", d / "s.json", "--width", "48", "--height", "40", "--spp", "16")
    assert r.returncode == 0, r.stderr
    r = run_cli("render", d / "s.json", "-o", d / "out" / "ref", "--seed", "7", "--batches", "4")
    assert r.returncode == 0, r.stderr
    return d, r


def test_snyder2005_and_validate(tmp_path):
    r = run_cli("snyder2005", "-o", tmp_path / "a.json", "--no-spheres", "--standard-depth", "-3", "--seed", "19")
    assert r.returncode == 0, r.stderr
    s = load(tmp_path / "a.json")
    assert s == snyder2005(standard_depth=-3, spheres=False)
    v = run_cli("validate", tmp_path / "a.json")
    assert v.returncode == 0 and v.stdout.startswith("ok: ")


def test_render_outputs(rendered):
    d, r = rendered
    out = d / "out"
    assert files_under(out) == ["ref.batches.exr", "ref.exr", "ref.ids.png", "ref.json", "ref.png", "ref.se.exr"]
    import OpenEXR

    with OpenEXR.File(str(out / "ref.exr")) as f:
        chans = f.channels()
        assert list(chans) == ["Y"] and chans["Y"].pixels.dtype == np.float32
    lum = read_exr(out / "ref.exr")
    from scene_ir.images import read_exr_channels

    batches = read_exr_channels(out / "ref.batches.exr")
    assert sorted(batches) == ["B0", "B1", "B2", "B3"]
    np.testing.assert_allclose(np.mean([batches[k] for k in batches], axis=0), lum, rtol=1e-6, atol=1e-7)
    se = read_exr(out / "ref.se.exr")
    assert lum.shape == (40, 48) and np.isfinite(lum).all() and (se >= 0).all()
    png = iio.imread(out / "ref.png")
    assert png.dtype == np.uint8 and png.shape == (40, 48)
    # PNG is the sRGB encoding of the EXR, to 8-bit precision
    dec = srgb_decode(png / 255.0)
    ok = lum < 1
    assert np.abs(dec[ok] - lum[ok]).max() < 0.01
    side = json.loads((out / "ref.json").read_text())
    scene = load(d / "s.json")
    ids = iio.imread(out / "ref.ids.png")
    assert np.array_equal(ids, id_map(scene)[0])
    assert side["ids_legend"][str(ids.max())]["name"] == scene.objects[ids.max() - 1].name
    for key in ("scene_sha256", "mitsuba_version", "drjit_version", "variant", "spp", "seeds", "wall_s", "regions"):
        assert key in side
    # the one seed scheme (scene_ir.stats): batch b of base seed s uses (s·100003 + b) mod 2^32
    assert side["spp"] == 16 and side["seeds"] == [7 * 100_003 + b for b in range(4)]
    std = side["regions"]["standard"]
    assert std["pixels"] > 0 and std["se"] > 0 and std["mean"] > 0
    assert np.mean(lum[ids == scene.objects.index(scene.get("standard")) + 1]) == pytest.approx(std["mean"], rel=1e-5)
    assert "standard" in r.stdout and "comparison" in r.stdout and "±" in r.stdout


def test_export_xml(tmp_path, rendered):
    d, _ = rendered
    r = run_cli("export", d / "s.json", "-o", tmp_path / "x" / "room.xml")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x" / "room.xml").is_file()
    assert len(list((tmp_path / "x" / "room_textures").glob("*.exr"))) == 8


def bad_json(tmp_path, fn):
    data = json.loads(dumps(snyder2005(width=8, height=8, spp=4)))
    fn(data)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(data))
    return p


BAD_CASES = [
    "missing",
    "broken",
    "radius",
    "unknown_key",
    "wrong_type",
    "nan",
    "bad_spp",
    "bad_variant",
    "bad_ext",
    "unwritable",
    "no_args",
    "unknown_command",
    "bad_depth",
]
# one subprocess each: `make test-fast` runs these (a file, a value, an option, an output, the parser), `make test` all
FAST_CASES = {"missing", "broken", "nan", "bad_variant", "bad_ext", "unwritable", "no_args"}


@pytest.mark.parametrize("case", slow_except(BAD_CASES, FAST_CASES))
def test_bad_input_exit_2_one_line_no_output(tmp_path, case):
    out = tmp_path / "out"
    good = bad_json(tmp_path, lambda d: None)
    if case == "missing":
        args = ("render", tmp_path / "nope.json", "-o", out / "ref")
    elif case == "broken":
        (tmp_path / "b.json").write_text('{"format": "scene-ir",')
        args = ("render", tmp_path / "b.json", "-o", out / "ref")
    elif case == "radius":
        args = ("render", bad_json(tmp_path, lambda d: d["lights"][0].__setitem__("radius", 0)), "-o", out / "ref")
    elif case == "unknown_key":
        args = ("validate", bad_json(tmp_path, lambda d: d["camera"].__setitem__("zoom", 2)))
    elif case == "wrong_type":
        args = (
            "export",
            bad_json(tmp_path, lambda d: d["shapes"][0].__setitem__("center", "here")),
            "-o",
            out / "x.xml",
        )
    elif case == "nan":
        p = tmp_path / "n.json"
        p.write_text(good.read_text().replace('"radiance": 0.05', '"radiance": NaN'))
        args = ("render", p, "-o", out / "ref")
    elif case == "bad_spp":
        args = ("render", good, "-o", out / "ref", "--spp", "0")
    elif case == "bad_variant":
        args = ("render", good, "-o", out / "ref", "--variant", "opengl")
    elif case == "bad_ext":
        args = ("export", good, "-o", out / "scene.obj")
    elif case == "unwritable":
        (tmp_path / "afile").write_text("x")
        args = ("render", good, "-o", tmp_path / "afile" / "ref")
    elif case == "no_args":
        args = ()
    elif case == "unknown_command":
        args = ("frobnicate",)
    elif case == "bad_depth":
        args = ("snyder2005", "-o", out / "s.json", "--standard-depth", "4")
    before = files_under(tmp_path)
    r = run_cli(*args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    assert "Traceback" not in r.stderr
    assert files_under(tmp_path) == before  # nothing half-written


def test_failure_mid_write_leaves_nothing(tmp_path, monkeypatch):
    from scene_ir import outputs

    def boom(p):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        with outputs.atomic_outputs() as outs:
            outs.write(tmp_path / "new" / "a.txt", lambda p: p.write_text("a"))
            outs.write(tmp_path / "new" / "b.txt", boom)
    assert files_under(tmp_path) == []
    with outputs.atomic_outputs() as outs:
        outs.write(tmp_path / "c.txt", lambda p: p.write_text("c"))
    assert (tmp_path / "c.txt").read_text() == "c"
    assert oct(os.stat(tmp_path / "c.txt").st_mode & 0o777) != oct(0o600)


@pytest.mark.slow
@pytest.mark.parametrize("ext", [".glb", ".gltf", ".usda", ".usdc", ".usdz"])
def test_export_import_round_trip_cli(rendered, tmp_path, ext):
    from tests.helpers import assert_scene_close

    d, _ = rendered
    r = run_cli("export", d / "s.json", "-o", tmp_path / f"room{ext}")
    assert r.returncode == 0, r.stderr
    assert "approximations:" in r.stdout
    if ext in (".glb", ".gltf"):  # glTF has no environment light; USD has a DomeLight
        assert "environment" in r.stdout
    r = run_cli("import", tmp_path / f"room{ext}", "-o", tmp_path / "back.json")
    assert r.returncode == 0, r.stderr
    assert_scene_close(load(tmp_path / "back.json"), load(d / "s.json"))


@pytest.mark.parametrize("ext", [".glb", ".usda"])
def test_import_bad_file_exit_2(tmp_path, ext):
    bad = tmp_path / f"x{ext}"
    bad.write_bytes(b"\x00\x01garbage")
    r = run_cli("import", bad, "-o", tmp_path / "out.json")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("error: ")
    assert not (tmp_path / "out.json").exists()


@pytest.mark.parametrize("command", ["validate", "render", "export"])
def test_every_error_of_a_file_listed(tmp_path, command):
    """A scene file with several independent mistakes lists each on its own line, exits 2, writes nothing."""
    data = json.loads(dumps(snyder2005()))
    data["shapes"][2]["material"] = {"type": "diffuse", "reflectance": 1.5}
    data["lights"][0]["radius"] = -1
    data["camera"]["shift_x"] = 1e9  # rendered black with exit 0 before it was bounded
    data["render"]["max_depth"] = 0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    out = {"validate": (), "render": ("-o", tmp_path / "ref"), "export": ("-o", tmp_path / "room.glb")}[command]
    before = files_under(tmp_path)
    r = run_cli(command, bad, *out)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    where = f"error: {bad}: "
    assert r.stderr.strip().splitlines() == [
        where + "shapes[2] rectangle 'back': material: reflectance must lie in [0, 1] (got 1.5)",
        where + "lights[0] sphere_light 'light_left': radius must be > 0 (got -1.0)",
        where + "camera: shift_x must lie in [-1, 1] (got 1000000000.0): beyond, the image window no longer overlaps "
        "the centred one",
        where + "render: max_depth must be -1 (unlimited) or >= 1 (got 0)",
    ]
    assert files_under(tmp_path) == before  # nothing written
