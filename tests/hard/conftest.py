"""Hard cases: measurements are appended to $SCENE_IR_RECORD (JSON lines) when it is set."""

import json
import os

import pytest


@pytest.fixture
def record(request):
    def _record(**values):
        path = os.environ.get("SCENE_IR_RECORD")
        if path:
            with open(path, "a") as f:
                f.write(json.dumps({"test": request.node.nodeid, **values}) + "\n")

    return _record
