"""The core recognition (scene_ir.recognize) on hand-made meshes: rectangles, spheres, check grids, materials,
lights and refusals, with no file format involved."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scene_ir.images import srgb_encode
from scene_ir.mesh import unit_sphere
from scene_ir.recognize import (
    ImportOptions,
    ImportRefused,
    SourceCamera,
    SourceLight,
    SourceMaterial,
    SourceMesh,
    SourceScene,
    Texture,
    recognize,
)

MATTE = SourceMaterial("matte", specular=0.0)


def _cam(z: float = 10.0) -> SourceCamera:
    m = np.eye(4)
    m[2, 3] = z
    return SourceCamera("camera", m, yfov_deg=45.0, aspect=1.0)


def _scene(*meshes, lights=(), opts=None):
    src = SourceScene("test", tuple(meshes), tuple(lights), (_cam(),))
    return recognize(src, opts)


def _quad(corners, order=(0, 1, 2, 0, 2, 3), material=MATTE, uvs=None, name="q"):
    pos = np.asarray(corners, dtype=np.float64)
    return SourceMesh(f"node '{name}'", name, pos, np.asarray(order).reshape(-1, 3), material, uvs)


SQUARE = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]


@pytest.mark.parametrize(
    "order",
    [(0, 1, 2, 0, 2, 3), (1, 2, 3, 1, 3, 0), (3, 0, 1, 3, 1, 2), (0, 1, 3, 1, 2, 3)],
)
def test_a_quad_is_a_rectangle_in_any_index_layout(order):
    scene, _ = _scene(_quad(SQUARE, order))
    (r,) = scene.shapes
    assert r.type == "rectangle" and r.center == (0.0, 0.0, 0.0)
    assert r.normal == pytest.approx((0, 0, 1))
    corners = {tuple(np.round(r.point(s, t), 12)) for s in (-1, 1) for t in (-1, 1)}
    assert corners == {tuple(map(float, c)) for c in SQUARE}


def test_winding_gives_the_front_face_and_four_vertices_or_two_split_triangles_agree():
    back, _ = _scene(_quad(SQUARE, (0, 2, 1, 0, 3, 2)))
    assert back.shapes[0].normal == pytest.approx((0, 0, -1))
    split = np.array([SQUARE[0], SQUARE[1], SQUARE[2], SQUARE[0], SQUARE[2], SQUARE[3]], dtype=float)
    six, _ = _scene(SourceMesh("node 'q'", "q", split, np.arange(6).reshape(2, 3), MATTE))
    four, _ = _scene(_quad(SQUARE))
    assert six.shapes[0] == four.shapes[0]


def test_rotated_scaled_rectangle_is_exact_to_float_rounding():
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    local = np.array(SQUARE, dtype=float) * (2.5, 0.4, 1)
    world = local @ q.T + (10.0, -3.0, 7.0)
    scene, _ = _scene(_quad(world))
    (r,) = scene.shapes
    assert r.area == pytest.approx(4 * 2.5 * 0.4, rel=1e-12)
    assert np.allclose(r.center, (10.0, -3.0, 7.0), atol=1e-12)


def test_sheared_and_non_rectangular_and_holed_are_refused():
    with pytest.raises(ImportRefused, match="corners at"):
        _scene(_quad([(-1, -1, 0), (1, -1, 0), (1.5, 1, 0), (-0.5, 1, 0)]))
    with pytest.raises(ImportRefused, match="5 corners|not a rectangle"):
        pts = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (0, 1.5, 0), (-1, 1, 0)]
        _scene(_quad(pts, (0, 1, 2, 0, 2, 3, 0, 3, 4)))
    with pytest.raises(ImportRefused, match="not planar"):
        _scene(_quad([(-1, -1, 0), (1, -1, 0), (1, 1, 0.05), (-1, 1, 0)]))


def test_a_box_is_six_rectangles_named_by_part():
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    tri = np.array([[f[0], f[1], f[2]] for f in faces] + [[f[0], f[2], f[3]] for f in faces])
    scene, rep = _scene(SourceMesh("node 'box'", "box", corners, tri, MATTE))
    assert sorted(s.name for s in scene.shapes) == [f"box.{k}" for k in range(6)]
    assert all(s.area == pytest.approx(4.0) for s in scene.shapes)
    normals = sorted(tuple(np.round(s.normal, 9)) for s in scene.shapes)
    assert len(set(normals)) == 6 and sum(len([x for x in n if x != 0]) for n in normals) == 6
    assert len([ln for ln in rep.lines if ln.source == "node 'box'"]) == 6


@pytest.mark.parametrize("segments", [(16, 8), (32, 16), (64, 32)])
def test_uv_spheres_of_any_segment_count_fit_exactly(segments):
    pos, tri = unit_sphere(*segments)
    world = pos.astype(np.float64) * 0.25 + (1.0, 2.0, -3.0)
    scene, rep = _scene(SourceMesh("node 's'", "s", world, tri, MATTE))
    (s,) = scene.shapes
    assert s.type == "sphere" and s.radius == pytest.approx(0.25, rel=1e-6)
    assert np.allclose(s.center, (1, 2, -3), atol=1e-6)
    (note,) = [a.approximation for a in rep.approximations if a.source == "node 's'"]
    assert "silhouette" in note and "volume" in note


def test_a_sphere_coarser_than_the_stated_facet_tolerance_is_refused():
    pos, tri = unit_sphere(8, 6)  # facets 9.5% of the radius inside
    with pytest.raises(ImportRefused, match="too coarse a sphere: its facets lie up to 9.5%"):
        _scene(SourceMesh("node 's'", "s", pos.astype(np.float64), tri, MATTE))


def _icosphere(subdiv: int):
    t = (1 + 5**0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]  # fmt: skip
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]  # fmt: skip
    pts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(subdiv):
        cache, nf = {}, []
        for a, b, c in f:
            mids = []
            for i, j in ((a, b), (b, c), (c, a)):
                key = (min(i, j), max(i, j))
                if key not in cache:
                    m = pts[i] + pts[j]
                    pts.append(m / np.linalg.norm(m))
                    cache[key] = len(pts) - 1
                mids.append(cache[key])
            ab, bc, ca = mids
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(pts), np.array(f)


def test_icospheres_are_spheres_and_a_cube_hemisphere_or_inside_out_sphere_is_not():
    pos, tri = _icosphere(2)
    scene, _ = _scene(SourceMesh("node 'ico'", "ico", pos * 2.0, tri, MATTE))
    assert scene.shapes[0].type == "sphere" and scene.shapes[0].radius == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ImportRefused, match="faces inward"):
        _scene(SourceMesh("node 'inv'", "inv", pos, tri[:, ::-1], MATTE))
    keep = tri[pos[tri].mean(axis=1)[:, 2] > 0]
    with pytest.raises(ImportRefused, match="neither a rectangle nor a sphere|does not close"):
        _scene(SourceMesh("node 'half'", "half", pos, keep, MATTE))
    coarse, ctri = _icosphere(0)
    with pytest.raises(ImportRefused, match="too coarse"):
        _scene(SourceMesh("node 'ico0'", "ico0", coarse, ctri, MATTE))


def _texture(codes, k=1, nearest=True, encoding="srgb"):
    img = np.repeat(np.repeat(np.asarray(codes, dtype=np.uint8), k, axis=0), k, axis=1)
    return Texture("checks", np.repeat(img[..., None], 3, axis=2), 255, encoding, nearest, ("clamp", "clamp"))


def _textured_quad(tex, uvs):
    mat = SourceMaterial("m", specular=0.0, base_texture=tex, base_color=(0.5, 0.5, 0.5))
    return _quad(SQUARE, material=mat, uvs=np.asarray(uvs, dtype=float))


UV_UPRIGHT = [(0, 1), (1, 1), (1, 0), (0, 0)]  # image top row at the +v edge (glTF/three.js PlaneGeometry)


@pytest.mark.parametrize("k", [1, 4, 100])
def test_a_check_texture_becomes_the_grid_cell_by_cell(k):
    codes = np.arange(60, 60 + 12).reshape(3, 4) * 2
    scene, rep = _scene(_textured_quad(_texture(codes, k), UV_UPRIGHT))
    grid = scene.shapes[0].material.grid
    expect = 0.5 * ((codes[::-1] / 255 + 0.055) / 1.055) ** 2.4  # image row 0 is the +v edge: grid row 2
    np.testing.assert_allclose(grid, expect, rtol=1e-12)
    assert f"{k}x{k} texels per cell" in rep.lines[0].result


def test_texture_rotated_by_90_degrees_and_mirrored_still_lands_on_the_right_cells():
    codes = np.arange(100, 112).reshape(3, 4)
    rot = [(1, 1), (1, 0), (0, 0), (0, 1)]  # image x runs along +v
    scene, _ = _scene(_textured_quad(_texture(codes), rot))
    r = scene.shapes[0]
    from scene_ir.images import srgb_decode

    lin = 0.5 * srgb_decode(codes / 255)
    for i in range(3):
        for j in range(4):
            # texel (row i, col j) has its centre at image (x, y) = ((j+.5)/4, (i+.5)/3) → local point
            x, y = (j + 0.5) / 4, (i + 0.5) / 3  # texel (row i, col j) centre in image coordinates
            p = np.array([1 - 2 * y, 1 - 2 * x, 0.0])  # where the uvs above put it on the quad
            s = (p - r.center) @ np.array(r.u) / (np.array(r.u) @ r.u)
            t = (p - r.center) @ np.array(r.v) / (np.array(r.v) @ r.v)
            rows, cols = r.material.grid.shape
            ci = min(int((t + 1) / 2 * rows), rows - 1)
            cj = min(int((s + 1) / 2 * cols), cols - 1)
            assert r.material.grid[ci, cj] == pytest.approx(lin[i, j], rel=1e-12)


def test_textures_that_are_not_a_grid_are_refused_naming_the_cell():
    codes = np.repeat(np.repeat(np.arange(100, 112, dtype=np.uint8).reshape(3, 4), 4, 0), 4, 1)
    codes[5, 9] += 1
    tex = Texture("bad.png", np.repeat(codes[..., None], 3, 2), 255, "srgb", True, ("clamp", "clamp"))
    with pytest.raises(ImportRefused, match=r"node 'q'.*bad.png.*cell \(row 1, column 2\).*4x4-texel"):
        _scene(_textured_quad(tex, [(0, 0), (1, 0), (1, 1), (0, 1)]))
    tilted = [(0.1, 0), (1, 0.1), (0.9, 1), (0, 0.9)]
    with pytest.raises(ImportRefused, match="affine|rotated"):
        _scene(_textured_quad(_texture(np.full((3, 4), 90)), tilted))
    half_texel = [(0, 0), (0.9, 0), (0.9, 1), (0, 1)]
    with pytest.raises(ImportRefused, match="texel boundaries"):
        _scene(_textured_quad(_texture(np.arange(12).reshape(3, 4) + 50), half_texel))


def test_bilinear_filtering_is_refused_for_one_texel_cells_and_recorded_for_blocks():
    with pytest.raises(ImportRefused, match="bilinearly"):
        _scene(_textured_quad(_texture(np.arange(12).reshape(3, 4) + 50, nearest=False), UV_UPRIGHT))
    _, rep = _scene(_textured_quad(_texture(np.arange(12).reshape(3, 4) + 50, k=8, nearest=False), UV_UPRIGHT))
    assert any("blends" in a.approximation for a in rep.approximations)


@pytest.mark.parametrize(
    "material, kind, exact",
    [
        (SourceMaterial("a", specular=0.0, roughness=0.3), "diffuse", True),
        (SourceMaterial("b", ior=1.0, roughness=0.7), "diffuse", True),
        (SourceMaterial("c", specular_color=(0, 0, 0), roughness=0.5), "diffuse", True),
        (SourceMaterial("d", base_color=(0, 0, 0), roughness=0.0, ior=1.5), "plastic", True),
        (SourceMaterial("e", base_color=(0.2, 0.2, 0.2), roughness=1.0), "diffuse", False),
        (SourceMaterial("f", base_color=(0, 0, 0), roughness=0.0, specular_color=(0.04, 0.04, 0.04)), "plastic", True),
    ],
)
def test_materials_map_exactly_where_the_models_agree(material, kind, exact):
    pos, tri = unit_sphere(16, 8)
    scene, rep = _scene(SourceMesh("node 's'", "s", pos.astype(float), tri, material))
    m = scene.shapes[0].material
    assert m.type == kind
    notes = [a for a in rep.approximations if "material" in a.approximation]
    assert (not notes) == exact, notes
    if material.name == "f":
        assert m.int_ior == pytest.approx(1.5) and m.ext_ior == 1.0
    if material.name == "e":
        assert "4.00%" in notes[0].approximation  # F0 of ior 1.5, stated


@pytest.mark.parametrize(
    "material, match",
    [
        (SourceMaterial("metal", metallic=1.0), "metal \\(metallic 1\\)"),
        (SourceMaterial("satin", roughness=0.5), "roughness 0.5"),
        (SourceMaterial("glass", unsupported=("KHR_materials_transmission",)), "KHR_materials_transmission"),
        # a tinted base colour now imports as RGB (tests/test_formats_colour.py); a tinted specular layer does not
        (SourceMaterial("tinted", specular_color=(0.5, 0.2, 0.2)), "specularColor is not grey"),
        (SourceMaterial("flat", unlit=True), "unlit"),
    ],
)
def test_materials_the_ir_cannot_hold_are_refused_naming_the_value(material, match):
    pos, tri = unit_sphere(16, 8)
    with pytest.raises(ImportRefused, match=match):
        _scene(SourceMesh("node 's'", "s", pos.astype(float), tri, material))


def test_approximate_maps_a_metal_and_records_it_and_strict_refuses_any_approximation():
    pos, tri = unit_sphere(16, 8)
    mesh = SourceMesh("node 's'", "s", pos.astype(float), tri, SourceMaterial("metal", metallic=1.0, roughness=0.0))
    scene, rep = _scene(mesh, opts=ImportOptions(approximate=True))
    assert scene.shapes[0].material.type == "plastic"
    assert any("metallic 1 read as a dielectric" in a.approximation for a in rep.approximations)
    with pytest.raises(ImportRefused, match="--strict"):
        _scene(SourceMesh("node 's'", "s", pos.astype(float), tri, MATTE), opts=ImportOptions(strict=True))


def _bulb(radiance=3.0, radius=0.625):
    pos, tri = unit_sphere(32, 16)
    mat = SourceMaterial("bulb", base_color=(0, 0, 0), emission=(radiance,) * 3)
    return SourceMesh("node 'lamp'", "lamp", pos.astype(float) * radius + (0, 2, 0), tri, mat)


def test_a_point_light_inside_an_emissive_sphere_of_matching_intensity_is_that_sphere_light():
    good = SourceLight("node 'lamp' light", "lamp_pt", "point", math.pi * 0.625**2 * 3.0, position=(0, 2, 0))
    scene, rep = _scene(_bulb(), lights=[good])
    (lt,) = scene.lights
    assert lt.type == "sphere_light" and lt.radiance == 3.0 and lt.radius == pytest.approx(0.625, rel=1e-6)
    assert any(ln.status == "merged" for ln in rep.lines)
    bad = SourceLight("node 'lamp' light", "lamp_pt", "point", 10.0, position=(0, 2, 0))
    with pytest.raises(ImportRefused, match="count the light twice"):
        _scene(_bulb(), lights=[bad])


def test_point_and_directional_lights_and_refused_kinds():
    lights = [
        SourceLight("p", "p", "point", 2.0, position=(1, 2, 3)),
        SourceLight("d", "d", "directional", 0.5, direction=(0, -2, 0)),
    ]
    scene, _ = _scene(_quad(SQUARE), lights=lights)
    p, d = scene.lights
    assert (p.type, p.position, p.intensity) == ("point_light", (1.0, 2.0, 3.0), 2.0)
    assert (d.type, d.irradiance) == ("directional_light", 0.5) and d.unit_direction == (0.0, -1.0, 0.0)
    spot = SourceLight("node 'spot'", "spot", "point", 1.0, refusal="a spot light")
    with pytest.raises(ImportRefused, match="node 'spot': a spot light"):
        _scene(_quad(SQUARE), lights=[spot])


def test_no_camera_names_the_options_that_supply_one_and_refusals_are_counted():
    src = SourceScene("f.glb", (_quad(SQUARE, name="a"),), (), ())
    with pytest.raises(ImportRefused, match="--camera-from scene.json, or --look-from"):
        recognize(src)
    bad = (_quad(SQUARE, name="a"), _quad([(0, 0, 0), (1, 0, 0), (0, 1, 0)], (0, 1, 2), name="tri"))
    with pytest.raises(ImportRefused) as exc:
        recognize(SourceScene("f.glb", bad, (), ()))
    assert "node 'tri'" in str(exc.value) and "[and 1 more: camera]" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_srgb_codes_round_trip_exactly():
    lin = np.linspace(0, 1, 256)
    codes = np.round(srgb_encode(lin) * 255)
    scene, _ = _scene(_textured_quad(_texture(codes.reshape(16, 16)), UV_UPRIGHT))
    assert scene.shapes[0].material.grid.shape == (16, 16)


# --------------------------------------------------------------------------- disks


def _disk_mesh(segments=64, rings=1, radius=0.5, center=(1.0, 2.0, 3.0), name="d", drop=None, scale_inner=None):
    """A flat fan/ring mesh in the plane z = 3 (front +z), as another tool would tessellate a disk."""
    from scene_ir.mesh import unit_disk

    pos, tri = unit_disk(segments, rings)
    if scale_inner is not None:  # move the innermost ring: an annulus-like shape keeps its rim
        pos = pos.copy()
        pos[1 : segments + 2, :2] *= scale_inner
    if drop is not None:
        tri = np.delete(tri, drop, axis=0)
    p = np.asarray(center) + radius * pos
    return SourceMesh(f"node '{name}'", name, p, tri, MATTE)


@pytest.mark.parametrize(("segments", "rings"), [(16, 1), (64, 1), (48, 4)])
def test_a_flat_fan_or_ring_mesh_is_the_disk_through_its_rim(segments, rings):
    scene, rep = _scene(_disk_mesh(segments, rings))
    (d,) = scene.shapes
    assert d.type == "disk" and d.radius == 0.5 and d.center == (1.0, 2.0, 3.0)
    assert d.unit_normal == pytest.approx((0.0, 0.0, 1.0), abs=1e-15)
    short = 1 - math.sin(2 * math.pi / segments) * segments / (2 * math.pi)
    (note,) = [a.approximation for a in rep.approximations if "tessellated disk" in a.approximation]
    assert f"{short:.3%} smaller" in note and f"({segments} rim vertices)" in note


def test_a_coarse_polygon_a_holed_fan_and_a_pie_with_a_slice_missing_are_not_disks():
    with pytest.raises(ImportRefused, match="too coarse a disk"):
        _scene(_disk_mesh(8))
    with pytest.raises(ImportRefused, match="not one loop|off one circle"):
        _scene(_disk_mesh(32, 2, drop=[3]))  # a hole at the centre: a second boundary
    with pytest.raises(ImportRefused, match="off one circle"):
        _scene(_disk_mesh(32, drop=[5]))  # a slice missing: the centre is on the boundary
    # the rectangle's refusal is kept for what is not round either
    with pytest.raises(ImportRefused, match="corners, not a rectangle, nor a disk"):
        _scene(_quad([(-1, -1, 0), (1, -1, 0), (1.5, 0, 0), (1, 1, 0), (-1, 1, 0)], order=(0, 1, 2, 0, 2, 3, 0, 3, 4)))


def test_a_disks_exact_record_is_used_only_when_the_mesh_is_that_disk():
    base = _disk_mesh(64)
    good = {"center": [1.0, 2.0, 3.0], "normal": [0.0, 0.0, 2.0], "radius": 0.5}
    from dataclasses import replace as dc_replace

    scene, rep = _scene(dc_replace(base, tagged="disk", exact=good))
    (d,) = scene.shapes
    assert (d.center, d.normal, d.radius) == ((1.0, 2.0, 3.0), (0.0, 0.0, 2.0), 0.5)
    assert not [a for a in rep.approximations if "disk" in a.approximation]
    for bad in ({**good, "radius": 0.6}, {**good, "normal": [0, 1, 0]}, {**good, "center": "x"}, {"radius": 1}, 7):
        scene, rep = _scene(dc_replace(base, tagged="disk", exact=bad))
        (d,) = scene.shapes
        assert d.normal == (0.0, 0.0, 1.0) and d.radius == 0.5  # the mesh's own disk
        assert [a for a in rep.approximations if "tessellated disk" in a.approximation]
