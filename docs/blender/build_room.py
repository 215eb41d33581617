"""Build a scene-ir room in Blender the way a Blender user would, and export it
with Blender's own glTF and USD exporters.

Optional check, not part of CI. Needs the `bpy` wheel (Blender 5.0.x as a
Python module, Python 3.11) in its own environment:

    python3.11 -m venv /work/bpyenv
    /work/bpyenv/bin/pip install 'bpy==5.0.*'
    .venv/bin/scene-ir snyder2005 -o /tmp/room.json
    /work/bpyenv/bin/python docs/blender/build_room.py /tmp/room.json \
        --glb tests/data/blender/room.glb --usd tests/data/blender/room.usdc

Only the scene JSON is read (plain json, no scene_ir import), so the script
runs without the project's environment.

What is built (Blender is Z-up; the IR is Y-up, so every IR point (x, y, z)
is placed at Blender (x, -z, y); Blender's glTF exporter maps Blender
(x, y, z) back to glTF (x, z, -y), i.e. to the IR's own coordinates):

- each rectangle: a Plane (`primitive_plane_add(size=2)`, local corners
  (+-1, +-1, 0), normal +Z, UV (0,0) at local (-1,-1) and (1,1) at (1,1)),
  whose object matrix has columns u, v, normalize(u x v), center, so its
  corners are center +- u +- v and its face normal is normalize(u x v);
- diffuse material: Principled BSDF, metallic 0, roughness 1, Specular IOR
  Level 0 (Blender's glTF exporter writes KHR_materials_specular
  specularFactor = 2 x Specular IOR Level, so 0), IOR left at 1.5;
  Backface Culling on for one-sided surfaces (glTF doubleSided false);
  uniform reflectance as Base Color; a check grid as an Image Texture node
  (one pixel per check, Closest interpolation, Extend, sRGB), pixel (row i,
  column j) counted from the image's bottom-left = IR checks[i][j], holding
  the 8-bit sRGB code of the IR's linear reflectance (Blender's image rows
  start at the bottom, which is UV v = 0, the plane's -v edge);
- spheres: UV spheres (32 segments, 16 rings, IR radius), smooth shaded,
  Principled base colour black, metallic 0, roughness 0,
  IOR = int_ior / ext_ior (the USD export keeps it; the glTF export drops
  it, because Blender writes KHR_materials_ior only next to
  KHR_materials_specular/transmission/volume);
- sphere lights: Point lights, radius 0, soft falloff off, power
  P = 4 pi * (pi r^2 L) watts. Blender (Cycles/EEVEE) gives a point light of
  power P the radiant intensity P / (4 pi) (W/sr in Blender's units; its
  glTF exporter writes P / (4 pi) x 683 cd in its default SPEC mode and
  P / (4 pi) in COMPAT, its USD exporter intensity P / pi with normalize on),
  so this matches the IR's sphere light seen whole from outside
  (I = pi r^2 L);
- camera: the IR pose; sensor fit HORIZONTAL for fov_axis x (VERTICAL for
  y) and the IR field of view on that axis; render resolution = IR size;
- world: Background colour = the uniform environment radiance, strength 1.

Object, mesh, light, camera and material names are the IR names; each object
carries a custom property `role` (exported as glTF extras with
export_extras=True and as USD userProperties:role).
"""

import argparse
import json
import math
import os
import sys

import bpy
import mathutils

# IR (x, y, z) -> Blender (x, -z, y): a proper rotation (+90 deg about x).
IR_TO_BLENDER = mathutils.Matrix(((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0)))


def b(vec):
    """An IR vector in Blender's coordinates."""
    return IR_TO_BLENDER @ mathutils.Vector(vec)


def srgb_code(linear):
    """The 8-bit sRGB code of a linear value (IEC 61966-2-1 curve)."""
    x = min(max(float(linear), 0.0), 1.0)
    s = 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1.0 / 2.4) - 0.055
    return int(round(255.0 * s))


def reset_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 1.0
    return scene


def principled_material(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True  # deprecated in 5.0 (always on), harmless
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    return mat, bsdf


def check_image(name, checks):
    rows, cols = len(checks), len(checks[0])
    img = bpy.data.images.new(name, width=cols, height=rows, alpha=False, float_buffer=False)
    img.colorspace_settings.name = "sRGB"
    px = [0.0] * (rows * cols * 4)
    for i in range(rows):  # Blender pixel row i counts from the bottom (UV v = 0)
        for j in range(cols):
            code = srgb_code(checks[i][j])
            k = (i * cols + j) * 4
            px[k] = px[k + 1] = px[k + 2] = code / 255.0
            px[k + 3] = 1.0
    img.pixels.foreach_set(px)
    img.file_format = "PNG"
    img.pack()  # keep it in the .blend and let both exporters write it as PNG
    return img


def diffuse_material(name, mat_ir):
    mat, bsdf = principled_material(name)
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    mat.use_backface_culling = not mat_ir.get("two_sided", False)
    if "checks" in mat_ir and mat_ir["checks"] is not None:
        tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
        tex.name = tex.label = "checks"
        tex.image = check_image(name + "_checks", mat_ir["checks"])
        tex.interpolation = "Closest"
        tex.extension = "EXTEND"
        tex.location = (-400, 200)
        mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    else:
        r = float(mat_ir["reflectance"])
        bsdf.inputs["Base Color"].default_value = (r, r, r, 1.0)
    return mat


def plastic_material(name, mat_ir):
    mat, bsdf = principled_material(name)
    d = float(mat_ir.get("diffuse_reflectance", 0.0))
    bsdf.inputs["Base Color"].default_value = (d, d, d, 1.0)
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 0.0
    bsdf.inputs["IOR"].default_value = float(mat_ir["int_ior"]) / float(mat_ir["ext_ior"])
    return mat


def add_rectangle(shape, scene):
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = obj.data.name = shape["name"]
    u, v = b(shape["u"]), b(shape["v"])
    n = u.cross(v).normalized()
    c = b(shape["center"])
    m = mathutils.Matrix.Identity(4)
    for r in range(3):
        m[r][0], m[r][1], m[r][2], m[r][3] = u[r], v[r], n[r], c[r]
    obj.matrix_world = m
    mat_ir = shape["material"]
    obj.data.materials.append(diffuse_material(shape["name"], mat_ir))
    return obj


def add_sphere(shape, scene):
    bpy.ops.mesh.primitive_uv_sphere_add(
        segments=32, ring_count=16, radius=float(shape["radius"]), location=b(shape["center"])
    )
    obj = bpy.context.active_object
    obj.name = obj.data.name = shape["name"]
    bpy.ops.object.shade_smooth()
    mat_ir = shape["material"]
    if mat_ir["type"] == "plastic":
        mat = plastic_material(shape["name"], mat_ir)
    else:
        mat = diffuse_material(shape["name"], mat_ir)
    obj.data.materials.append(mat)
    return obj


def add_sphere_light(light, scene):
    r, L = float(light["radius"]), float(light["radiance"])
    intensity = math.pi * r * r * L  # W/sr (IR units), sphere seen whole
    data = bpy.data.lights.new(light["name"], type="POINT")
    data.energy = 4.0 * math.pi * intensity  # Blender point power P: I = P / (4 pi)
    data.shadow_soft_size = 0.0
    data.use_soft_falloff = False
    data.color = (1.0, 1.0, 1.0)
    obj = bpy.data.objects.new(light["name"], data)
    obj.location = b(light["center"])
    scene.collection.objects.link(obj)
    return obj


def add_camera(cam_ir, scene):
    data = bpy.data.cameras.new("camera")
    data.type = "PERSP"
    data.sensor_fit = "HORIZONTAL" if cam_ir.get("fov_axis", "x") == "x" else "VERTICAL"
    fov = math.radians(float(cam_ir["fov_deg"]))
    if data.sensor_fit == "HORIZONTAL":
        data.angle_x = fov
    else:
        data.angle_y = fov
    obj = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(obj)
    origin = b(cam_ir["origin"])
    f = (b(cam_ir["target"]) - origin).normalized()
    up = b(cam_ir["up"])
    x = f.cross(up).normalized()
    y = x.cross(f)
    m = mathutils.Matrix.Identity(4)
    for r in range(3):  # camera looks down its local -Z, +Y up, +X right
        m[r][0], m[r][1], m[r][2], m[r][3] = x[r], y[r], -f[r], origin[r]
    obj.matrix_world = m
    scene.camera = obj
    scene.render.resolution_x = int(cam_ir["width"])
    scene.render.resolution_y = int(cam_ir["height"])
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    return obj


def set_world(env, scene):
    world = bpy.data.worlds.new("environment")
    world.use_nodes = True  # deprecated in 5.0 (always on), harmless
    bg = world.node_tree.nodes["Background"]
    e = float(env["radiance"]) if env else 0.0
    bg.inputs["Color"].default_value = (e, e, e, 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world


def build(scene_path):
    with open(scene_path) as fh:
        ir = json.load(fh)
    scene = reset_scene()
    scene.render.engine = "CYCLES"
    for shape in ir["shapes"]:
        if shape["type"] == "rectangle":
            obj = add_rectangle(shape, scene)
        elif shape["type"] == "sphere":
            obj = add_sphere(shape, scene)
        else:
            raise SystemExit(f"error: unsupported shape type {shape['type']!r}")
        obj["role"] = shape.get("role", "")
    for light in ir["lights"]:
        if light["type"] != "sphere_light":
            raise SystemExit(f"error: unsupported light type {light['type']!r}")
        obj = add_sphere_light(light, scene)
        obj["role"] = light.get("role", "light")
    add_camera(ir["camera"], scene)
    set_world(ir.get("environment"), scene)
    bpy.context.view_layer.update()
    return scene


def export_glb(path, lighting_mode):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        export_cameras=True,
        export_lights=True,
        export_extras=True,
        export_import_convert_lighting_mode=lighting_mode,
    )


def export_usd(path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    # Blender's defaults: Z-up (convert_orientation off), metres, textures
    # written into ./textures next to the file with relative paths.
    bpy.ops.wm.usd_export(filepath=path, export_textures_mode="NEW", overwrite_textures=True, relative_paths=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", help="scene-ir JSON scene")
    ap.add_argument("--glb", help="write Blender's glTF (GLB) export here")
    ap.add_argument(
        "--lighting-mode",
        default="SPEC",
        choices=["SPEC", "COMPAT", "RAW"],
        help="glTF exporter lighting mode (Blender's default SPEC: candela = W/(4 pi) x 683)",
    )
    ap.add_argument("--usd", help="write Blender's USD export here (.usda/.usdc/.usd)")
    ap.add_argument("--blend", help="also save the .blend here")
    args = ap.parse_args(argv)
    build(args.scene)
    if args.blend:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.blend))
    if args.glb:
        export_glb(os.path.abspath(args.glb), args.lighting_mode)
        print(f"wrote {args.glb}")
    if args.usd:
        export_usd(os.path.abspath(args.usd))
        print(f"wrote {args.usd}")


if __name__ == "__main__":
    main(sys.argv[1:])
