"""Import a glTF/GLB or USD file into an empty Blender scene and print what
Blender's importer made of it: objects, lights (type, power, radius, soft
falloff, normalize), camera, materials (Principled BSDF inputs and the nodes
feeding them) and the world.

    /work/bpyenv/bin/python docs/blender/inspect_import.py FILE ['{"importer_option": value}']

The scene gets a world first (Background 0.123 as a sentinel), as Blender's
default startup file has one: Blender's USD importer turns a DomeLight into
the world's shader only when the scene already has a world.
Set SAVE_BLEND=path to keep the imported scene.
"""

import json
import math
import os
import sys

import bpy

path = sys.argv[1]
opts = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.world = bpy.data.worlds.new("World")  # as in Blender's default startup file
bpy.context.scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (
    0.123,
    0.123,
    0.123,
    1.0,
)  # sentinel
ext = os.path.splitext(path)[1].lower()
if ext in (".glb", ".gltf"):
    bpy.ops.import_scene.gltf(filepath=path, **opts)
else:
    bpy.ops.wm.usd_import(filepath=path, **opts)
sc = bpy.context.scene


def sock(n, name):
    s = n.inputs.get(name)
    if s is None:
        return None
    if s.is_linked:
        link = s.links[0]
        return f"<- {link.from_node.bl_idname}:{link.from_node.name}.{link.from_socket.name}"
    v = s.default_value
    try:
        v = tuple(round(x, 6) for x in v)
    except TypeError:
        v = round(v, 6)
    return v


print("objects", len(sc.objects), {t: sum(o.type == t for o in sc.objects) for t in set(o.type for o in sc.objects)})
for o in sorted(sc.objects, key=lambda o: o.name):
    mw = o.matrix_world
    if o.type == "LIGHT":
        L = o.data
        print(
            f"LIGHT {o.name}: type={L.type} energy={L.energy:.6g} radius(shadow_soft_size)={L.shadow_soft_size:.6g} soft_falloff={getattr(L, 'use_soft_falloff', None)} normalize={L.normalize} exposure={L.exposure} color={tuple(round(c, 6) for c in L.color)} use_temperature={L.use_temperature} world_loc={tuple(round(x, 6) for x in mw.translation)} parent={o.parent.name if o.parent else None}"
        )
    elif o.type == "CAMERA":
        C = o.data
        print(
            f"CAMERA {o.name}: lens={C.lens:.6g} sensor={C.sensor_width:.6g}x{C.sensor_height:.6g} fit={C.sensor_fit} angle_x={math.degrees(C.angle_x):.6g} angle_y={math.degrees(C.angle_y):.6g} clip={C.clip_start},{C.clip_end} loc={tuple(round(x, 6) for x in mw.translation)} res={sc.render.resolution_x}x{sc.render.resolution_y}"
        )
    elif o.type == "MESH":
        me = o.data
        mats = [m.name if m else None for m in me.materials]
        attrs = [(a.name, a.domain, a.data_type) for a in me.attributes if not a.name.startswith(".")]
        print(
            f"MESH {o.name}: verts={len(me.vertices)} faces={len(me.polygons)} mats={mats[:3]}{'...' if len(mats) > 3 else ''} loc={tuple(round(x, 4) for x in mw.translation)} scale={tuple(round(x, 4) for x in mw.to_scale())} dims={tuple(round(x, 4) for x in o.dimensions)} uv={[u.name for u in me.uv_layers]} attrs={attrs} parent={o.parent.name if o.parent else None}"
        )
    else:
        print(
            f"{o.type} {o.name}: loc={tuple(round(x, 4) for x in mw.translation)} children={[c.name for c in o.children][:4]}"
        )
print("--- materials")
for m in bpy.data.materials:
    if not m.node_tree:
        print("MAT", m.name, "no nodes")
        continue
    nodes = m.node_tree.nodes
    bs = [n for n in nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"]
    out = [n for n in nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    desc = {n.name: n.bl_idname for n in nodes}
    line = f"MAT {m.name}: users={m.users} backface_culling={m.use_backface_culling} nodes={sorted(set(desc.values()))}"
    if bs:
        b = bs[0]
        line += " | " + ", ".join(
            f"{k}={sock(b, k)}"
            for k in [
                "Base Color",
                "Metallic",
                "Roughness",
                "IOR",
                "Specular IOR Level",
                "Emission Color",
                "Emission Strength",
                "Alpha",
            ]
        )
    for n in nodes:
        if n.bl_idname == "ShaderNodeAttribute":
            line += f" | Attribute({n.attribute_type}:{n.attribute_name})"
        if n.bl_idname == "ShaderNodeVertexColor":
            line += f" | VertexColor({n.layer_name})"
        if n.bl_idname == "ShaderNodeTexImage":
            line += f" | Image({n.image.name if n.image else None}, {n.interpolation}, {n.image.colorspace_settings.name if n.image else ''})"
        if n.bl_idname == "ShaderNodeEmission":
            line += f" | Emission(color={sock(n, 'Color')}, strength={sock(n, 'Strength')})"
    if out and out[0].inputs["Surface"].is_linked:
        line += f" | Surface<-{out[0].inputs['Surface'].links[0].from_node.bl_idname}"
    print(line)
print("--- world")
print("bpy.data.worlds", [(x.name, x.users) for x in bpy.data.worlds])
w = sc.world or (bpy.data.worlds[0] if bpy.data.worlds else None)
if w is None:
    print("no world")
else:
    for n in w.node_tree.nodes:
        extra = ""
        if n.bl_idname == "ShaderNodeBackground":
            extra = f" color={sock(n, 'Color')} strength={sock(n, 'Strength')}"
        if n.bl_idname == "ShaderNodeTexEnvironment":
            extra = f" image={n.image.name if n.image else None} size={tuple(n.image.size) if n.image else None} px={tuple(round(x, 6) for x in n.image.pixels[:4]) if n.image else None}"
        print("WORLD node", n.bl_idname, n.name, extra)
print("scene custom props", {k: (str(v)[:200]) for k, v in sc.items()})
print("unit scale", sc.unit_settings.scale_length)
if os.environ.get("SAVE_BLEND"):
    bpy.ops.wm.save_as_mainfile(filepath=os.environ["SAVE_BLEND"])
