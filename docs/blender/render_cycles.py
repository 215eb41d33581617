"""Import a USD/glTF file (or open a .blend) and render it with Cycles on the CPU,
64 x 64, as linear luminance; for comparing encodings, not a reference.

    /work/bpyenv/bin/python docs/blender/render_cycles.py FILE OUT [SPP] ['{"importer_option": value}']

Writes OUT.exr (Cycles' linear RGBA) and OUT.npy (64 x 64 float32 Rec.709
luminance, top row first, the layout of scene_ir.raycast.id_map).
Environment variables: WORLD=0.05 gives the pre-made world that radiance
(default 0: glTF has no environment, and USD's DomeLight replaces it);
SOFT_FALLOFF_OFF=1 turns "Soft Falloff" off on every imported light;
LIGHT_RADIUS=r sets every light's radius to r (soft falloff off, on with
SOFT_FALLOFF_ON=1; for the native room of build_room.py --blend); ENGINE=EEVEE renders with EEVEE,
ray tracing on, SPP samples, instead of Cycles (needs OpenGL/EGL);
SEED=n sets Cycles' seed (default 0); SIZE=n renders n x n (default 64).

Settings: box filter 1 px, no adaptive sampling, no denoising, no clamping,
no glossy filter, 128 bounces of every kind, 2 threads, Standard view
transform (not applied to the EXR).
"""

import json
import os
import sys
import time

import bpy
import numpy as np

path, out = sys.argv[1], sys.argv[2]
spp = int(sys.argv[3]) if len(sys.argv) > 3 else 64
opts = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
size = int(os.environ.get("SIZE", "64"))

bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.world = bpy.data.worlds.new("World")
e = float(os.environ.get("WORLD", "0"))
sc.world.node_tree.nodes["Background"].inputs["Color"].default_value = (e, e, e, 1.0)
t0 = time.time()
if path.endswith(".blend"):
    bpy.ops.wm.open_mainfile(filepath=path)
    sc = bpy.context.scene
elif path.endswith((".glb", ".gltf")):
    bpy.ops.import_scene.gltf(filepath=path, **opts)
else:
    bpy.ops.wm.usd_import(filepath=path, **opts)
if os.environ.get("SOFT_FALLOFF_OFF"):
    for o in sc.objects:
        if o.type == "LIGHT":
            o.data.use_soft_falloff = False
if os.environ.get("LIGHT_RADIUS"):
    for o in sc.objects:
        if o.type == "LIGHT":
            o.data.shadow_soft_size = float(os.environ["LIGHT_RADIUS"])
            o.data.use_soft_falloff = bool(os.environ.get("SOFT_FALLOFF_ON"))
sc.camera = [o for o in sc.objects if o.type == "CAMERA"][0]
r = sc.render
r.engine = "CYCLES"
r.resolution_x = r.resolution_y = size
r.resolution_percentage = 100
c = sc.cycles
c.device = "CPU"
c.samples = spp
c.use_adaptive_sampling = False
c.use_denoising = False
c.seed = int(os.environ.get("SEED", "0"))
c.pixel_filter_type = "BOX"
c.filter_width = 1.0
c.max_bounces = c.diffuse_bounces = c.glossy_bounces = 128
c.transmission_bounces = c.transparent_max_bounces = 128
c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
c.blur_glossy = 0.0
if os.environ.get("ENGINE") == "EEVEE":
    r.engine = "BLENDER_EEVEE"
    sc.eevee.taa_render_samples = spp
    sc.eevee.use_raytracing = True
    r.filter_size = 0.0
r.threads_mode = "FIXED"
r.threads = 2
sc.view_settings.view_transform = "Standard"
r.image_settings.file_format = "OPEN_EXR"
r.image_settings.color_depth = "32"
r.filepath = os.path.abspath(out) + ".exr"
t1 = time.time()
bpy.ops.render.render(write_still=True)
t2 = time.time()
img = bpy.data.images.load(r.filepath)
px = np.array(img.pixels[:], dtype=np.float32).reshape(size, size, 4)[::-1]  # Blender rows start at the bottom
lum = 0.2126 * px[..., 0] + 0.7152 * px[..., 1] + 0.0722 * px[..., 2]
np.save(out + ".npy", lum)
print(f"RENDER {os.path.basename(path)} spp={spp} import {t1 - t0:.2f}s render {t2 - t1:.1f}s mean {lum.mean():.5f}")
