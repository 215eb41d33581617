"""Shared test helpers (tests import them from here; fixtures live in conftest.py).

* :func:`run_cli`: the real console entry point in a subprocess.
* :data:`ALPHA` and :func:`z_threshold`: the suite's one significance level for every z-test.
* :func:`assert_regions_agree` and :func:`images_on_failure`: render comparisons that, when they fail, write
  the images they compared (reference, test, signed error) next to the failure and name the folder.
* scene comparison within float32 and the Khronos glTF validator.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
VALIDATOR = ROOT / "tools" / "node" / "validate_gltf.mjs"
#: Where a failing render comparison writes its images (git-ignored; ``SCENE_IR_TEST_FAILURES`` moves it).
FAILURES = Path(os.environ.get("SCENE_IR_TEST_FAILURES", ROOT / "test-failures"))
F32 = 2.0**-23  # float32 relative precision


def run_cli(*args, cwd=None):
    """Run the real console entry point in a subprocess; returns CompletedProcess."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run(
        [sys.executable, "-m", "scene_ir_app.cli", *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def slow_except(values, fast, *, unpack: bool = False) -> list:
    """Parameters of a matrix of quick runs (CLI subprocesses, file formats) for ``@pytest.mark.parametrize``:
    those in ``fast`` (its representatives) as they are, the rest marked ``slow``, so that `make test-fast` runs
    one of each kind and `make test` the whole matrix. ``unpack``: each value is a tuple of several arguments."""
    import pytest

    return [v if v in fast else pytest.param(*(v if unpack else (v,)), marks=pytest.mark.slow) for v in values]


# --------------------------------------------------------------------------- significance

#: The suite's one significance level: the probability that a correct renderer fails one test (one pytest
#: item, all of its z-checks together) by Monte Carlo noise alone. Each test splits it over the checks it
#: makes (Bonferroni), so a test of 20 regions is as likely to fail by chance as a test of one.
ALPHA = 1e-4


def z_threshold(n_tests: int = 1, alpha: float = ALPHA) -> float:
    """The |z| bound of one of ``n_tests`` two-sided z-checks in one test: the normal quantile 1 − α/(2n).

    Bonferroni: P(any |z_i| > bound) <= α for n checks however they are correlated. At α = 1e-4: 3.89 for one
    check, 4.06 for 2, 4.15 for 3, 4.31 for 6, 4.42 for 10, 4.57 for 20. The quantile is the normal one: a
    standard error from B batches makes z a Student t with B − 1 degrees of freedom, whose tails are wider
    for small B (a real false-alarm rate above α with 4 or 8 batches); the seeds are fixed, so each test is
    reproducible either way.
    """
    if n_tests < 1:
        raise ValueError(f"n_tests must be at least 1, not {n_tests}")
    return NormalDist().inv_cdf(1.0 - alpha / (2.0 * n_tests))


# --------------------------------------------------------------------------- images of a failed comparison


def _image_and_se(x: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """(luminance, per-pixel SE or None) of a RenderResult-like object or an array."""
    if hasattr(x, "luminance"):
        return np.asarray(x.luminance, dtype=np.float32), (
            None if getattr(x, "stderr", None) is None else np.asarray(x.stderr, dtype=np.float32)
        )
    return np.asarray(x, dtype=np.float32), None


def _panel_rgb(img: np.ndarray, scale: int) -> np.ndarray:
    from scene_ir.images import to_srgb8

    g = to_srgb8(np.nan_to_num(img, nan=0.0, posinf=1.0, neginf=0.0))
    return np.repeat(np.repeat(np.stack([g] * 3, axis=-1), scale, axis=0), scale, axis=1)


def _error_rgb(err: np.ndarray, limit: float, scale: int) -> np.ndarray:
    """Signed error as colour: red where the test is brighter, blue where darker, full at ±limit."""
    t = np.clip(np.nan_to_num(err / limit if limit > 0 else err * 0), -1.0, 1.0)
    rgb = np.ones((*err.shape, 3))
    rgb[..., 1] = 1 - np.abs(t)
    rgb[..., 0] = np.where(t < 0, 1 + t, 1.0)
    rgb[..., 2] = np.where(t > 0, 1 - t, 1.0)
    out = np.round(rgb * 255).astype(np.uint8)
    return np.repeat(np.repeat(out, scale, axis=0), scale, axis=1)


def write_failure_images(out_dir: Path | str, ref: Any, test: Any, label: str = "test", note: str = "") -> list[Path]:
    """Write what a failed render comparison compared, into ``out_dir`` (created):

    * ``ref.exr``, ``<label>.exr``: the two images, linear float32 luminance (channel ``Y``, plus ``SE`` where a
      per-pixel standard error is known);
    * ``error.exr``: the signed error ``<label> − ref`` (``Y``), linear float32, and ``Z`` = error / combined
      per-pixel SE where both images have one (or the reference alone does);
    * ``compare.png``: reference | <label> | signed error (8-bit sRGB greys; error red above, blue below the
      reference, full colour at the 99th percentile of |error|), scaled up to at least 256 pixels across;
    * ``failure.json``: the error panel's scale, the shapes and the note (the assertion message).

    Images of different sizes get no error images. Returns the files written.
    """
    import imageio.v3 as iio

    from scene_ir.images import write_exr

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (a, sa), (b, sb) = _image_and_se(ref), _image_and_se(test)
    written = []
    for name, img, se in (("ref", a, sa), (label, b, sb)):
        write_exr(out / f"{name}.exr", img, {"SE": se} if se is not None and se.shape == img.shape else None)
        written.append(out / f"{name}.exr")
    info: dict[str, Any] = {"ref_shape": list(a.shape), f"{label}_shape": list(b.shape), "note": note}
    if a.shape == b.shape and a.ndim == 2:
        err = b.astype(np.float64) - a
        extra = {}
        se = [x for x in (sa, sb) if x is not None and x.shape == a.shape]
        if se:
            comb = np.sqrt(sum(x.astype(np.float64) ** 2 for x in se))
            with np.errstate(divide="ignore", invalid="ignore"):
                extra["Z"] = np.where(comb > 0, err / comb, 0.0)
        write_exr(out / "error.exr", err, extra)
        written.append(out / "error.exr")
        finite = np.abs(err[np.isfinite(err)])
        limit = float(np.percentile(finite, 99)) if finite.size else 0.0
        scale = max(1, -(-256 // max(a.shape[1], 1)))
        gap = np.full((a.shape[0] * scale, 4, 3), 255, np.uint8)
        strip = np.concatenate(
            [_panel_rgb(a, scale), gap, _panel_rgb(b, scale), gap, _error_rgb(err, limit, scale)], axis=1
        )
        iio.imwrite(out / "compare.png", strip, extension=".png")
        written.append(out / "compare.png")
        info.update(
            error_panel_full_colour_at=limit,
            max_abs_error=float(finite.max()) if finite.size else None,
            png="reference | test | signed error (red: test brighter, blue: darker)",
        )
    (out / "failure.json").write_text(json.dumps(info, indent=2) + "\n")
    written.append(out / "failure.json")
    return written


@contextmanager
def images_on_failure(out_dir: Path | str, ref: Any, test: Any, label: str = "test") -> Iterator[None]:
    """Around a render comparison's asserts: if one fails, write the two images and their signed error to
    ``out_dir`` (:func:`write_failure_images`) and re-raise with the folder named in the message.

    ``ref`` and ``test`` are RenderResults (their per-pixel SE is kept) or (H, W) arrays, e.g. an analytic image.
    """
    try:
        yield
    except AssertionError as exc:
        msg = str(exc)
        try:
            files = write_failure_images(out_dir, ref, test, label, note=msg)
            where = f"images of this comparison: {Path(out_dir)} ({', '.join(f.name for f in files)})"
        except Exception as write_error:  # the comparison's own failure matters more
            where = f"(writing the failure images to {out_dir} failed: {write_error!r})"
        raise AssertionError(f"{msg}\n{where}") from exc


def assert_regions_agree(
    ref: Any,
    test: Any,
    names: Iterable[str] | None = None,
    *,
    out_dir: Path | str,
    at_most: float | None = None,
    slack: dict[str, float] | None = None,
    se_floor: float = 0.0,
    min_checked: int = 1,
    label: str = "test",
) -> dict[str, float]:
    """Two renders' region means agree: for every region in ``names`` (default: all of ``ref.regions``) that
    has pixels and a mean in the reference (the test must have a mean there too),

        |test − ref| <= z · hypot(se_ref, se_test, se_floor · ref) + |slack[name]|,

    with z = :func:`z_threshold` (number of regions checked), or ``at_most`` where that is smaller (a test that
    was tighter before the one significance level keeps its bound). Every region is checked before failing;
    on failure the message lists them all and the images go to ``out_dir``. Returns each region's z.
    """
    slack = slack or {}
    rows, missing = [], []
    for name in names if names is not None else list(ref.regions):
        ra, rb = ref.regions.get(name) or {}, test.regions.get(name) or {}
        if not ra.get("pixels") or ra.get("mean") is None:
            continue
        if rb.get("mean") is None:  # the reference sees it, the test does not: a failure, not a skip
            missing.append(name)
            continue
        sigma = math.hypot(ra.get("se") or 0.0, rb.get("se") or 0.0, se_floor * ra["mean"])
        rows.append((name, ra["mean"], ra.get("se"), rb["mean"], rb.get("se"), sigma))
    with images_on_failure(out_dir, ref, test, label):
        assert not missing, f"regions {missing} have pixels in the reference but no mean in the {label} render"
        assert len(rows) >= min_checked, f"only {len(rows)} regions to compare ({[r[0] for r in rows]})"
        z = z_threshold(len(rows))
        if at_most is not None:
            z = min(z, at_most)
        table, bad, zs = [], [], {}
        for name, ma, sa, mb, sb, sigma in rows:
            diff = mb - ma
            allowed = z * sigma + abs(slack.get(name, 0.0))
            zs[name] = diff / sigma if sigma > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
            ok = abs(diff) <= allowed
            table.append(
                f"{'  ' if ok else '!!'} {name:12s} ref {ma:.6g} ± {sa or 0:.3g}  {label} {mb:.6g} ± {sb or 0:.3g}  "
                f"z {zs[name]:+.2f}  slack {slack.get(name, 0.0):+.3g}"
            )
            if not ok:
                bad.append(name)
        assert not bad, f"regions {bad} differ by more than {z:.3f} SE (+ slack):\n" + "\n".join(table)
    return zs


# --------------------------------------------------------------------------- scenes and glTF files


def close(a, b, rtol=4 * F32, atol=1e-12):
    return math.isclose(float(a), float(b), rel_tol=rtol, abs_tol=atol)


def assert_scene_close(a, b, rtol=4 * F32):
    """Scenes equal up to float32 rounding of every number (names, roles, structure exactly)."""
    da, db = a.model_dump(), b.model_dump()
    _cmp(da, db, "scene", rtol)


def _cmp(x, y, path, rtol):
    if isinstance(x, dict):
        assert isinstance(y, dict) and set(x) == set(y), (path, set(x) ^ set(y) if isinstance(y, dict) else y)
        for k in x:
            _cmp(x[k], y[k], f"{path}.{k}", rtol)
    elif isinstance(x, (list, tuple)):
        assert isinstance(y, (list, tuple)) and len(x) == len(y), (path, len(x), y)
        if x and all(isinstance(v, float) for v in x):  # a vector: tolerance relative to its size
            scale = max(abs(v) for v in x)
            for i, (p, q) in enumerate(zip(x, y, strict=True)):
                assert isinstance(q, float) and abs(p - q) <= rtol * scale + 1e-12, (f"{path}[{i}]", x, y)
            return
        for i, (p, q) in enumerate(zip(x, y, strict=True)):
            _cmp(p, q, f"{path}[{i}]", rtol)
    elif isinstance(x, float) and not isinstance(x, bool):
        assert isinstance(y, (int, float)) and close(x, y, rtol), (path, x, y)
    else:
        assert x == y, (path, x, y)


def validate_gltf(paths):
    """Run the Khronos glTF-Validator (installed by tools/setup.sh) on files; returns the reports."""
    node = shutil.which("node")
    assert node, "node is missing: tools/setup.sh installs nodejs"
    assert (ROOT / "tools" / "node" / "node_modules" / "gltf-validator").is_dir(), (
        "gltf-validator is missing: run tools/setup.sh (npm ci --prefix tools/node)"
    )
    out = subprocess.run([node, str(VALIDATOR), *map(str, paths)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def issues_text(report):
    return "; ".join(f"{m['code']} {m.get('pointer', '')} {m['message']}" for m in report["issues"]["messages"])


def mat4_from_gltf(node):
    return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T


def white_furnace(radiance: float = 0.7):
    """An open white box (five two-sided albedo-1 walls, open towards the camera) under a uniform environment of
    ``radiance``, 24² pixels: every wall shows exactly ``radiance`` (the hard cases' furnace)."""
    from scene_ir import Camera, Diffuse, Rectangle, Scene, UniformEnvironment

    white = Diffuse(reflectance=1.0, two_sided=True)
    walls = [
        ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
        ((0, 1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, -1), (1, 0, 0), (0, 1, 0)),
        ((-1, 0, 0), (0, 0, -1), (0, 1, 0)),
        ((1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ]
    shapes = tuple(
        Rectangle(name=f"w{k}", role="wall", center=c, u=u, v=v, material=white) for k, (c, u, v) in enumerate(walls)
    )
    cam = Camera(origin=(0, 0, 3), target=(0, 0, 0), fov_deg=45, width=24, height=24)
    return Scene(shapes=shapes, environment=UniformEnvironment(radiance=radiance), camera=cam)
