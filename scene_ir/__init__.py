"""scene-ir: describe a vision-science stimulus scene once, render and export it anywhere.

This package is the renderer-neutral core:

* the IR (:mod:`scene_ir.ir`), scene files (:mod:`scene_ir.scenefile`) and
  builders (:mod:`scene_ir.snyder2005`);
* geometry and analytic ray casting (:mod:`scene_ir.geometry`,
  :mod:`scene_ir.raycast`, :mod:`scene_ir.frame`);
* the light bake and shading from it (:mod:`scene_ir.bake`, :mod:`scene_ir.shade`);
* statistics, render results and their files (:mod:`scene_ir.stats`,
  :mod:`scene_ir.result`, :mod:`scene_ir.bundle`, :mod:`scene_ir.compare`);
* display mapping (:mod:`scene_ir.display`), importer path rules
  (:mod:`scene_ir.sandbox`) and every tolerance (:mod:`scene_ir.tol`).

It imports no renderer, exporter, GUI, plotting or browser library:
renderers and formats live in ``exporters``, commands in ``scene_ir_app``.
"""

import logging

from .errors import SceneError
from .ir import (
    Camera,
    Diffuse,
    DirectionalLight,
    Plastic,
    PointLight,
    Rectangle,
    ReflectedLighting,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    StereoRig,
    UniformEnvironment,
    replace,
)
from .scenefile import dumps, load, loads, save, scene_hash
from .snyder2005 import snyder2005

__version__ = "0.1.0"

# The library floors say what they notice through loggers ("scene_ir", "exporters") and never print; the
# application (scene_ir_app.cli) decides where messages go. Silent until it does (trimesh's convention).
logging.getLogger("scene_ir").addHandler(logging.NullHandler())

__all__ = [
    "Camera",
    "Diffuse",
    "DirectionalLight",
    "Plastic",
    "PointLight",
    "Rectangle",
    "ReflectedLighting",
    "RenderHints",
    "Scene",
    "SceneError",
    "Sphere",
    "SphereLight",
    "StereoRig",
    "UniformEnvironment",
    "dumps",
    "load",
    "loads",
    "replace",
    "save",
    "scene_hash",
    "snyder2005",
]
