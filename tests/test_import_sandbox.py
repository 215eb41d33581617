"""Importers read nothing outside the imported file's folder; a failing import prints exactly one line."""

from __future__ import annotations

import json

import pytest

from exporters import gltf, usd
from scene_ir import SceneError
from scene_ir.sandbox import inside_folder
from tests.helpers import run_cli


def one_error_line(r) -> str:
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


@pytest.fixture(scope="module")
def room_gltf(tmp_path_factory, small_room):
    """A .gltf whose buffer is a file beside it (the usual external-buffer layout)."""
    d = tmp_path_factory.mktemp("gltf")
    doc, binary = gltf.to_gltf(small_room)
    (d / "room.bin").write_bytes(binary)
    doc["buffers"][0]["uri"] = "room.bin"
    (d / "room.gltf").write_text(json.dumps(doc))
    return d, doc


def test_external_buffer_beside_the_file_is_read(room_gltf, tmp_path):
    d, _ = room_gltf
    r = run_cli("import", d / "room.gltf", "-o", tmp_path / "back.json")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "back.json").is_file()


@pytest.mark.parametrize(
    "uri, what",
    [
        ("../../../../etc/passwd", "outside its folder"),
        ("%2e%2e/%2e%2e/etc/passwd", "outside its folder"),
        ("sub/../../room.bin", "outside its folder"),
        ("/etc/passwd", "absolute"),
        ("file:///etc/passwd", "remote"),
        ("http://127.0.0.1:9/room.bin", "remote"),
    ],
)
def test_gltf_uri_leaving_the_folder_is_refused(room_gltf, tmp_path, uri, what):
    d, doc = room_gltf
    bad = json.loads(json.dumps(doc))
    bad["buffers"][0]["uri"] = uri
    p = tmp_path / "evil.gltf"
    p.write_text(json.dumps(bad))
    line = one_error_line(run_cli("import", p, "-o", tmp_path / "out.json"))
    assert what in line and "buffers[0].uri" in line
    assert not (tmp_path / "out.json").exists()


def test_gltf_image_uri_is_checked_too(room_gltf, tmp_path):
    _, doc = room_gltf
    bad = json.loads(json.dumps(doc))
    bad["images"] = [{"uri": "../secret.png"}]
    p = tmp_path / "img.gltf"
    p.write_text(json.dumps(bad))
    with pytest.raises(SceneError, match=r"images\[0\]\.uri.*outside its folder"):
        gltf.read(p)


def test_symlink_out_of_the_folder_is_refused(room_gltf, tmp_path):
    d, doc = room_gltf
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "room.bin").write_bytes((d / "room.bin").read_bytes())
    inner = tmp_path / "inner"
    inner.mkdir()
    (inner / "link.bin").symlink_to(outside / "room.bin")
    bad = json.loads(json.dumps(doc))
    bad["buffers"][0]["uri"] = "link.bin"
    (inner / "a.gltf").write_text(json.dumps(bad))
    with pytest.raises(SceneError, match="outside its folder"):
        gltf.read(inner / "a.gltf")


@pytest.mark.parametrize(
    "header, body, what",
    [
        ("subLayers = [@/etc/passwd@]", "", "absolute"),
        ("subLayers = [@../../x.usda@]", "", "outside its folder"),
        ("", 'def Xform "W" (references = @../ref.usda@</R>) {}', "outside its folder"),
        ("", 'def Xform "W" (payload = @http://127.0.0.1:9/p.usda@</R>) {}', "remote"),
    ],
)
def test_usd_dependency_leaving_the_folder_is_refused(tmp_path, header, body, what):
    p = tmp_path / "evil.usda"
    p.write_text(f"#usda 1.0\n(\n    {header}\n)\n{body}\n")
    line = one_error_line(run_cli("import", p, "-o", tmp_path / "out.json"))
    assert what in line, line
    assert not (tmp_path / "out.json").exists()


def test_usd_nested_layer_is_followed(tmp_path):
    """A sublayer beside the file is allowed, but what *it* references is checked as well."""
    (tmp_path / "inner.usda").write_text("#usda 1.0\n(\n    subLayers = [@/etc/hostname@]\n)\n")
    p = tmp_path / "outer.usda"
    p.write_text("#usda 1.0\n(\n    subLayers = [@inner.usda@]\n)\n")
    with pytest.raises(SceneError, match="absolute"):
        usd.check_dependencies(p)


def test_broken_usd_prints_one_line(tmp_path):
    p = tmp_path / "broken.usda"
    p.write_text("#usda 1.0\n(\n  garbage garbage\n")
    one_error_line(run_cli("import", p, "-o", tmp_path / "out.json"))


def test_inside_folder_rules(tmp_path):
    assert inside_folder("a/b.bin", tmp_path, "x") == (tmp_path / "a" / "b.bin").resolve()
    assert inside_folder("a/../b.bin", tmp_path, "x") == (tmp_path / "b.bin").resolve()
    with pytest.raises(SceneError, match="outside"):
        inside_folder("../b.bin", tmp_path / "sub", "x", root=tmp_path / "sub")
    assert inside_folder("../b.bin", tmp_path / "sub", "x", root=tmp_path) == (tmp_path / "b.bin").resolve()
