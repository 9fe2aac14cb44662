"""Run by Blender (`blender -b --factory-startup --python import_z_up.py -- VDB GLB OUT.png FACTS.json`):
imports a terrain written with export.up_axis = "z" — its .vdb as a volume, its .glb through
Blender's glTF importer — and writes both objects' world bounds, the mesh's size and colour
attribute as JSON; renders the volume's density with Cycles from the south, level."""
import json
import sys

import bpy
import mathutils
import numpy

# Debian 12's Blender 3.4 glTF importer still spells numpy's removed alias np.bool (gone in
# the numpy 1.24 it ships with)
if not hasattr(numpy, "bool"):
    numpy.bool = bool

vdb, glb, png, facts_path = sys.argv[sys.argv.index("--") + 1:]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 8
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
scene.render.resolution_x, scene.render.resolution_y = 128, 64
scene.render.filepath = png
scene.render.image_settings.file_format = "PNG"
world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (0.0, 0.0, 0.0, 1.0)
scene.world = world


def bounds(obj):
    corners = [obj.matrix_world @ mathutils.Vector(c) for c in obj.bound_box]
    return [[min(c[i] for c in corners) for i in range(3)], [max(c[i] for c in corners) for i in range(3)]]


bpy.ops.object.volume_import(filepath=vdb)
vol = bpy.context.active_object
vol.data.grids.load()
grids = sorted(g.name for g in vol.data.grids)
vol_bounds = bounds(vol)
mat = bpy.data.materials.new("terrain")
mat.use_nodes = True
nodes = mat.node_tree.nodes
nodes.clear()
out = nodes.new("ShaderNodeOutputMaterial")
pv = nodes.new("ShaderNodeVolumePrincipled")  # reads the grid named "density"
pv.inputs["Density"].default_value = 0.01
mat.node_tree.links.new(pv.outputs["Volume"], out.inputs["Volume"])
vol.data.materials.append(mat)

# a level camera south of the box (−y in Blender's frame), looking north (+y)
lo, hi = vol_bounds
centre = [(a + b) / 2 for a, b in zip(lo, hi)]
width = hi[0] - lo[0]
cam_data = bpy.data.cameras.new("cam")
cam_data.clip_end = 20.0 * width
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
cam.location = (centre[0], lo[1] - 1.2 * width, centre[2])
cam.rotation_euler = (1.5708, 0.0, 0.0)
scene.camera = cam
sun_data = bpy.data.lights.new("sun", type="SUN")
sun_data.energy = 5.0
sun = bpy.data.objects.new("sun", sun_data)
sun.rotation_euler = (0.6, 0.2, 0.3)
scene.collection.objects.link(sun)
bpy.ops.render.render(write_still=True)

bpy.ops.import_scene.gltf(filepath=glb)
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
m = meshes[0]
facts = {"grids": grids, "volume_bounds": vol_bounds, "glb_bounds": bounds(m), "glb_vertices": len(m.data.vertices),
         "glb_colors": [a.name for a in m.data.color_attributes] if hasattr(m.data, "color_attributes") else
         [a.name for a in m.data.vertex_colors]}
with open(facts_path, "w") as f:
    json.dump(facts, f)
