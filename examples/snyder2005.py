"""The main job through the Python API: build the Snyder (2005) room, save it,
path-trace the reference with Mitsuba 3, write the images and print the
two patches' luminances with their Monte Carlo standard errors.

    python examples/snyder2005.py [out_dir] [spp]
"""

import json
import sys
from pathlib import Path

from exporters.mitsuba import render_reference
from scene_ir import save, scene_hash, snyder2005
from scene_ir.images import write_exr, write_ids_png, write_png

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/example")
spp = int(sys.argv[2]) if len(sys.argv) > 2 else 256
out.mkdir(parents=True, exist_ok=True)

scene = snyder2005(standard_depth=-8.5)  # the published default room
save(scene, out / "scene.json")

ref = render_reference(scene, spp=spp, batches=8)  # llvm_ad_mono when libLLVM >= 16 is present
write_exr(out / "ref.exr", ref.luminance)  # float32 linear luminance
write_exr(out / "ref.se.exr", ref.stderr)  # its per-pixel standard error
write_png(out / "ref.png", ref.luminance)  # 8-bit sRGB, for looking at
write_ids_png(out / "ref.ids.png", ref.ids)
(out / "ref.json").write_text(json.dumps({"scene_sha256": scene_hash(scene), **ref.meta, "regions": ref.regions}))

print(f"{ref.meta['variant']}, {ref.meta['spp']} spp, {ref.meta['wall_s']:.1f} s -> {out}/")
for name in ("standard", "comparison"):
    r = ref.regions[name]
    print(f"{name:>10}: L = {r['mean']:.4f} ± {r['se']:.4f} over {r['pixels']} pixels")
