"""Compare 64 x 64 Cycles luminance images (render_cycles.py's .npy) with a
Mitsuba 3 reference of the same scene, region by region (SIZE=128 in the
environment for 128 x 128). Run with the
project's environment:

    .venv/bin/python docs/blender/compare_mitsuba.py SCENE.json OUTDIR [A.npy B.npy ...]

Renders (once, into OUTDIR) the Mitsuba reference at 64 x 64, 1024 spp, box
filter, and the object-id map from scene_ir.raycast.id_map; then prints each
image's mean over the interior pixels of each region (pixels whose four
neighbours see the same object) relative to the reference.
"""

import json
import os
import sys

import numpy as np

from exporters.mitsuba import render_reference
from scene_ir import load
from scene_ir.ir import replace
from scene_ir.raycast import id_map

scene_path, outdir, images = sys.argv[1], sys.argv[2], sys.argv[3:]
os.makedirs(outdir, exist_ok=True)
ref_path = os.path.join(outdir, "mitsuba.npy")
ids_path = os.path.join(outdir, "ids.npy")
scene = load(scene_path)
size = int(os.environ.get("SIZE", "64"))  # SIZE=128 for 128 x 128 (one reference per OUTDIR and size)
scene = replace(scene, camera=replace(scene.camera, width=size, height=size))
names = [o.name for o in scene.objects]
roles = {o.name: o.role for o in scene.objects}
if not os.path.exists(ref_path):
    ids, _ = id_map(scene)
    np.save(ids_path, ids)
    np.save(ref_path, render_reference(scene, spp=1024, rfilter="box", threads=2).luminance)
ids, ref = np.load(ids_path), np.load(ref_path)
if os.environ.get("AGAINST"):  # AGAINST=X.npy: relative to that image instead (e.g. EEVEE's native room)
    ref = np.load(os.environ["AGAINST"])

inner = np.ones_like(ids, bool)
for shift in [(1, 0), (-1, 0), (0, 1), (0, -1)]:
    inner &= np.roll(ids, shift, (0, 1)) == ids
inner[0, :] = inner[-1, :] = inner[:, 0] = inner[:, -1] = False
groups = {
    "walls": [n for n in names if roles[n] == "wall"],
    "back": ["back"],
    "floor": ["floor"],
    "roof": ["roof"],
    "mid_left+right": ["mid_left", "mid_right"],
    "standard": ["standard"],
    "comparison": ["comparison"],
    "spheres": [n for n in names if roles[n] == "sphere"],
}
masks = {g: inner & np.isin(ids, [names.index(n) + 1 for n in ns]) for g, ns in groups.items()}
print(f"{'image':34s}", " ".join(f"{g:>15s}" for g in groups))
print(
    f"{os.environ.get('AGAINST', 'mitsuba 1024 spp (reference)')[-34:]:34s}",
    " ".join(f"{ref[m].mean():15.5f}" for m in masks.values()),
)
for f in images:
    im = np.load(f)
    rel = [100 * (im[m].mean() / ref[m].mean() - 1) for m in masks.values()]
    print(f"{os.path.basename(f)[:-4]:34s}", " ".join(f"{x:+14.2f}%" for x in rel))
print("interior pixels", json.dumps({g: int(m.sum()) for g, m in masks.items()}))
