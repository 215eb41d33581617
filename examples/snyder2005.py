"""The main job through the Python API: build the Snyder (2005) room, save it,
path-trace the reference with Mitsuba 3, write the render bundle (EXR, SE,
batches, PNG, id map, sidecar) and print the two patches' luminances with
their Monte Carlo standard errors.

    python examples/snyder2005.py [out_dir] [spp]
"""

import sys
from pathlib import Path

from exporters.mitsuba import render_reference
from scene_ir import save, snyder2005
from scene_ir.bundle import bundle_paths, write_bundle

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/example")
spp = int(sys.argv[2]) if len(sys.argv) > 2 else 256

scene = snyder2005(standard_depth=-8.5)  # the published default room (docs/snyder2005.md)
save(scene, out / "scene.json")

paths = bundle_paths(out / "ref", error_bars=True)  # checked writable before the render starts
ref = render_reference(scene, spp=spp)  # llvm_ad_mono when libLLVM >= 16 is present, 16 batches
write_bundle(paths, ref, scene, str(out / "scene.json"))  # all files appear together, or none

print(f"{ref.meta['variant']}, {ref.meta['spp']} spp, {ref.meta['wall_s']:.1f} s -> {out}/")
for name in ("standard", "comparison"):
    r = ref.regions[name]
    print(f"{name:>10}: L = {r['mean']:.4f} ± {r['se']:.4f} over {r['pixels']} pixels")
