"""scene-ir: describe a vision-science stimulus scene once, render and export it anywhere.

This package is the renderer-neutral core: the IR (:mod:`scene_ir.ir`), scene
files (:mod:`scene_ir.scenefile`), scene builders (:mod:`scene_ir.snyder2005`),
analytic ray casting for object-id maps (:mod:`scene_ir.raycast`) and
statistics (:mod:`scene_ir.stats`), render results and their files (:mod:`scene_ir.result`, :mod:`scene_ir.bundle`). It imports no renderer,
exporter, GUI, plotting or browser library: renderers and formats live in
``exporters``, commands in ``scene_ir_app``.
"""

from .errors import SceneError
from .ir import (
    Camera,
    Diffuse,
    Plastic,
    Rectangle,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    UniformEnvironment,
    replace,
)
from .scenefile import dumps, load, loads, save, scene_hash
from .snyder2005 import snyder2005

__version__ = "0.1.0"

__all__ = [
    "Camera",
    "Diffuse",
    "Plastic",
    "Rectangle",
    "RenderHints",
    "Scene",
    "SceneError",
    "Sphere",
    "SphereLight",
    "UniformEnvironment",
    "dumps",
    "load",
    "loads",
    "replace",
    "save",
    "scene_hash",
    "snyder2005",
]
