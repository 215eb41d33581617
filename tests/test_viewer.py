"""The three.js viewer (#10): its server, its static site, and its frames read back from real headless Chromium.

The browser tests do not skip: without Chromium (tools/setup.sh installs Debian's package when root)
or the Node tools they fail and say what is missing. Frames are 64² (the default room's small
variant) against a 512-spp reference in 16 batches; the 256² and 512² goals are measured by
``docs/viewer.md``'s recipe, not here.
"""

from __future__ import annotations

import functools
import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from scene_ir import scenefile
from scene_ir.bake import cached_bake
from scene_ir.compare import compare
from scene_ir_app import view
from tests.helpers import ROOT, images_on_failure, issues_text, run_cli, validate_gltf, z_threshold


def _need_browser() -> None:
    assert view.chromium_path(), "no Chromium: tools/setup.sh installs Debian's chromium when run as root"
    assert (view.NODE_TOOLS / "node_modules" / "playwright-core").is_dir(), "run tools/setup.sh (npm ci)"


@pytest.fixture(scope="module")
def viewer(small_room, small_room_ref):
    """The viewer's files for the 64² room with its reference, and one snapshot of them."""
    _need_browser()
    b, _ = cached_bake(small_room, os.environ["SCENE_IR_CACHE"])
    files = view.site_files(small_room, b, small_room_ref)
    return b, files, view.snapshot_served(view.serve(files), frames=5)


def _get(port: int, path: str) -> tuple[int, bytes]:
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.request("GET", path)  # sent exactly as written: no client-side normalisation
    r = c.getresponse()
    return r.status, r.read()


# --------------------------------------------------------------------------- the page in Chromium


@pytest.mark.browser
def test_page_loads_clean_and_reads_back_float(viewer, small_room):
    _, _, rep = viewer
    assert rep["error"] is None, rep
    assert rep["console"] == [], rep["console"]  # no errors, warnings or failed requests
    assert rep["info"]["three"] == "187" and rep["info"]["float_target"] is True
    assert rep["float"] == "float32"
    cam = small_room.camera
    assert rep["luminance"].shape == (cam.height, cam.width)
    assert len(rep["frame_ms"]) == 5 and all(t > 0 for t in rep["frame_ms"])
    assert len(rep["moving_frame_ms"]) == 5 and rep["info"]["still_sub"] == 3


@pytest.mark.browser
def test_viewer_matches_the_path_tracer_per_region(viewer, small_room, small_room_ref, failure_dir):
    """Walls and patches within 4% + 3 SE (the bake's own tolerance at 64²), the spheres as a group within 15%."""
    b, _, rep = viewer
    result = view.snapshot_result(small_room, b, rep, {})
    regions = compare(small_room, small_room_ref, result)["regions"]
    checked = {
        name: r
        for name, r in regions.items()
        if r.get("bias_pct") is not None
        and r["pixels"] >= 4
        and (r["role"] in ("wall", "standard_patch", "comparison_patch") or name in ("walls", "patches"))
    }
    # Bonferroni over these regions (12 here: z_threshold(12) = 4.46 SE) would be looser than the 3 SE this
    # test has always used: kept at 3
    k = min(z_threshold(len(checked)), 3.0)
    seen = {name: r["bias_pct"] for name, r in checked.items()}
    with images_on_failure(failure_dir, small_room_ref, result, "viewer"):
        for name, r in checked.items():
            assert abs(r["bias_pct"]) <= 4.0 + k * r["bias_se_pct"], (name, r)
        assert {"standard", "comparison", "back", "floor", "walls"} <= set(seen)
        spheres = regions["spheres"]
        assert abs(spheres["bias_pct"]) <= 15.0, spheres  # plain three.js: -77 to -99% (black discs)
    print({k: f"{v:+.2f}%" for k, v in seen.items()}, "spheres", f"{spheres['bias_pct']:+.1f}%")


@pytest.mark.browser
def test_hover_readout_and_flip(viewer, small_room_ref):
    _, _, rep = viewer
    p = rep["probe"]
    x, y = (int(v) for v in p["hud"].split("(")[1].split(")")[0].split(","))  # the pixel the page says it reads
    assert abs(x - p["pixel"][0]) <= 1 and abs(y - p["pixel"][1]) <= 1, p
    live = float(rep["luminance"][y, x])
    assert f"viewer: {live:.5g}" in p["hud"], p
    ref, se = small_room_ref.luminance[y, x], small_room_ref.stderr[y, x]
    assert f"reference: {float(ref):.5g}" in p["hud"] and "±" in p["hud"], p
    assert float(p["hud"].split("±")[1].split()[0]) == pytest.approx(float(se), rel=0.05)
    assert (p["mode_after_f"], p["mode_after_ff"]) == ("reference", "live")


@pytest.mark.browser
def test_orbit_moves_the_view_and_r_restores_the_ir_camera_exactly(viewer):
    _, _, rep = viewer
    p = rep["probe"]
    assert p["after_drag"]["at_pose"] is False and p["after_drag"]["max_abs_diff"] > 0.01, p
    assert p["after_reset"] == {"max_abs_diff": 0, "at_pose": True}, p


@pytest.mark.browser
def test_page_without_webgl2_says_so(small_room):
    _need_browser()
    b, _ = cached_bake(small_room, os.environ["SCENE_IR_CACHE"])
    rep = view.snapshot_served(
        view.serve(view.site_files(small_room, b)), frames=1, extra_args=["--disable-webgl", "--disable-3d-apis"]
    )
    assert rep["error"] and "WebGL2 is not available" in rep["error"], rep
    assert "WebGL2 is not available" in rep["message"]


@pytest.mark.browser
@pytest.mark.parametrize(
    "change, message",
    [
        ({"contract_version": 0}, "viewer.json has contract version 0, but this page reads version 1"),
        ({"width": "<drop>"}, "viewer.json: missing key 'width'"),
        ({"lamps": [{"center": [0, 1], "radius": 0.5, "radiance": 1}]}, "lamps[0].center: has 2 items"),
    ],
    ids=["wrong-version", "missing-key", "wrong-type"],
)
def test_page_refuses_a_config_that_breaks_the_contract(viewer, change, message):
    """The page checks viewer.json before it uses it: one error, on the page, in the console and the API."""
    files = dict(viewer[1])
    config = json.loads(files["viewer.json"])
    config.update(change)
    config = {k: v for k, v in config.items() if v != "<drop>"}
    files["viewer.json"] = json.dumps(config).encode()
    rep = view.snapshot_served(view.serve(files), frames=1)
    assert rep["error"] and rep["error"].startswith("viewer contract: ") and message in rep["error"], rep["error"]
    assert rep["message"] == rep["error"]
    assert rep["console"] == [{"type": "error", "text": rep["error"]}], rep["console"]
    assert "views" not in rep  # no frame was read back


@pytest.mark.browser
def test_page_refuses_a_glb_that_breaks_the_contract(viewer):
    """A baked glb whose face kind is not a FaceKind (or whose contract version is another) is refused."""
    from exporters.gltf import decode, encode_glb

    files = dict(viewer[1])
    doc, binary = decode(files["scene.glb"])
    node = next(n for n in doc["nodes"] if "mesh" in n)
    node["extras"]["scene_ir"]["face"] = "glossy"
    files["scene.glb"] = encode_glb(doc, binary)
    rep = view.snapshot_served(view.serve(files), frames=1)
    want = f"viewer contract: scene.glb: node '{node['name']}' extras.scene_ir.face is \"glossy\", not one of"
    assert rep["error"] and rep["error"].startswith(want), rep["error"]
    assert rep["console"] == [{"type": "error", "text": rep["error"]}], rep["console"]


@pytest.mark.browser
def test_static_site_works_from_a_plain_web_server(tmp_path, viewer, small_room):
    """`scene-ir site` writes a folder that Python's own static server serves: the same frame, exactly."""
    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    site = tmp_path / "site"
    r = run_cli("site", scene_file, "-o", site)
    assert r.returncode == 0, r.stderr
    names = sorted(str(p.relative_to(site)) for p in site.rglob("*") if p.is_file())
    assert {"index.html", "viewer.js", "viewer.json", "scene.glb", "three/build/three.module.js"} <= set(names)
    assert not any(n.startswith(".") for n in os.listdir(tmp_path))  # no temp folder left behind
    handler = functools.partial(SimpleHTTPRequestHandler, directory=str(site))
    handler.log_message = lambda *a: None
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        rep = view.snapshot(f"http://127.0.0.1:{server.server_address[1]}/", frames=1)
    finally:
        server.shutdown()
        server.server_close()
    assert rep["error"] is None and rep["console"] == [], rep
    np.testing.assert_array_equal(rep["luminance"], viewer[2]["luminance"])


@pytest.mark.browser
def test_snapshot_bundle_through_the_cli_and_compare(tmp_path, small_room, small_room_ref):
    _need_browser()
    from scene_ir.bundle import bundle_paths, write_bundle

    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    write_bundle(bundle_paths(tmp_path / "ref", error_bars=True), small_room_ref, small_room)
    r = run_cli("view", scene_file, "--ref", tmp_path / "ref", "--snapshot", tmp_path / "view", "--frames", "3")
    assert r.returncode == 0, r.stderr
    assert "ms per frame" in r.stdout and "notice: page console" not in r.stderr
    written = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("view"))
    assert written == ["view.exr", "view.ids.png", "view.json", "view.png"], written  # one camera: one bundle
    meta = json.loads((tmp_path / "view.json").read_text())
    assert meta["renderer"].startswith("three.js") and meta["frame_ms_median"] > 0 and meta["console"] == []
    assert meta["frame_ms_moving_median"] > 0 and meta["sphere_rays_per_pixel_at_rest"] == 9
    assert any(a["item"].startswith("plastic spheres") for a in meta["approximations"])
    r = run_cli("compare", tmp_path / "ref.exr", tmp_path / "view.exr", "--scene", scene_file, "-o", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    regions = json.loads((tmp_path / "cmp.json").read_text())["regions"]
    assert abs(regions["walls"]["bias_pct"]) < 4.0


@pytest.mark.browser
def test_viewer_glb_is_valid(viewer):
    _, files, _ = viewer
    p = Path(os.environ["SCENE_IR_CACHE"]) / "viewer-scene.glb"
    p.write_bytes(files["scene.glb"])
    (report,) = validate_gltf([p])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0, issues_text(report)


# --------------------------------------------------------------------------- the server


def test_server_serves_only_its_files(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("do not serve")
    files = {"index.html": b"<html>viewer</html>", "viewer.json": b"{}", "sub/a.js": b"x"}
    server, _ = view.serve_in_thread(files)
    try:
        host, port = server.server_address
        assert host == "127.0.0.1"
        assert _get(port, "/") == (200, b"<html>viewer</html>")
        assert _get(port, "/sub/a.js") == (200, b"x")
        for path in (
            "/../secret.txt",
            "/sub/../viewer.json",
            "/%2e%2e/secret.txt",
            "/%2E%2E%2Fsecret.txt",
            "//etc/passwd",
            "/etc/passwd",
            str(secret),
            "/index.html/..",
            "/sub/",
            "/nothing",
        ):
            status, body = _get(port, path)
            assert status == 404 and b"do not serve" not in body, path
    finally:
        server.shutdown()
        server.server_close()


def _start_view(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "scene_ir_app.cli", "view", *map(str, args), "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as under a terminal
    )


@pytest.mark.slow  # bakes the room in the served process: about 6 s
def test_view_command_serves_prints_url_and_stops_on_ctrl_c(tmp_path, small_room):
    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    proc = _start_view(scene_file)
    try:
        line = proc.stdout.readline().strip()
        assert line.startswith("http://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() else "")
        port = int(line.rsplit(":", 1)[1].strip("/"))
        status, body = _get(port, "/")
        assert status == 200 and b"scene-ir viewer" in body
        status, body = _get(port, "/scene.glb")
        assert status == 200 and body[:4] == b"glTF"
        assert _get(port, "/../pyproject.toml")[0] == 404
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "viewer stopped"


@pytest.mark.slow  # `view` bakes the room (about 5 s) before it finds the port taken
def test_port_in_use_and_broken_scene_exit_2(tmp_path, small_room):
    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = run_cli("view", scene_file, "--port", port, "--no-browser")
    assert r.returncode == 2 and r.stderr.strip() == f"error: --port: port {port} on 127.0.0.1 is already in use"
    bad = tmp_path / "bad.json"
    bad.write_text(scene_file.read_text().replace('"radiance": 3.0', '"radiance": -3.0', 1))
    r = run_cli("view", bad, "--no-browser")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "radiance" in r.stderr, r.stderr
    r = run_cli("site", bad, "-o", tmp_path / "site")
    assert r.returncode == 2 and not (tmp_path / "site").exists()


@pytest.mark.slow  # `site` bakes the room (about 5 s) before it looks at the folder
def test_site_refuses_a_folder_that_is_not_a_site(tmp_path, small_room):
    scene_file = tmp_path / "room.json"
    scenefile.save(small_room, scene_file)
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    r = run_cli("site", scene_file, "-o", other)
    assert r.returncode == 2 and "not a scene-ir viewer site" in r.stderr
    assert os.listdir(other) == ["keep.txt"]
