"""The application floor of scene-ir: commands that drive the core and the exporters.

Three floors, every import running downward:

* ``scene_ir`` (the core): the IR, scene files, builders, geometry, ray
  casting, the light bake, statistics and render results. Imports no
  renderer, exporter, GUI, plotting or browser library.
* ``exporters``: one module per target (Mitsuba, glTF, USD, pyrender
  preview). Each imports only the core, never another exporter.
* ``scene_ir_app`` (this package): the command line (:mod:`.cli`), the
  speed-against-error bench (:mod:`.bench`) and the comparison picture
  (:mod:`.compare_plot`). It may import anything below it.

A new command goes here; a new renderer or file format goes in ``exporters/``;
renderer-neutral computation goes in ``scene_ir/``. ``tests/test_layers.py``
enforces the rule.
"""
