"""The light bake: linear irradiance and outgoing radiance on a tessellation of the IR, with no renderer.

:func:`bake` tessellates every object (rectangles into ``subdiv`` × ``subdiv``
sub-quads per check cell, each face of a rectangle separately; spheres into UV
spheres) and computes, per vertex, with the analytic ray caster:

* ``visibility[light]``: for a sphere light, the fraction of the light
  sphere's cone the vertex sees unoccluded and above its horizon
  (``light_samples`` fixed directions); for a point or directional light, 0 or 1
  from one shadow ray (towards the point; along −direction to infinity);
* ``direct``: irradiance from the lights, Σ visibility · π r² L cos θ / d² for
  sphere lights (exact where the whole light is visible), visibility · I cos θ / d²
  for point lights and visibility · E cos θ for directional lights (exact);
* ``environment``: irradiance from the uniform environment, π L_env · V, with V
  the cosine-weighted fraction of the hemisphere that escapes the scene;
* ``indirect``: irradiance from light reflected by other surfaces, from a
  diffuse radiosity solve (all bounces) on gather patches
  (``gather_per_check``² per check, ``sphere_points`` per sphere).

Where the gather patches of one check cell disagree by more than ``refine``
(30%: an occluder's shadow edge crosses the cell, e.g. a patch standing in
front of a wall), the vertices of that cell get a final gather instead: the
solved radiosity seen along ``hemi_samples`` rays from the vertex itself.

Everything is linear, in the scene's radiance units (irradiance = radiance ×
sr). Environment and indirect light are solved on the gather patches and
interpolated to the vertices within each check cell (never across a check
edge, where light can change abruptly: a wall meeting a partition).
Spheres reflect diffusely in the solve (plastic: with albedo F(0) + ρ).

:func:`radiance_image` looks the bake up at the pixels a camera sees, so that
the bake can be checked against a path tracer without any rasterizer.
:func:`cached_bake` stores a bake on disk by the scene's content hash.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError
from .geometry import unit_sphere
from .ir import Camera, DirectionalLight, Plastic, PointLight, Rectangle, Scene, Sphere, SphereLight
from .raycast import camera_rays, has_surface, intersect, intersect_bundle, occluded
from .tol import tol

__all__ = [
    "BakeSettings",
    "BakedFace",
    "Bake",
    "bake",
    "interpolate",
    "ray_eps",
    "radiance_image",
    "cached_bake",
    "fibonacci_sphere",
    "light_visibility",
    "punctual_irradiance",
    "punctual_visibility",
]


@dataclass(frozen=True)
class BakeSettings:
    """Resolution of the bake (the defaults are the preview's, measured in docs/hard_cases.md)."""

    subdiv: int = 4  # sub-quads per check edge (shadow-edge resolution: check size / subdiv)
    light_samples: int = 48  # points on each light's cone for per-vertex visibility
    hemi_samples: int = 96  # cosine-weighted directions for environment visibility and the gather
    gather_per_check: int = 2  # gather patches per check edge
    sphere_segments: tuple[int, int] = (48, 24)  # UV-sphere tessellation (longitude, latitude)
    sphere_points: int = 32  # gather points per sphere
    # Final gather at the vertices of check cells whose gather patches disagree by more than this
    # fraction of their largest value (0: never): where an occluder's shadow edge crosses a cell.
    refine: float = 0.3


@dataclass
class BakedFace:
    """One drawable face: vertices, normals, triangles, albedo and the light arriving at each vertex.

    ``kind`` is 'diffuse', 'plastic', 'emitter' (``albedo`` then holds the
    emitted radiance) or 'black' (the back of a one-sided rectangle).
    """

    obj: Rectangle | Sphere | SphereLight
    index: int  # object id (1-based)
    kind: str
    positions: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    triangles: np.ndarray  # (M, 3) uint32, counter-clockwise seen from the normal's side
    albedo: np.ndarray  # (N,) diffuse reflectance (plastic: its base), or radiance for emitters
    local: np.ndarray | None = None  # (N, 2) rectangle (s, t) of each vertex
    probes: np.ndarray | None = None  # (N, 3) where each vertex's lighting is evaluated
    visibility: dict[str, np.ndarray] = field(default_factory=dict)
    direct: np.ndarray | None = None  # (N,) irradiance from the lights
    environment: np.ndarray | None = None  # (N,) irradiance from the environment
    indirect: np.ndarray | None = None  # (N,) irradiance from other surfaces

    @property
    def incident(self) -> np.ndarray:
        """Mean radiance arriving from everything but the lights: (environment + indirect) / π."""
        return (self.environment + self.indirect) / math.pi

    @property
    def radiance(self) -> np.ndarray:
        """Outgoing radiance of the diffuse part: ρ/π · (direct + environment + indirect); emitters: L.

        A plastic face's coat reflection is not included (it depends on the view).
        """
        if self.kind == "emitter":
            return self.albedo.copy()
        if self.kind == "black":
            return np.zeros(len(self.positions))
        return self.albedo / math.pi * (self.direct + self.environment + self.indirect)


@dataclass
class Bake:
    """The bake of one scene: a face list (rectangles give a front and a back face), its settings and time (s)."""

    faces: list[BakedFace]
    settings: BakeSettings
    time_s: float

    def faces_of(self, index: int) -> list[BakedFace]:
        """The faces of object ``index`` (1-based): [front, back] for a rectangle, [face] for a sphere."""
        return [f for f in self.faces if f.index == index]


# --------------------------------------------------------------------------- sample patterns


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` evenly spread unit vectors."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = math.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def _cosine_hemisphere(n: int) -> np.ndarray:
    """Deterministic cosine-weighted directions about +z (a Fibonacci spiral on the unit disc, lifted)."""
    i = np.arange(n) + 0.5
    r = np.sqrt(i / n)
    phi = math.pi * (1 + 5**0.5) * i
    x, y = r * np.cos(phi), r * np.sin(phi)
    return np.stack([x, y, np.sqrt(np.maximum(0.0, 1 - x * x - y * y))], axis=-1)


def _frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.where(np.abs(n[..., 0:1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return t, np.cross(n, t)


# --------------------------------------------------------------------------- tessellation


def _rect_faces(r: Rectangle, index: int, k: int) -> list[BakedFace]:
    """Front and back face of a rectangle: (k+1)² vertices per check cell, cells in row-major order."""
    grid = r.material.grid
    rows, cols = grid.shape
    c, u, v = (np.asarray(a, dtype=np.float64) for a in (r.center, r.u, r.v))
    n = np.asarray(r.normal)
    a = np.linspace(0, 1, k + 1)
    st, probe, rho = [], [], []
    for i in range(rows):
        for j in range(cols):
            s0, s1 = -1 + 2 * j / cols, -1 + 2 * (j + 1) / cols
            t0, t1 = -1 + 2 * i / rows, -1 + 2 * (i + 1) / rows
            ss, tt = np.meshgrid(s0 + (s1 - s0) * a, t0 + (t1 - t0) * a)
            cell = np.stack([ss.ravel(), tt.ravel()], axis=-1)
            # Lighting is probed a hair inside the check cell: a vertex on a seam (a wall
            # meeting a partition) would otherwise see past the other surface.
            centre = np.array([(s0 + s1) / 2, (t0 + t1) / 2])
            st.append(cell)
            probe.append(cell + tol.probe_inset * (centre - cell))
            rho.append(np.full(len(cell), grid[i, j]))
    q = np.arange(k)
    y, x = np.meshgrid(q, q, indexing="ij")
    base = (y * (k + 1) + x).ravel()
    quad = np.stack([np.stack([base, base + 1, base + k + 2], 1), np.stack([base, base + k + 2, base + k + 1], 1)], 1)
    quad = quad.reshape(-1, 3)
    T = np.concatenate([quad + m * (k + 1) ** 2 for m in range(rows * cols)]).astype(np.uint32)
    ST, PR, R = np.concatenate(st), np.concatenate(probe), np.concatenate(rho)
    P, PP = c + ST[:, :1] * u + ST[:, 1:] * v, c + PR[:, :1] * u + PR[:, 1:] * v
    front = BakedFace(r, index, "diffuse", P, np.tile(n, (len(P), 1)), T, R, ST, PP)
    back_kind = "diffuse" if r.material.two_sided else "black"
    back = BakedFace(r, index, back_kind, P.copy(), np.tile(-n, (len(P), 1)), T[:, ::-1].copy(), R.copy(), ST, PP)
    return [front, back]


def _sphere_face(obj: Sphere | SphereLight, index: int, segments: tuple[int, int]) -> BakedFace:
    """The UV-sphere face of a sphere (diffuse or plastic) or of a sphere light (emitter)."""
    if not isinstance(obj, (Sphere, SphereLight)):
        raise SceneError(obj.label, f"{type(obj).__name__} is not supported here")
    unit, tri = unit_sphere(*segments)
    unit = unit.astype(np.float64)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    pos = np.asarray(obj.center) + obj.radius * unit
    if isinstance(obj, SphereLight):
        return BakedFace(obj, index, "emitter", pos, unit, tri, np.full(len(pos), obj.radiance))
    mat = obj.material
    if isinstance(mat, Plastic):
        return BakedFace(obj, index, "plastic", pos, unit, tri, np.full(len(pos), mat.diffuse_reflectance))
    return BakedFace(obj, index, "diffuse", pos, unit, tri, np.full(len(pos), mat.reflectance))


def tessellate(scene: Scene, settings: BakeSettings) -> list[BakedFace]:
    """Every surface's faces, in scene order (light not yet computed); point and directional lights have none."""
    faces: list[BakedFace] = []
    for k, obj in enumerate(scene.objects, start=1):
        if not has_surface(obj):
            continue
        if isinstance(obj, Rectangle):
            faces.extend(_rect_faces(obj, k, settings.subdiv))
        else:
            faces.append(_sphere_face(obj, k, settings.sphere_segments))
    return faces


# --------------------------------------------------------------------------- direct light


def ray_eps(scene: Scene) -> float:
    """How far secondary rays start off a surface: ``tol.ray_offset`` × the largest coordinate of a surface."""
    surfaces = [o for o in scene.objects if has_surface(o)]
    ext = max([np.abs(np.asarray(o.center)).max() + getattr(o, "radius", 0.0) for o in surfaces] + [1.0])
    return tol.ray_offset * ext


def visible_fraction(scene: Scene, p: np.ndarray, n: np.ndarray, light: SphereLight, samples: int) -> np.ndarray:
    """Fraction of the light sphere's visible cap that each point p sees unoccluded and above its horizon.

    ``samples`` fixed directions spread evenly (in solid angle) over the
    cone the sphere subtends from p; 0 inside the light.
    """
    c = np.asarray(light.center, dtype=np.float64)
    light_id = scene.objects.index(light) + 1
    origin = p + ray_eps(scene) * n
    w = c - origin
    dist = np.linalg.norm(w, axis=1)
    inside = dist <= light.radius
    w /= np.maximum(dist, tol.tiny)[:, None]
    cos_max = np.sqrt(np.clip(1.0 - (light.radius / np.maximum(dist, light.radius)) ** 2, 0.0, 1.0))
    t1, t2 = _frame(w)
    k = np.arange(samples) + 0.5
    phi = math.pi * (1 + 5**0.5) * k
    cos_t = 1.0 - (k / samples)[None, :] * (1.0 - cos_max[:, None])  # uniform in solid angle over the cap
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t**2))
    d = (
        sin_t[..., None] * (np.cos(phi)[None, :, None] * t1[:, None] + np.sin(phi)[None, :, None] * t2[:, None])
        + cos_t[..., None] * w[:, None]
    )
    above = np.einsum("nkj,nj->nk", d, n) > 0
    ids, _ = intersect_bundle(scene, origin, d)
    clear = (ids == light_id) & above
    return np.where(inside, 0.0, clear.mean(axis=1))


def _towards(light: PointLight | DirectionalLight, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction from each point p (N, 3) to the light, and the distance (inf for a directional light)."""
    if isinstance(light, DirectionalLight):
        w = -np.asarray(light.unit_direction, dtype=np.float64)
        return np.tile(w, (len(p), 1)), np.full(len(p), np.inf)
    w = np.asarray(light.position, dtype=np.float64) - p
    dist = np.linalg.norm(w, axis=1)
    return w / np.maximum(dist, tol.tiny)[:, None], dist


def punctual_visibility(scene: Scene, p: np.ndarray, n: np.ndarray, light: PointLight | DirectionalLight) -> np.ndarray:
    """1 where points p (N, 3) with normals n see the light along one unoccluded shadow ray, else 0.

    The ray leaves p + ε·n (:func:`ray_eps`) towards a point light's position
    (blocked by anything closer than it) or along −direction to infinity for a
    directional light. Points whose horizon hides the light get 0.
    """
    origin = p + ray_eps(scene) * n
    w, dist = _towards(light, origin)
    above = np.einsum("ij,ij->i", w, n) > 0
    return (above & ~occluded(scene, origin, w, dist)).astype(np.float64)


def light_visibility(scene: Scene, p: np.ndarray, n: np.ndarray, light: Any, samples: int) -> np.ndarray:
    """Visibility of ``light`` from points p (N, 3) with normals n: a fraction (sphere light) or 0/1 (punctual).

    Raises
    ------
    SceneError
        For a light type the bake does not know.
    """
    if isinstance(light, SphereLight):
        return visible_fraction(scene, p, n, light, samples)
    if isinstance(light, (PointLight, DirectionalLight)):
        return punctual_visibility(scene, p, n, light)
    raise SceneError(light.label, f"{type(light).__name__} is not supported here")


def _unshadowed(light: Any, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Irradiance (scene radiance × sr) the light gives points p (N, 3) with normals n, ignoring occlusion.

    Sphere light: π r² L cos θ / max(d, r)²; point light: I cos θ / d²; directional light: E cos θ,
    cos θ clamped at 0.
    """
    if isinstance(light, SphereLight):
        d = np.asarray(light.center) - p
        dist = np.linalg.norm(d, axis=1)
        cos = np.einsum("ij,ij->i", d / np.maximum(dist, tol.tiny)[:, None], n)
        return light.intensity * np.maximum(cos, 0.0) / np.maximum(dist, light.radius) ** 2
    if isinstance(light, PointLight):
        w, dist = _towards(light, p)
        cos = np.maximum(np.einsum("ij,ij->i", w, n), 0.0)
        return np.divide(light.intensity * cos, dist**2, out=np.zeros(len(p)), where=dist > 0)
    if isinstance(light, DirectionalLight):
        w, _ = _towards(light, p)
        return light.irradiance * np.maximum(np.einsum("ij,ij->i", w, n), 0.0)
    raise SceneError(light.label, f"{type(light).__name__} is not supported here")


def punctual_irradiance(scene: Scene, light: PointLight | DirectionalLight, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Exact direct irradiance of a point (I cos θ / d²) or directional (E cos θ) light with one shadow ray each.

    Parameters
    ----------
    scene
        The scene (occluders).
    light
        The light.
    p, n
        (N, 3) surface points (scene units) and the unit normals of the side that is lit.

    Returns
    -------
    numpy.ndarray
        (N,) irradiance in the scene's radiance units × sr.
    """
    return punctual_visibility(scene, p, n, light) * _unshadowed(light, p, n)


def _direct_irradiance(scene: Scene, p: np.ndarray, n: np.ndarray, vis: dict[str, np.ndarray]) -> np.ndarray:
    """Σ over lights of visibility · unshadowed irradiance (sphere lights as seen whole from outside)."""
    e = np.zeros(len(p))
    for light in scene.lights:
        e += vis[light.name] * _unshadowed(light, p, n)
    return e


def _light_vertices(scene: Scene, faces: list[BakedFace], settings: BakeSettings) -> None:
    """Per-vertex visibility of every light and the direct irradiance it gives."""
    for f in faces:
        if f.kind in ("diffuse", "plastic"):
            probe = f.probes if f.probes is not None else f.positions
            f.visibility = {
                lt.name: light_visibility(scene, probe, f.normals, lt, settings.light_samples) for lt in scene.lights
            }
            f.direct = _direct_irradiance(scene, f.positions, f.normals, f.visibility)
        else:
            f.direct = np.zeros(len(f.positions))


# --------------------------------------------------------------------------- radiosity


@dataclass
class _Samples:
    """Gather points of the radiosity solve; ``slices[i]`` are face i's points."""

    pos: np.ndarray
    nrm: np.ndarray
    rho: np.ndarray
    slices: dict[int, slice]
    sphere_dirs: np.ndarray


def _patch_grid(obj: Rectangle, per_check: int) -> tuple[np.ndarray, tuple[int, int]]:
    rows, cols = obj.material.grid.shape
    R, C = rows * per_check, cols * per_check
    ss, tt = np.meshgrid(-1 + (2 * np.arange(C) + 1) / C, -1 + (2 * np.arange(R) + 1) / R)
    return np.stack([ss.ravel(), tt.ravel()], axis=-1), (R, C)


def _gather_points(faces: list[BakedFace], settings: BakeSettings) -> _Samples:
    """Patch centres on rectangle faces (albedo 0 on black backs), Fibonacci points on reflecting spheres."""
    g = settings.gather_per_check
    dirs = fibonacci_sphere(settings.sphere_points)
    pos, nrm, rho, slices, start = [], [], [], {}, 0
    for fi, f in enumerate(faces):
        if isinstance(f.obj, Rectangle):
            st, (R, C) = _patch_grid(f.obj, g)
            c, u, v = (np.asarray(a) for a in (f.obj.center, f.obj.u, f.obj.v))
            pos.append(c + st[:, :1] * u + st[:, 1:] * v)
            nrm.append(np.tile(f.normals[0], (len(st), 1)))
            grid = f.obj.material.grid
            cells = grid[np.arange(R) // g][:, np.arange(C) // g].reshape(-1)
            rho.append(cells if f.kind == "diffuse" else np.zeros(R * C))
        elif f.kind in ("diffuse", "plastic"):
            pos.append(np.asarray(f.obj.center) + f.obj.radius * dirs)
            nrm.append(dirs)
            mat = f.obj.material
            rho.append(
                np.full(
                    len(dirs), mat.normal_fresnel + mat.diffuse_reflectance if f.kind == "plastic" else mat.reflectance
                )
            )
        else:
            continue
        slices[fi] = slice(start, start + len(pos[-1]))
        start += len(pos[-1])
    if not pos:
        return _Samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), {}, dirs)
    return _Samples(np.concatenate(pos), np.concatenate(nrm), np.concatenate(rho), slices, dirs)


def _gather_targets(scene: Scene, faces: list[BakedFace], sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """(points, hemi_samples) index of the gather point each hemisphere ray reaches; −1 environment, −2 nothing."""
    n_dir = settings.hemi_samples
    local = _cosine_hemisphere(n_dir)
    t1, t2 = _frame(sm.nrm)
    D = local[None, :, 0:1] * t1[:, None] + local[None, :, 1:2] * t2[:, None] + local[None, :, 2:3] * sm.nrm[:, None]
    orig = sm.pos + ray_eps(scene) * sm.nrm
    ids, t = intersect_bundle(scene, orig, D)
    ids, t, dflat = ids.reshape(-1), t.reshape(-1), D.reshape(-1, 3)
    hitp = np.repeat(orig, n_dir, axis=0) + np.where(np.isfinite(t), t, 0.0)[:, None] * dflat
    target = np.full(len(ids), -2, dtype=np.int64)
    target[ids == 0] = -1
    for k in np.unique(ids[ids > 0]):
        obj = scene.objects[k - 1]
        m = np.nonzero(ids == k)[0]
        fis = [i for i, f in enumerate(faces) if f.index == k]
        if isinstance(obj, Rectangle):
            _rect_targets(obj, fis, m, dflat, hitp, sm, target, settings.gather_per_check)
        elif not isinstance(obj, SphereLight) and fis[0] in sm.slices:
            dirn = hitp[m] - np.asarray(obj.center)
            target[m] = sm.slices[fis[0]].start + np.argmax(dirn @ sm.sphere_dirs.T, axis=1)
    return target.reshape(len(sm.pos), n_dir)


def _rect_targets(obj, fis, m, dflat, hitp, sm, target, per_check) -> None:
    front, back = fis
    from_front = dflat[m] @ np.asarray(obj.normal) < 0
    c, u, v = (np.asarray(a) for a in (obj.center, obj.u, obj.v))
    q = hitp[m] - c
    _, (R, C) = _patch_grid(obj, per_check)
    jj = np.clip(((q @ u / (u @ u) + 1) / 2 * C).astype(int), 0, C - 1)
    ii = np.clip(((q @ v / (v @ v) + 1) / 2 * R).astype(int), 0, R - 1)
    for fi, sel in ((front, from_front), (back, ~from_front)):
        if fi in sm.slices:
            target[m[sel]] = sm.slices[fi].start + ii[sel] * C + jj[sel]


def _radiosity(base: np.ndarray, rho: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Outgoing radiance of every gather point: L = base + ρ · mean over its rays of L(target), to convergence."""
    out = base.copy()
    valid = target >= 0
    tgt = np.where(valid, target, 0)
    for _ in range(200):
        new = base + rho * np.where(valid, out[tgt], 0.0).mean(axis=1)
        done = np.max(np.abs(new - out)) <= tol.radiosity * max(1e-12, float(np.max(np.abs(new))))
        out = new
        if done:
            break
    return out


# --------------------------------------------------------------------------- vertices


def _bilinear(grid: np.ndarray, st: np.ndarray, cells: tuple[int, int]) -> np.ndarray:
    """Sample a (R, C) grid of patch values (cell centres over [−1, 1]²) at local coordinates ``st``.

    Interpolation stays inside each point's own check cell (``cells`` = rows, cols of the check grid).
    """
    R, C = grid.shape
    rows, cols = cells
    gy, gx = R // rows, C // cols
    ci = np.clip(np.floor((st[:, 1] + 1) / 2 * rows), 0, rows - 1).astype(int)
    cj = np.clip(np.floor((st[:, 0] + 1) / 2 * cols), 0, cols - 1).astype(int)
    x = np.clip((st[:, 0] + 1) / 2 * C - 0.5, cj * gx, cj * gx + gx - 1)
    y = np.clip((st[:, 1] + 1) / 2 * R - 0.5, ci * gy, ci * gy + gy - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, cj * gx + gx - 1), np.minimum(y0 + 1, ci * gy + gy - 1)
    fx, fy = x - x0, y - y0
    return (
        grid[y0, x0] * (1 - fx) * (1 - fy)
        + grid[y0, x1] * fx * (1 - fy)
        + grid[y1, x0] * (1 - fx) * fy
        + grid[y1, x1] * fx * fy
    )


def _to_vertices(f: BakedFace, values: np.ndarray, sm: _Samples, settings: BakeSettings) -> np.ndarray:
    """Gather-point values of one face interpolated to its vertices (at their probes)."""
    if isinstance(f.obj, Rectangle):
        _, (R, C) = _patch_grid(f.obj, settings.gather_per_check)
        c, u, v = (np.asarray(a, dtype=np.float64) for a in (f.obj.center, f.obj.u, f.obj.v))
        q = f.probes - c
        st = np.stack([q @ u / (u @ u), q @ v / (v @ v)], axis=-1)
        return _bilinear(values.reshape(R, C), st, f.obj.material.grid.shape)
    w = np.maximum(f.normals @ sm.sphere_dirs.T, 0.0) ** 8 + 1e-12
    return (w @ values) / w.sum(axis=1)


def bake(scene: Scene, settings: BakeSettings | None = None) -> Bake:
    """Bake the scene's light (see the module docstring). Pure: reads only the IR."""
    settings = settings or BakeSettings()
    t0 = time.perf_counter()
    faces = tessellate(scene, settings)
    _light_vertices(scene, faces, settings)
    env = scene.environment.radiance if scene.environment is not None else 0.0
    sm = _gather_points(faces, settings)
    for f in faces:
        f.environment = np.zeros(len(f.positions))
        f.indirect = np.zeros(len(f.positions))
    if len(sm.pos):
        vis = {lt.name: light_visibility(scene, sm.pos, sm.nrm, lt, settings.light_samples) for lt in scene.lights}
        e_direct = _direct_irradiance(scene, sm.pos, sm.nrm, vis)
        target = _gather_targets(scene, faces, sm, settings)
        v_env = (target == -1).mean(axis=1)
        out = _radiosity(sm.rho * (e_direct / math.pi + env * v_env), sm.rho, target)
        reflected = np.where(target >= 0, out[np.maximum(target, 0)], 0.0).mean(axis=1)
        for fi, f in enumerate(faces):
            if fi in sm.slices and f.kind != "black":
                f.environment = math.pi * env * _to_vertices(f, v_env[sm.slices[fi]], sm, settings)
                f.indirect = math.pi * _to_vertices(f, reflected[sm.slices[fi]], sm, settings)
        if settings.refine > 0:
            _refine(scene, faces, sm, settings, env * v_env + reflected, out, env)
    return Bake(faces, settings, time.perf_counter() - t0)


def _uneven_cells(f: BakedFace, incident: np.ndarray, settings: BakeSettings) -> np.ndarray:
    """Check cells (row-major) of a rectangle face whose gather patches' incident light differs by > refine."""
    rows, cols = f.obj.material.grid.shape
    g = settings.gather_per_check
    blocks = incident.reshape(rows, g, cols, g).transpose(0, 2, 1, 3).reshape(rows * cols, g * g)
    hi = blocks.max(axis=1)
    return np.nonzero(hi - blocks.min(axis=1) > settings.refine * np.maximum(hi, tol.tiny))[0]


def _refine(scene, faces, sm: _Samples, settings: BakeSettings, incident, out, env: float) -> None:
    """Final gather (the radiosity solution seen from the vertex itself) in uneven cells of rectangles."""
    k = settings.subdiv
    per_cell = (k + 1) ** 2
    for fi, f in enumerate(faces):
        if fi not in sm.slices or f.kind != "diffuse" or not isinstance(f.obj, Rectangle):
            continue
        cells = _uneven_cells(f, incident[sm.slices[fi]], settings)
        if not len(cells):
            continue
        idx = (cells[:, None] * per_cell + np.arange(per_cell)[None]).reshape(-1)
        pts = _Samples(f.probes[idx], f.normals[idx], np.zeros(len(idx)), sm.slices, sm.sphere_dirs)
        target = _gather_targets(scene, faces, pts, settings)
        f.environment[idx] = math.pi * env * (target == -1).mean(axis=1)
        f.indirect[idx] = math.pi * np.where(target >= 0, out[np.maximum(target, 0)], 0.0).mean(axis=1)


# --------------------------------------------------------------------------- look-up


def _rect_lookup(f: BakedFace, values: np.ndarray, st: np.ndarray, k: int) -> np.ndarray:
    """Bilinear interpolation of per-vertex ``values`` inside the sub-quad that holds each local (s, t)."""
    rows, cols = f.obj.material.grid.shape
    fs, ft = (st[:, 0] + 1) / 2 * cols, (st[:, 1] + 1) / 2 * rows
    j, i = np.clip(np.floor(fs), 0, cols - 1).astype(int), np.clip(np.floor(ft), 0, rows - 1).astype(int)
    xs, ys = (fs - j) * k, (ft - i) * k
    x0, y0 = np.clip(np.floor(xs), 0, k - 1).astype(int), np.clip(np.floor(ys), 0, k - 1).astype(int)
    fx, fy = np.clip(xs - x0, 0, 1), np.clip(ys - y0, 0, 1)
    v00 = (i * cols + j) * (k + 1) ** 2 + y0 * (k + 1) + x0
    return (
        values[v00] * (1 - fx) * (1 - fy)
        + values[v00 + 1] * fx * (1 - fy)
        + values[v00 + k + 1] * (1 - fx) * fy
        + values[v00 + k + 2] * fx * fy
    )


def _sphere_lookup(f: BakedFace, values: np.ndarray, dirs: np.ndarray, segments: tuple[int, int]) -> np.ndarray:
    """Bilinear interpolation over the UV sphere's (latitude, longitude) vertex grid at unit directions."""
    n_lon, n_lat = segments
    th = np.arccos(np.clip(dirs[:, 1], -1, 1)) / math.pi * n_lat
    ph = np.mod(np.arctan2(-dirs[:, 2], dirs[:, 0]), 2 * math.pi) / (2 * math.pi) * n_lon
    i0, j0 = np.clip(np.floor(th), 0, n_lat - 1).astype(int), np.clip(np.floor(ph), 0, n_lon - 1).astype(int)
    fi, fj = th - i0, ph - j0
    w = n_lon + 1
    v = values
    return (
        v[i0 * w + j0] * (1 - fi) * (1 - fj)
        + v[i0 * w + j0 + 1] * (1 - fi) * fj
        + v[(i0 + 1) * w + j0] * fi * (1 - fj)
        + v[(i0 + 1) * w + j0 + 1] * fi * fj
    )


def lookup(
    b: Bake, scene: Scene, ids: np.ndarray, points: np.ndarray, dirs: np.ndarray, what: str = "radiance"
) -> np.ndarray:
    """Per-vertex quantity ``what`` (a :class:`BakedFace` attribute) at surface ``points`` hit along ``dirs``.

    ``ids`` are the hit objects (0: nothing, value 0). Rectangles seen along
    ``dirs`` from their front use the front face, otherwise the back face.
    """
    out = np.zeros(len(ids))
    for k in np.unique(ids[ids > 0]):
        m = ids == k
        obj = scene.objects[k - 1]
        faces = b.faces_of(int(k))
        vals = [interpolate(b, f, getattr(f, what), points[m]) for f in faces]
        if isinstance(obj, Rectangle):
            vals[0] = np.where(dirs[m] @ np.asarray(obj.normal) < 0, vals[0], vals[1])
        out[m] = vals[0]
    return out


def interpolate(b: Bake, face: BakedFace, values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per-vertex ``values`` of one face interpolated at surface ``points`` on it (N, 3)."""
    obj = face.obj
    if isinstance(obj, Rectangle):
        c, u, v = (np.asarray(a, dtype=np.float64) for a in (obj.center, obj.u, obj.v))
        q = points - c
        st = np.stack([q @ u / (u @ u), q @ v / (v @ v)], axis=-1)
        return _rect_lookup(face, values, st, b.settings.subdiv)
    d = points - np.asarray(obj.center)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return _sphere_lookup(face, values, d, b.settings.sphere_segments)


def radiance_image(b: Bake, scene: Scene, camera: Camera | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(luminance (H, W), ids (H, W)): the bake's outgoing radiance at each pixel centre's first hit.

    Plastic coats contribute nothing here (their reflection depends on the view).
    """
    cam = camera or scene.camera
    o, d = camera_rays(cam)
    ids, t = intersect(scene, o, d)
    flat_d = d.reshape(-1, 3)
    pts = o + np.where(np.isfinite(t), t, 0.0).reshape(-1, 1) * flat_d
    lum = lookup(b, scene, ids.reshape(-1), pts, flat_d)
    return lum.reshape(ids.shape), ids


# --------------------------------------------------------------------------- cache


BAKE_FORMAT = 2  # bump when the bake's arrays or method change: old cache files then miss
_ARRAYS = ("positions", "normals", "triangles", "albedo", "local", "probes", "direct", "environment", "indirect")


def cached_bake(scene: Scene, cache_dir: str | Path, settings: BakeSettings | None = None) -> tuple[Bake, bool]:
    """:func:`bake`, stored in ``cache_dir`` by the scene's content hash and the settings.

    Returns ``(bake, hit)``. The key covers everything the bake reads
    (geometry, materials, lights, environment; not the camera or render hints),
    so a new viewpoint or image size reuses it and any other change misses.
    """
    settings = settings or BakeSettings()
    path = Path(cache_dir) / f"bake_{bake_key(scene, settings)}.npz"
    if path.is_file():
        try:
            return _load(path, scene, settings), True
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    b = bake(scene, settings)
    _store(path, b)
    return b, False


def bake_key(scene: Scene, settings: BakeSettings) -> str:
    """Hash of everything a bake reads: the scene without its camera and render hints, and the settings."""
    import hashlib
    import json

    from .scenefile import to_data

    data = {k: v for k, v in to_data(scene).items() if k not in ("camera", "render")}
    data["bake_settings"] = asdict(settings)
    data["bake_format"] = BAKE_FORMAT
    canon = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode()).hexdigest()[:32]


def _store(path: Path, b: Bake) -> None:
    from .outputs import atomic_outputs

    arrays: dict[str, Any] = {"time_s": np.array(b.time_s)}
    for i, f in enumerate(b.faces):
        arrays[f"f{i}_meta"] = np.array([f.index, ["diffuse", "plastic", "emitter", "black"].index(f.kind)])
        for a in _ARRAYS:
            if getattr(f, a) is not None:
                arrays[f"f{i}_{a}"] = getattr(f, a)
        for name, vis in f.visibility.items():
            arrays[f"f{i}_vis_{name}"] = vis
    with atomic_outputs() as outs:
        outs.write(path, lambda p: np.savez(p.open("wb"), **arrays))


def _load(path: Path, scene: Scene, settings: BakeSettings) -> Bake:
    kinds = ["diffuse", "plastic", "emitter", "black"]
    with np.load(path) as z:
        faces = []
        i = 0
        while f"f{i}_meta" in z.files:
            index, kind = (int(x) for x in z[f"f{i}_meta"])
            arr = {a: (z[f"f{i}_{a}"] if f"f{i}_{a}" in z.files else None) for a in _ARRAYS}
            vis = {lt.name: z[f"f{i}_vis_{lt.name}"] for lt in scene.lights if f"f{i}_vis_{lt.name}" in z.files}
            faces.append(BakedFace(scene.objects[index - 1], index, kinds[kind], visibility=vis, **arr))
            i += 1
        return Bake(faces, settings, float(z["time_s"]))
