"""#20 probe: a denoised render's regions against its own undenoised regions (the sidecar's ``raw_regions``,
the same pixels) and, interior pixels, against a bench reference (``out/<bench>/cache/reference_*.npz``).

Usage: PYTHONPATH=. python tools/probes/denoised_regions.py REFERENCE.npz PREFIX.exr [...] (the default room, 512²).
"""

import json
import sys

import numpy as np

from scene_ir import snyder2005
from scene_ir.bundle import read_bundle
from tests.test_guided import room_regions

scene = snyder2005(width=512, height=512)
ref = np.load(sys.argv[1])
regs = room_regions(scene)
keep = list(regs)
for exr in sys.argv[2:]:
    img = read_bundle(exr)
    den, raw = img.meta["regions"], img.meta["raw_regions"]
    own = {
        n: [round(100 * (den[n]["mean"] / raw[n]["mean"] - 1), 3), round(100 * raw[n]["se"] / raw[n]["mean"], 3)]
        for n in [*keep, "walls"]
        if n in den
    }
    vs_ref = {
        n: round(100 * (float(img.luminance[regs[n].mask].mean()) / float(ref["mean"][regs[n].mask].mean()) - 1), 3)
        for n in keep
    }
    print(exr, "wall_s", img.meta.get("wall_s"))
    print("  denoised vs its raw regions, % [difference, raw SE]:", json.dumps(own))
    print("  denoised vs the reference, interior pixels, %:", json.dumps(vs_ref))
