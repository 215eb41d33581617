"""The three.js viewer: its files, a loopback-only server, a static site, and a float snapshot.

The viewer is one static page (``scene_ir_app/viewer/``: ``index.html`` and its ES modules) that loads the
scene's light bake as a glTF (:func:`exporters.gltf.to_gltf_baked`) and draws it with three.js, which is
served from the project's own npm install (``tools/node/node_modules/three``, pinned in
``tools/node/package-lock.json``). What the page is told (``viewer.json``, the glb's extras) is the
contract of :mod:`scene_ir.viewer_contract`, whose schema travels with the page.

* :mod:`.site`: :func:`site_files` is the pure step: scene (+ reference) -> {URL path: bytes or file};
  :func:`write_site` writes them as a folder that any static web server can serve.
* :mod:`.server`: :func:`serve` serves exactly those paths on 127.0.0.1; every other request is a 404
  that reads nothing from disk (no path is ever mapped onto the file system).
* :mod:`.browser`: :func:`snapshot` drives headless Chromium (``playwright-core``) to read the frame at the
  scene's camera back in float (each eye's, for a stereo rig), with the page's console messages and
  frame times; :func:`snapshot_result` makes a render result of it.
* :mod:`.record`: :func:`approximations`, what the viewer shows differently from the reference.

A scene with ``reflected_lighting`` gets a second baked room, the bake of
:func:`scene_ir.views.reflected_scene` (:func:`bakes`): the named objects are drawn from it, and their
cube maps are rendered over it alone. A camera with a stereo rig gets each eye's off-axis view and the
page's stereo modes (:data:`MODES`).
"""

from __future__ import annotations

from .browser import SnapshotMeta, chromium_path, snapshot, snapshot_channels, snapshot_result, snapshot_served
from .common import (
    BOUNCES,
    CUBE_SIZE,
    HERE,
    MODES,
    NODE_TOOLS,
    SITE_MARK,
    STEREO_DEFAULT_MODE,
    THREE_FILES,
    bakes,
    check_supported,
    main_room,
    view_names,
)
from .record import approximations
from .server import TYPES, serve, serve_in_thread, url_of
from .site import page_files, site_files, viewer_config, write_site

__all__ = [
    "BOUNCES",
    "CUBE_SIZE",
    "HERE",
    "MODES",
    "NODE_TOOLS",
    "SITE_MARK",
    "STEREO_DEFAULT_MODE",
    "THREE_FILES",
    "TYPES",
    "SnapshotMeta",
    "approximations",
    "bakes",
    "check_supported",
    "chromium_path",
    "main_room",
    "page_files",
    "serve",
    "serve_in_thread",
    "site_files",
    "snapshot",
    "snapshot_channels",
    "snapshot_result",
    "snapshot_served",
    "url_of",
    "view_names",
    "viewer_config",
    "write_site",
]
