"""Run by Blender (`blender -b --factory-startup --python import_and_render.py -- VDB PLY OUT.png FACTS.json`):
imports a World Generator .vdb as a volume and a terrain .ply as a mesh, renders the volume
with Cycles on the CPU and writes what it saw (grid names, mesh size) as JSON."""
import json
import sys

import bpy

vdb, ply, png, facts_path = sys.argv[sys.argv.index("--") + 1:]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 16
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
scene.render.resolution_x = scene.render.resolution_y = 96
scene.render.filepath = png
scene.render.image_settings.file_format = "PNG"

world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (0.0, 0.0, 0.0, 1.0)
scene.world = world

bpy.ops.object.volume_import(filepath=vdb)
vol = bpy.context.active_object
vol.data.grids.load()
grid_names = sorted(g.name for g in vol.data.grids)
mat = bpy.data.materials.new("cloud")
mat.use_nodes = True
nodes = mat.node_tree.nodes
nodes.clear()
out = nodes.new("ShaderNodeOutputMaterial")
pv = nodes.new("ShaderNodeVolumePrincipled")  # reads the grid named "density"
pv.inputs["Density"].default_value = 0.05
mat.node_tree.links.new(pv.outputs["Volume"], out.inputs["Volume"])
vol.data.materials.append(mat)

# frame the volume's bounding box
corners = [vol.matrix_world @ __import__("mathutils").Vector(c) for c in vol.bound_box]
lo = [min(c[i] for c in corners) for i in range(3)]
hi = [max(c[i] for c in corners) for i in range(3)]
centre = [(a + b) / 2 for a, b in zip(lo, hi)]
size = max(b - a for a, b in zip(lo, hi))
cam_data = bpy.data.cameras.new("cam")
cam_data.clip_end = 10.0 * size
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
# the file's coordinates are used as they are (our y up is Blender's y): look along +y at the box
cam.location = (centre[0], centre[1] - 2.2 * size, centre[2])
cam.rotation_euler = (1.5708, 0.0, 0.0)  # look along +y
scene.camera = cam
sun_data = bpy.data.lights.new("sun", type="SUN")
sun_data.energy = 10.0
sun = bpy.data.objects.new("sun", sun_data)
sun.rotation_euler = (0.6, 0.2, 0.3)
scene.collection.objects.link(sun)
bpy.ops.render.render(write_still=True)

bpy.ops.import_mesh.ply(filepath=ply)
mesh = bpy.context.active_object
facts = {"grids": grid_names, "ply_vertices": len(mesh.data.vertices), "ply_faces": len(mesh.data.polygons),
         "volume_bounds": [lo, hi]}
with open(facts_path, "w") as f:
    json.dump(facts, f)
