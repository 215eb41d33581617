"""Exporters and renderers built on the scene IR.

One module per target (trimesh style); each imports its heavy dependency
when used and says what to install if it is missing. They depend on
``scene_ir`` and never on each other.

* :mod:`exporters.mitsuba` — Mitsuba 3 dict/XML and the reference renderer.
"""

#: File extension -> module that writes it (``scene-ir export`` dispatches on this).
EXPORT_FORMATS = {".xml": "exporters.mitsuba"}
