"""Edit scene-ir's own USD export of the default room into four encodings of
its sphere lights, to see which one Blender's USD importer turns into what a
path tracer needs. Run with the project's environment (pxr):

    .venv/bin/scene-ir export room.json -o /tmp/room.usda
    .venv/bin/python docs/blender/sphere_light_variants.py /tmp/room.usda OUTDIR

A_spherelight.usda                the export as it is (UsdLux.SphereLight only)
B_emissive_mesh.usda              no SphereLight; a 64x32 sphere mesh of the light's radius with
                                  UsdPreviewSurface diffuseColor 0, emissiveColor = radiance,
                                  metallic 0, roughness 1, ior 1, specularColor 0
C_spherelight_black_mesh.usda     the SphereLight plus a black mesh (same material without
                                  emission) of 0.999 x the light's radius
D_spherelight_emissive_mesh.usda  the SphereLight plus B's emissive mesh
The meshes are copies of /World/sphere1 (unit sphere, translate + scale ops).
"""

import os
import sys

from pxr import Gf, Sdf, Usd, UsdShade

SRC, OUT = sys.argv[1], sys.argv[2]
LIGHTS = {"light_left": (-1.875, 1.875, -6.625), "light_right": (1.875, 1.875, -6.625)}
R, L = 0.625, 3.0


def material(stage, path, emissive):
    mat = UsdShade.Material.Define(stage, path)
    sh = UsdShade.Shader.Define(stage, path + "/surface")
    sh.CreateIdAttr("UsdPreviewSurface")
    sh.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0, 0, 0))
    sh.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
    sh.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(1.0)
    sh.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(1.0)
    sh.CreateInput("specularColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(0, 0, 0))
    sh.CreateInput("useSpecularWorkflow", Sdf.ValueTypeNames.Int).Set(0)
    if emissive:
        sh.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(L, L, L))
    mat.CreateSurfaceOutput().ConnectToSource(sh.ConnectableAPI(), "surface")
    return mat


def add_mesh(stage, name, centre, radius, mat):
    layer = stage.GetRootLayer()
    dst = Sdf.Path("/World/" + name)
    Sdf.CopySpec(layer, Sdf.Path("/World/sphere1"), layer, dst)
    prim = stage.GetPrimAtPath(dst)
    prim.ClearCustomDataByKey("scene_ir")
    prim.GetAttribute("xformOp:translate").Set(Gf.Vec3d(*centre))
    prim.GetAttribute("xformOp:scale").Set(Gf.Vec3d(radius, radius, radius))
    UsdShade.MaterialBindingAPI(prim).Bind(mat)


def variant(out, keep_light, mesh):  # mesh: None | 'emissive' | 'black'
    stage = Usd.Stage.Open(SRC)
    if mesh:
        mat = material(stage, "/World/Looks/lamp_" + mesh, mesh == "emissive")
    for name, c in LIGHTS.items():
        if not keep_light:
            stage.RemovePrim("/World/" + name)
        if mesh:
            add_mesh(stage, name + ("_geom" if keep_light else ""), c, R if mesh == "emissive" else R * (1 - 1e-3), mat)
    stage.GetRootLayer().Export(out)
    print("wrote", out)


os.makedirs(OUT, exist_ok=True)
variant(os.path.join(OUT, "A_spherelight.usda"), True, None)
variant(os.path.join(OUT, "B_emissive_mesh.usda"), False, "emissive")
variant(os.path.join(OUT, "C_spherelight_black_mesh.usda"), True, "black")
variant(os.path.join(OUT, "D_spherelight_emissive_mesh.usda"), True, "emissive")
