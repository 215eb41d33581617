"""Assemble the IR scene from what a reader found: shapes, lights (bulbs merged), camera, environment."""

from __future__ import annotations

import math
import re

import numpy as np

from ..colour import scaled_colour
from ..colour_io import from_rgb, matching, parse
from ..errors import SceneError
from ..geometry import snapped as _v
from ..images import srgb_decode
from ..ir import (
    ROLES,
    Diffuse,
    DirectionalLight,
    Disk,
    Plastic,
    PointLight,
    Rectangle,
    ReflectedLighting,
    RenderHints,
    Scene,
    Sphere,
    SphereLight,
    UniformEnvironment,
)
from ..tol import tol
from .checks import grid_from_colours, grid_from_texture, rect_frame
from .materials import Surface, classify
from .report import ImportReport
from .shapes import DiskFit, Refused, SphereFit, fit_disk, fit_sphere, planar_parts, rectangle_of, unnoised, weld
from .source import ImportOptions, SourceLight, SourceMesh, SourceScene

__all__ = ["recognize"]

_NAME = re.compile(r"[^A-Za-z0-9_.\-]")


class _Names:
    """File names → valid, unique IR names (other characters become '_')."""

    def __init__(self) -> None:
        self.used: set[str] = set()

    def __call__(self, name: str) -> str:
        clean = _NAME.sub("_", name or "object")[:120]
        if not re.match(r"[A-Za-z_]", clean):
            clean = "_" + clean
        out, k = clean, 2
        while out in self.used:
            out, k = f"{clean}_{k}", k + 1
        self.used.add(out)
        return out


def _sphere_note(fit: SphereFit) -> str:
    return (
        f"tessellated sphere ({fit.triangles} triangles) read as the exact sphere: its facets lie up to "
        f"{fit.facet_gap:.3%} of the radius inside it (silhouette), its volume is {fit.volume_error:.3%} smaller"
    )


def _note_sphere(mesh: SourceMesh, fit: SphereFit, exact: bool, rep: ImportReport) -> None:
    if not (exact and mesh.tagged in ("sphere", "sphere_light")):
        rep.approx(mesh.label, _sphere_note(fit))


def _fit(mesh: SourceMesh) -> tuple[SphereFit, np.ndarray, float, bool]:
    """The sphere of a mesh: (fit, centre, radius, exact). Fitted in the node's frame when its matrix is a
    similarity (rotation × uniform scale); a unit sphere about the local origin takes the matrix's exact centre
    and scale."""
    m = mesh.matrix
    if m is not None and mesh.local is not None:
        lin = m[:3, :3]
        scale = unnoised(float(np.cbrt(abs(np.linalg.det(lin)))))
        if scale > 0 and np.abs(lin.T @ lin - scale**2 * np.eye(3)).max() <= tol.import_sphere_vertex * scale**2:
            f = fit_sphere(mesh.local, mesh.triangles)
            if abs(f.radius - 1.0) <= tol.import_sphere_vertex and np.linalg.norm(f.center) <= tol.import_sphere_vertex:
                return f, m[:3, 3].astype(np.float64), scale, True
            return f, lin @ f.center + m[:3, 3], f.radius * scale, False
    f = fit_sphere(mesh.positions, mesh.triangles)
    return f, f.center, f.radius, False


def _uniform_value(mesh: SourceMesh, surf: Surface, shape: str = "sphere"):
    """A sphere's or disk's single reflectance (an IR value): the factor times a uniform texture or uniform vertex
    colours, per channel."""
    value = np.asarray(surf.factor, dtype=np.float64)
    tex = mesh.material.base_texture
    if tex is not None:
        codes = tex.codes[..., :3]
        if np.any(codes != codes.reshape(-1, codes.shape[-1])[0]):
            raise Refused(f"has a varying texture '{tex.name}': a scene-ir {shape} has one reflectance")
        c = codes.reshape(-1, codes.shape[-1])[0] / tex.max_code
        c = srgb_decode(c) if tex.encoding == "srgb" else c
        value = value * (np.repeat(c, 3) if len(c) == 1 else c[:3])
    if mesh.colors is not None:
        col = mesh.colors[np.unique(mesh.triangles)]
        if np.abs(col - col[0]).max() > tol.import_grey * max(float(np.abs(col).max()), tol.tiny):
            raise Refused(f"has varying vertex colours: a scene-ir {shape} has one reflectance")
        value = value * col[0, :3]
    return _reflectance(value, mesh.material.exact_value)


def _reflectance(rgb: np.ndarray, exact=None):
    """The IR reflectance of a linear RGB (grey when the channels agree; the writer's exact value where kept)."""
    rgb = np.clip(np.asarray(rgb, dtype=np.float64), 0.0, None)
    if rgb.max() > 1.0:
        raise Refused(f"has a reflectance above 1 ({rgb.max():.6g})")
    return matching(rgb, exact, reflectance=True)


def _cells(grid: np.ndarray, exact) -> tuple[tuple, ...]:
    """The IR cells of an RGB grid (rows, cols, 3), each the writer's exact value where it kept one that matches."""
    ok = isinstance(exact, (list, tuple)) and len(exact) == grid.shape[0]
    ok = ok and all(isinstance(r, (list, tuple)) and len(r) == grid.shape[1] for r in exact)
    return tuple(
        tuple(_reflectance(grid[i, j], exact[i][j] if ok else None) for j in range(grid.shape[1]))
        for i in range(grid.shape[0])
    )


def _rect_material(mesh: SourceMesh, frame, surf: Surface, approximate: bool, rep: ImportReport):
    """The IR material of one rectangle of ``mesh`` (checks from its texture or vertex colours)."""
    if surf.kind == "plastic":
        rho = _reflectance(surf.factor, mesh.material.exact_value)
        return Plastic(diffuse_reflectance=rho, int_ior=surf.int_ior, ext_ior=surf.ext_ior), surf.desc
    two = bool(mesh.material.double_sided)
    grid, desc = np.full((1, 1, 3), 1.0), surf.desc
    tex = mesh.material.base_texture
    if tex is not None:
        grid, info, notes = grid_from_texture(frame, tex, approximate)
        for n in notes:
            rep.approx(mesh.label, n)
        desc = (
            f"checks {info['rows']}x{info['cols']} from image '{tex.name}' ({info['texels_per_cell'][0]}x"
            f"{info['texels_per_cell'][1]} texels per cell, {info['encoding']}), {surf.desc}"
        )
    if mesh.colors is not None:
        cgrid = grid_from_colours(frame, mesh.positions, mesh.triangles, mesh.colors)
        if tex is not None and cgrid.shape[:2] != (1, 1):
            raise Refused("has both a check texture and vertex colours that vary (scene-ir reads one of the two)")
        if tex is None:
            desc = f"checks {cgrid.shape[0]}x{cgrid.shape[1]} from vertex colours, {surf.desc}"
        grid = grid * cgrid
    grid = grid * np.asarray(surf.factor, dtype=np.float64)
    if grid.shape[:2] == (1, 1):  # the file's cells are kept as they are, even when their values agree
        rho = _reflectance(grid[0, 0], mesh.material.exact_value)
        if mesh.colors is not None:
            desc = f"uniform reflectance {_show(rho)}, {surf.desc}"
        return Diffuse(reflectance=rho, two_sided=two), desc
    return Diffuse(checks=_cells(grid, mesh.material.exact_checks), two_sided=two), desc


def _show(value) -> str:
    """A value for the report: a grey number, or the colour's record."""
    return f"{value:.6g}" if isinstance(value, float) else str(value.model_dump(mode="json"))


def _rectangles(mesh: SourceMesh, surf: Surface, names: _Names, opts: ImportOptions, rep: ImportReport):
    """Every rectangle of ``mesh`` (one per planar part), or :class:`Refused` with the first part's reason."""
    local = mesh.local is not None and mesh.matrix is not None
    pos, tri = (mesh.local, mesh.triangles) if local else (mesh.positions, mesh.triangles)
    parts, area, normal = planar_parts(pos, tri)
    if not parts:
        raise Refused("has no triangles of non-zero area")
    fits = [rectangle_of(pos, tri, p, area, normal) for p in parts]
    out = []
    for k, fit in enumerate(fits):
        part_tri = tri[fit.triangles]
        frame = rect_frame(fit, pos, tri, mesh.uvs, mesh.matrix if local else None)
        sub = SourceMesh(mesh.label, mesh.name, pos, part_tri, mesh.material, mesh.uvs, mesh.colors)
        material, desc = _rect_material(sub, frame, surf, opts.approximate, rep)
        name = names(mesh.name if len(fits) == 1 else f"{mesh.name}.{k}")
        c, u, v = frame.world
        r = Rectangle(name=name, role=mesh.role, center=_v(c), u=_v(u), v=_v(v), material=material)
        out.append(r)
        rep.add(mesh.label, f"rectangle '{name}' ({desc})")
    return out


def _off_plane(p: np.ndarray) -> float:
    """Largest distance of a vertex from the plane through three others (a few vertices: a non-planar quad)."""
    best = 0.0
    for i in range(len(p)):
        rest = np.delete(p, i, axis=0)
        n = np.cross(rest[1] - rest[0], rest[2] - rest[0])
        if np.linalg.norm(n) > 0:
            best = max(best, float(abs((p[i] - rest[0]) @ n) / np.linalg.norm(n)))
    return best


def _why_not(mesh: SourceMesh, rect_err: Refused, sphere_err: Refused, disk_err: Refused) -> str:
    """The most useful refusal for a mesh that is neither a rectangle, a disk nor a sphere."""
    _, p = weld(mesh.positions)
    n = len(mesh.triangles)
    if len(p) >= 4:
        q = p - p.mean(axis=0)
        sv = np.linalg.svd(q, compute_uv=False)
        size = float(np.ptp(p, axis=0).max())
        if sv[-1] / max(sv[0], tol.tiny) < 0.1:
            off = _off_plane(p) if len(p) <= 8 else float(np.abs(q @ np.linalg.svd(q)[2][-1]).max())
            if off > tol.import_planar * size:
                return f"is not planar: a vertex lies {off:.3g} off the plane of the others ({n}-triangle mesh)"
            one_piece = not str(disk_err).startswith("is not one flat piece")
            return f"{rect_err}, nor a disk (it {disk_err})" if one_piece else str(rect_err)
    if "sphere" in str(sphere_err) and "off the best-fit" not in str(sphere_err):
        return str(sphere_err)
    return (
        f"a {n}-triangle mesh is neither a rectangle nor a sphere (scene-ir models rectangles, spheres and flat disks)"
    )


def _mesh_objects(mesh: SourceMesh, names: _Names, opts: ImportOptions, rep: ImportReport, lights: list):
    """The IR objects of one mesh; refusals go to the report."""
    try:
        surf = classify(mesh.material, opts.approximate)
        if mesh.tagged == "sphere_light" and surf.kind != "emitter":  # a scene-ir light of radiance 0
            surf = Surface("emitter", radiance=(0.0, 0.0, 0.0), desc="emitter, radiance 0")
        for n in surf.notes + list(mesh.notes):
            rep.approx(mesh.label, n)
        if surf.kind == "emitter":
            return [_bulb(mesh, surf, names, rep, lights, opts.light_scale)]
        return _surface_objects(mesh, surf, names, opts, rep)
    except (Refused, SceneError) as exc:
        rep.refuse(mesh.label, str(exc))
        return []


def _uniform_material(mesh: SourceMesh, surf: Surface, shape: str) -> Diffuse | Plastic:
    """The one material of a sphere or disk (a disk keeps the file's double-sidedness)."""
    value = _uniform_value(mesh, surf, shape)
    if surf.kind == "plastic":
        return Plastic(diffuse_reflectance=value, int_ior=surf.int_ior, ext_ior=surf.ext_ior)
    return Diffuse(reflectance=value, two_sided=shape == "disk" and bool(mesh.material.double_sided))


def _surface_objects(mesh: SourceMesh, surf: Surface, names: _Names, opts: ImportOptions, rep: ImportReport):
    """A mesh's rectangles, else its disk, else its sphere; :class:`Refused` with the most useful reason."""
    exact = _exact_disk(mesh) if mesh.tagged == "disk" else None
    if exact is not None:
        return [_disk(mesh, surf, names, rep, *exact)]
    try:
        return _rectangles(mesh, surf, names, opts, rep)
    except Refused as rect_err:
        try:
            fit = fit_disk(mesh.positions, mesh.triangles)
        except Refused as disk_err:
            try:
                fit, center, radius, exact = _fit(mesh)
            except Refused as sphere_err:
                raise Refused(_why_not(mesh, rect_err, sphere_err, disk_err)) from None
        else:
            rep.approx(mesh.label, _disk_note(fit))
            return [_disk(mesh, surf, names, rep, fit.center, fit.normal, fit.radius)]
    material = _uniform_material(mesh, surf, "sphere")
    name = names(mesh.name)
    _note_sphere(mesh, fit, exact, rep)
    rep.add(mesh.label, f"sphere '{name}' (radius {radius:.6g}, {surf.desc})")
    return [Sphere(name=name, role=mesh.role, center=_v(center), radius=float(radius), material=material)]


def _disk_note(fit: DiskFit) -> str:
    return (
        f"tessellated disk ({fit.rim} rim vertices) read as the exact disk through its rim (radius "
        f"{fit.radius:.6g}, rim vertices within {fit.rim_error:.2g} of it): its area is {fit.area_error:.3%} "
        f"smaller, its rim's chords lie up to {fit.edge_gap:.3%} of the radius inside the circle"
    )


def _exact_disk(mesh: SourceMesh) -> tuple[tuple, tuple, float] | None:
    """The exact disk (centre, normal, radius) a scene-ir writer kept beside the mesh, when it is well formed and
    the mesh is that disk's tessellation (else None: the mesh is read as any other)."""
    d = mesh.exact
    try:
        center, normal = (tuple(float(x) for x in d[k]) for k in ("center", "normal"))
        radius = float(d["radius"])
        fit = fit_disk(mesh.positions, mesh.triangles)
    except (KeyError, TypeError, ValueError, Refused):
        return None
    if len(center) != 3 or len(normal) != 3 or not np.isfinite(center + normal + (radius,)).all() or radius <= 0:
        return None
    n = np.asarray(normal) / max(float(np.linalg.norm(normal)), tol.tiny)
    if (
        np.linalg.norm(fit.center - center) > tol.import_sphere_vertex * radius
        or abs(fit.radius - radius) > tol.import_sphere_vertex * radius
        or float(fit.normal @ n) < 1.0 - tol.import_coplanar
    ):
        return None
    return center, normal, radius


def _disk(mesh: SourceMesh, surf: Surface, names: _Names, rep: ImportReport, center, normal, radius) -> Disk:
    name = names(mesh.name)
    material = _uniform_material(mesh, surf, "disk")
    rep.add(mesh.label, f"disk '{name}' (radius {radius:.6g}, {surf.desc})")
    return Disk(
        name=name, role=mesh.role, center=_v(center), normal=_v(normal), radius=float(radius), material=material
    )


def _bulb(mesh: SourceMesh, surf: Surface, names: _Names, rep: ImportReport, lights: list, scale: float) -> SphereLight:
    """An emissive sphere: a sphere light; a point or sphere light of the file at its centre merges into it."""
    try:
        fit, center, radius, exact = _fit(mesh)
    except Refused as exc:
        raise Refused(
            f"is emissive but not a sphere ({exc}); scene-ir's lights are spheres, points and directions"
        ) from None
    name = names(mesh.name)
    L = matching(np.asarray(surf.radiance) * scale, mesh.material.exact_value)
    for k, lt in enumerate(lights):
        if lt is None or lt.kind not in ("point", "sphere"):
            continue
        if np.linalg.norm(np.subtract(lt.position, center)) > tol.import_light_match * radius:
            continue
        lights[k] = None  # consumed: either merged or refused here
        _merge(lt, name, radius, L, rep, scale)
    _note_sphere(mesh, fit, exact, rep)
    rep.add(mesh.label, f"sphere light '{name}' (radius {radius:.6g}, radiance {_show(L)})")
    return SphereLight(name=name, role=mesh.role or "light", center=_v(center), radius=float(radius), radiance=L)


def _merge(lt: SourceLight, name: str, radius: float, L, rep: ImportReport, scale: float) -> None:
    from ..colour_io import written_rgb

    value = _file_rgb(lt) * scale
    ours = written_rgb(L) * (math.pi * radius**2 if lt.kind == "point" else 1.0)
    v, e = _show(from_rgb(value)), _show(from_rgb(ours))
    if lt.kind == "point":
        what = f"intensity {v}, not pi*r^2*L = {e}"
    else:
        what = f"radiance {v} (radius {lt.radius:.6g}), not the sphere's {e}"
        if abs(lt.radius - radius) > tol.import_light_match * radius:
            ours = -np.ones(3)
    if np.abs(value - ours).max() <= tol.import_light_match * max(float(ours.max()), tol.tiny):
        rep.add(lt.label, f"{lt.kind} light merged into sphere light '{name}' (the same light)", "merged")
    else:
        rep.refuse(
            lt.label,
            f"{lt.kind} light at the centre of emissive sphere '{name}' has {what}: the two would "
            "count the light twice (remove one, or make them agree)",
        )


def _light(lt: SourceLight, names: _Names, rep: ImportReport, scale: float):
    """An IR light for a file light that no emissive sphere took over."""
    value = _light_value(lt, scale, rep)
    if value is None:
        return None
    try:
        name = names(lt.name)
        role = lt.role or "light"
        if lt.kind == "point":
            obj = PointLight(name=name, role=role, position=_v(lt.position), intensity=value)
            desc = f"point light '{name}' (intensity {_show(value)})"
        elif lt.kind == "directional":
            obj = DirectionalLight(name=name, role=role, direction=_v(lt.direction), irradiance=value)
            desc = f"directional light '{name}' (irradiance {_show(value)})"
        else:
            obj = SphereLight(name=name, role=role, center=_v(lt.position), radius=lt.radius, radiance=value)
            desc = f"sphere light '{name}' (radius {lt.radius:.6g}, radiance {_show(value)})"
    except SceneError as exc:
        rep.refuse(lt.label, str(exc))
        return None
    rep.add(lt.label, desc)
    return obj


def _file_rgb(lt: SourceLight) -> np.ndarray:
    """value × colour of a file light, linear Rec. 709 RGB (a colour-temperature light: its blackbody's RGB)."""
    if lt.colour_value is not None:
        from ..colour_io import written_rgb

        return lt.value * np.asarray(lt.colour, dtype=np.float64) * written_rgb(parse(lt.colour_value))
    return lt.value * np.asarray(lt.colour, dtype=np.float64)


def _light_value(lt: SourceLight, scale: float, rep: ImportReport):
    """A file light's value in the IR's units (value × colour × ``scale``: a number when the colour is grey, else
    RGB, or the writer's exact value), its notes recorded; None and a refusal when it cannot be read."""
    if lt.refusal:
        rep.refuse(lt.label, lt.refusal)
        return None
    for n in lt.notes:
        rep.approx(lt.label, n)
    try:
        rgb = _file_rgb(lt) * scale
        if lt.colour_value is not None and lt.exact is None:
            grey = from_rgb(lt.colour)
            if isinstance(grey, float):  # a blackbody under a grey colour: the spectrum at the light's luminance
                return scaled_colour(parse(lt.colour_value), lt.value * grey * scale)
        return matching(rgb, lt.exact)
    except SceneError as exc:
        rep.refuse(lt.label, exc.what)
        return None


def _environment(src: SourceScene, opts: ImportOptions, rep: ImportReport):
    envs = [lt for lt in src.lights if lt.kind == "environment"]
    if opts.environment is not None:
        if envs:
            rep.add(envs[0].label, f"ignored: --environment {opts.environment:g} replaces it", "ignored")
        rep.add("environment", f"uniform radiance {opts.environment:g} (from --environment)", "info")
        return UniformEnvironment(radiance=opts.environment)
    if not envs:
        if "environment" in src.meta:
            env = src.meta["environment"]
            return None if env is None else UniformEnvironment(radiance=env["radiance"])
        why = "the format cannot hold one" if not src.has_environment_slot else "it has no dome light"
        rep.add("environment", f"the file has none ({why}); none imported: give --environment L", "info")
        return None
    for extra in envs[1:]:
        rep.refuse(extra.label, "a second environment (scene-ir has one uniform environment)")
    lt = envs[0]
    value = _light_value(lt, opts.light_scale, rep)
    if value is None:
        return None
    rep.add(lt.label, f"uniform environment (radiance {_show(value)})")
    return UniformEnvironment(radiance=value)


def recognize(src: SourceScene, opts: ImportOptions | None = None) -> tuple[Scene, ImportReport]:
    """The IR scene that ``src`` describes, and the report; :class:`ImportRefused` if anything is refused."""
    from .camera import camera_of

    opts = opts or ImportOptions()
    rep = ImportReport(src.source)
    for label, why in src.refused:
        rep.refuse(label, why)
    for label, what in src.notes:
        rep.approx(label, what)
    for label, what in src.info:
        rep.add(label, what, "info")
    for label, what in src.ignored:
        rep.add(label, what, "ignored")
    names = _Names()
    lights: list = list(src.lights)
    roles = dict(opts.roles)
    shapes, bulbs = [], []
    for mesh in src.meshes:
        for obj in _mesh_objects(mesh, names, opts, rep, lights):
            (bulbs if obj.type == "sphere_light" else shapes).append(obj)
    others = [_light(lt, names, rep, opts.light_scale) for lt in lights if lt is not None and lt.kind != "environment"]
    env = _environment(src, opts, rep)
    shapes = [_with_role(o, roles, rep) for o in shapes]
    lit = [_with_role(o, roles, rep) for o in bulbs + [o for o in others if o is not None]]
    camera = camera_of(src, opts, [o for o in shapes + lit if o.has_surface], rep)
    if opts.light_scale != 1.0:
        rep.add("lights", f"every light of the file scaled by {opts.light_scale:.6g} (--light-scale)", "info")
    if opts.strict:
        for a in rep.approximations:
            rep.refuse(a.source, f"--strict: {a.approximation}")
    rep.raise_refusals()
    meta = src.meta
    shapes = tuple(shapes)
    return (
        Scene(
            name=names(meta.get("name", "scene")) if "name" in meta else "scene",
            shapes=shapes,
            lights=tuple(lit),
            environment=env,
            camera=camera,
            render=RenderHints(**meta["render"]) if "render" in meta else RenderHints(),
            reflected_lighting=_reflected(meta, shapes, rep),
        ),
        rep,
    )


def _reflected(meta: dict, shapes: tuple, rep: ImportReport) -> ReflectedLighting | None:
    """The reflected lighting a scene-ir export kept beside the file's content, when its objects are still there."""
    data = meta.get("reflected_lighting")
    if data is None:
        return None
    where = "reflected lighting (file metadata)"
    try:
        alt = ReflectedLighting.model_validate(data)
    except (ValueError, SceneError) as exc:
        rep.add(where, f"ignored: not a valid record ({str(exc).splitlines()[0]})", "ignored")
        return None
    missing = sorted(set(alt.objects) - {s.name for s in shapes})
    if missing:
        rep.add(alt.label, f"ignored: the file has no shape {missing[0]!r} any more", "ignored")
        return None
    rep.add(alt.label, f"{', '.join(alt.objects)} reflect {len(alt.lights)} other lights (from the file's metadata)")
    return alt


def _with_role(obj, roles: dict[str, str], rep: ImportReport):
    role = roles.get(obj.name, obj.role)
    if role is not None and role not in ROLES:
        rep.add(f"object '{obj.name}'", f"ignored: role {role!r} is not one of {', '.join(ROLES)}", "ignored")
        role = None
    if role == obj.role:
        return obj
    data = {k: getattr(obj, k) for k in type(obj).model_fields}
    data["role"] = role
    return type(obj)(**data)
