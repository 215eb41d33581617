"""glTF containers: GLB and self-contained .gltf bytes, and decoding them back (buffers beside the file only)."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np

from scene_ir.errors import SceneError
from scene_ir.sandbox import inside_folder

from .common import FLOAT, UINT32, _gltf

__all__ = ["decode", "encode_glb", "encode_gltf", "accessor"]


def encode_glb(doc: dict[str, Any], binary: bytes) -> bytes:
    """Pack a document and its buffer as GLB bytes (pygltflib's container writer)."""
    if not binary:
        # A scene with no shapes or lights has no buffer; pygltflib would still write an empty
        # BIN chunk and a zero-length buffer, which glTF forbids: pack the JSON chunk alone.
        js = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
        js += b" " * (-len(js) % 4)
        return struct.pack("<4sII", b"glTF", 2, 20 + len(js)) + struct.pack("<I4s", len(js), b"JSON") + js
    G = _gltf()
    g = G.GLTF2().from_dict(json.loads(json.dumps(doc)))
    g.set_binary_blob(binary)
    return b"".join(g.save_to_bytes())


def encode_gltf(doc: dict[str, Any], binary: bytes) -> bytes:
    """A self-contained ``.gltf``: JSON with the buffer as a base64 data URI."""
    d = json.loads(json.dumps(doc))
    if binary:
        d["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
    return (json.dumps(d, indent=1, allow_nan=False) + "\n").encode()


def decode(data: bytes, source: str = "glTF", base_dir: Path | None = None) -> tuple[dict[str, Any], bytes]:
    """Parse GLB or glTF bytes into (document, buffer 0 bytes)."""
    try:
        if data[:4] == b"glTF":
            _, version, _ = struct.unpack_from("<4sII", data, 0)
            if version != 2:
                raise SceneError(source, f"GLB version {version}; only glTF 2.0 is read")
            g = _gltf().GLTF2.load_from_bytes(data)
            doc, binary = json.loads(g.to_json()), g.binary_blob() or b""
        else:
            doc = json.loads(data)
            binary = b""
            _check_uris(doc, base_dir or Path("."), source)
            uri = (doc.get("buffers") or [{}])[0].get("uri", "")
            if uri.startswith("data:"):
                binary = base64.b64decode(uri.split(",", 1)[1])
            elif uri:
                binary = inside_folder(uri, base_dir or Path("."), source).read_bytes()
    except SceneError:
        raise
    except (
        ValueError,
        struct.error,
        IndexError,
        KeyError,
        OSError,
        UnicodeDecodeError,
        TypeError,
        AttributeError,
    ) as exc:
        raise SceneError(source, f"not a readable glTF 2.0 file ({type(exc).__name__}: {exc})") from None
    if not isinstance(doc, dict) or doc.get("asset", {}).get("version") != "2.0":
        raise SceneError(source, "not a glTF 2.0 document (asset.version is not '2.0')")
    return doc, binary


def _check_uris(doc: Any, folder: Path, source: str) -> None:
    """Every buffer and image URI is a data URI or a file beside the document (see :mod:`scene_ir.sandbox`)."""
    if not isinstance(doc, dict):
        return
    for key in ("buffers", "images"):
        for i, item in enumerate(doc.get(key) or []):
            uri = item.get("uri") if isinstance(item, dict) else None
            if isinstance(uri, str) and uri and not uri.startswith("data:"):
                inside_folder(uri, folder, f"{source}: {key}[{i}].uri")


def accessor(doc: dict[str, Any], binary: bytes, index: int) -> np.ndarray:
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc["type"]]
    dtype = {FLOAT: np.float32, UINT32: np.uint32, 5123: np.uint16, 5121: np.uint8}[acc["componentType"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    arr = np.frombuffer(binary, dtype=dtype, count=acc["count"] * n, offset=start)
    return arr.reshape(acc["count"], n) if n > 1 else arr
