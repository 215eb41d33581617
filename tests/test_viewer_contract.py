"""The viewer's contract (scene_ir.viewer_contract): the face kinds, the versions the Python and the page
read, viewer.json against the schema the site writes, and the size of the page's JavaScript functions.

The page's own checks of a wrong config (in headless Chromium) are in tests/test_viewer.py.
"""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from scene_ir.bake.faces import BakedFace, FaceKind
from scene_ir.viewer_contract import (
    MODE_NAMES,
    SCHEMA_FILE,
    VIEWER_CONTRACT_VERSION,
    ViewerConfig,
    contract_schema,
)
from scene_ir_app import view
from tests.helpers import ROOT

JS = sorted((ROOT / "scene_ir_app" / "viewer").glob("*.js"))
MAX_JS_FUNCTION_LINES = 80


def test_face_kind_is_an_enum_and_strings_still_work(small_room):
    assert [k.value for k in FaceKind] == ["diffuse", "plastic", "emitter", "black"]
    z = np.zeros((1, 3))
    face = BakedFace(small_room.objects[0], 1, "black", z, z, np.zeros((0, 3), np.uint32), np.zeros(1))
    assert face.kind is FaceKind.BLACK and face.kind == "black"
    assert np.array_equal(face.radiance, [0.0])
    with pytest.raises(ValueError):
        BakedFace(small_room.objects[0], 1, "glossy", z, z, np.zeros((0, 3), np.uint32), np.zeros(1))
    schema = contract_schema()
    assert schema["$defs"]["FaceKind"]["enum"] == [k.value for k in FaceKind]


def test_the_page_reads_the_contract_version_python_writes():
    text = (ROOT / "scene_ir_app" / "viewer" / "contract.js").read_text()
    (js,) = re.findall(r"export const CONTRACT_VERSION = (\d+);", text)
    assert int(js) == VIEWER_CONTRACT_VERSION
    assert f'"{SCHEMA_FILE}"' in text
    assert MODE_NAMES == view.MODES
    assert contract_schema()["contract_version"] == VIEWER_CONTRACT_VERSION


def test_config_model_refuses_a_wrong_version_and_a_missing_key():
    from pydantic import ValidationError

    good = {
        "contract_version": VIEWER_CONTRACT_VERSION, "glb": "scene.glb", "width": 4, "height": 4,
        "camera_target": [0, 0, -1], "cube_size": 8, "bounces": 1, "environment": 0.0,
        "views": {"mono": {"offset": 0, "shift_x": 0, "near": 0.1, "far": 10}}, "snapshot_views": ["mono"],
        "modes": ["mono"], "default_mode": "mono", "lamps": [], "reflected": None, "approximations": [],
        "reference": None,
    }  # fmt: skip
    ViewerConfig.model_validate(good)
    with pytest.raises(ValidationError):
        ViewerConfig.model_validate({**good, "contract_version": VIEWER_CONTRACT_VERSION + 1})
    with pytest.raises(ValidationError):
        ViewerConfig.model_validate({k: v for k, v in good.items() if k != "width"})


@pytest.mark.slow  # bakes the 64² room (about 5 s, cached)
@pytest.mark.parametrize("stereo", [False, True], ids=["mono", "stereo"])
def test_site_config_validates_against_the_written_schema(small_room, small_room_ref, stereo):
    import jsonschema

    from tests.test_viewer_stereo import stereo_of

    scene = stereo_of(small_room) if stereo else small_room
    b, alt, _ = view.bakes(scene, os.environ["SCENE_IR_CACHE"])
    files = view.site_files(scene, b, None if stereo else small_room_ref, alt)
    schema = json.loads(files[SCHEMA_FILE])
    config = json.loads(files[view.SITE_MARK])
    assert schema == json.loads(json.dumps(contract_schema()))
    jsonschema.validate(config, {**schema, "$ref": "#/$defs/ViewerConfig"})
    assert config["contract_version"] == VIEWER_CONTRACT_VERSION
    assert (config["reference"] is None) == stereo
    with pytest.raises(jsonschema.ValidationError):  # the schema can fail: a key left out
        jsonschema.validate(
            {k: v for k, v in config.items() if k != "views"}, {**schema, "$ref": "#/$defs/ViewerConfig"}
        )


def _code_only(text: str) -> str:
    """``text`` with comments, strings and template literals blanked (newlines kept), so braces are code's."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.index("*/", i) + 2
        elif c in "'\"`":
            j = i + 1
            while text[j] != c:
                j += 2 if text[j] == "\\" else 1
            j += 1
        else:
            out.append(c)
            i += 1
            continue
        out.append(re.sub(r"[^\n]", " ", text[i:j]))
        i = j
    return "".join(out)


def js_function_lengths(text: str) -> list[tuple[int, int]]:
    """(first line, number of lines) of every braced function in JavaScript ``text`` (``function`` or ``=> {``)."""
    code = _code_only(text)
    found = []
    for m in re.finditer(r"\bfunction\b[^{;]*\{|=>\s*\{", code):
        depth, j = 0, m.end() - 1
        while True:
            depth += {"{": 1, "}": -1}.get(code[j], 0)
            if depth == 0:
                break
            j += 1
        first = code.count("\n", 0, m.start()) + 1
        found.append((first, code.count("\n", m.start(), j) + 1))
    return found


def test_js_function_scan_finds_a_long_function():
    body = "\n".join(f"  const a{i} = `{{${i}}}`; // }}" for i in range(85))
    text = f"const s = '{{';\nfunction long() {{\n{body}\n}}\nconst f = () => {{ return 1; }};\n"
    assert js_function_lengths(text) == [(2, 87), (89, 1)]


def test_no_viewer_js_function_is_longer_than_80_lines():
    lengths = {p.name: js_function_lengths(p.read_text()) for p in JS}
    assert {"viewer.js", "passes.js", "contract.js"} <= set(lengths) and sum(map(len, lengths.values())) > 30
    long = {name: [(line, n) for line, n in found if n > MAX_JS_FUNCTION_LINES] for name, found in lengths.items()}
    assert not any(long.values()), f"functions over {MAX_JS_FUNCTION_LINES} lines at (line, lines): {long}"
