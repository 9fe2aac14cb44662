"""Run by Blender (`blender -b --factory-startup --python import_weather.py -- FRAME.vdb RAIN.ply FACTS.json`):
imports a `worldgen simulate` frame as a volume and its display rain as a point cloud (a mesh
of vertices only) and writes what it found as JSON."""
import json
import sys

import bpy

vdb, ply, facts_path = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.object.volume_import(filepath=vdb)
vol = bpy.context.active_object
vol.data.grids.load()
grids = {g.name: g.data_type for g in vol.data.grids}
bpy.ops.import_mesh.ply(filepath=ply)
rain = bpy.context.active_object
ys = [v.co.y for v in rain.data.vertices]
facts = {"grids": grids, "points": len(rain.data.vertices), "edges": len(rain.data.edges), "faces": len(rain.data.polygons),
         "y_range": [min(ys), max(ys)] if ys else None}
with open(facts_path, "w") as f:
    json.dump(facts, f)
