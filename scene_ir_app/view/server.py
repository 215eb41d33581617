"""The viewer's HTTP server: loopback only, and it knows a fixed table of URL paths (nothing maps onto disk)."""

from __future__ import annotations

import errno
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from scene_ir.errors import SceneError

from .site import content

TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".json": "application/json",
    ".glb": "model/gltf-binary",
    ".f32": "application/octet-stream",
}


def _handler(files: dict[str, bytes | Path]) -> type[BaseHTTPRequestHandler]:
    """A request handler that knows only ``files``: any other path, however spelled, is a 404."""
    table = {"/" + k: v for k, v in files.items()}
    table["/"] = files["index.html"]

    class Handler(BaseHTTPRequestHandler):
        server_version = "scene-ir-viewer"

        def _send(self, body: bool) -> None:
            path = urlsplit(self.path).path  # deliberately not unquoted: '%2e%2e' is just an unknown name
            value = table.get(path)
            if value is None:
                self.send_error(404, "not a file of this viewer")
                return
            data = content(value)
            name = "index.html" if path == "/" else path
            self.send_response(200)
            self.send_header("Content-Type", TYPES.get(Path(name).suffix, "application/octet-stream"))
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if body:
                self.wfile.write(data)

        def do_GET(self) -> None:  # noqa: N802 (http.server's naming)
            self._send(True)

        def do_HEAD(self) -> None:  # noqa: N802
            self._send(False)

        def log_message(self, format: str, *args: Any) -> None:  # quiet: the URL line is the output
            pass

    return Handler


def serve(files: dict[str, bytes | Path], port: int = 0) -> ThreadingHTTPServer:
    """A server for ``files`` bound to 127.0.0.1:``port`` (0: a free port); call ``serve_forever``."""
    try:
        server = ThreadingHTTPServer(("127.0.0.1", port), _handler(files))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise SceneError("--port", f"port {port} on 127.0.0.1 is already in use") from None
        raise SceneError("--port", f"cannot listen on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    server.daemon_threads = True
    return server


def url_of(server: ThreadingHTTPServer) -> str:
    return f"http://127.0.0.1:{server.server_address[1]}/"


def serve_in_thread(files: dict[str, bytes | Path], port: int = 0) -> tuple[ThreadingHTTPServer, threading.Thread]:
    """Start :func:`serve` on a daemon thread (for snapshots and tests); stop with ``server.shutdown()``."""
    server = serve(files, port)
    t = threading.Thread(target=server.serve_forever, daemon=True)
    t.start()
    return server, t
