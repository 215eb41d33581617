"""Hard cases: measurements are appended to $SCENE_IR_RECORD (JSON lines) by the suite's ``record`` fixture
(tests/conftest.py) when it is set."""
