#!/usr/bin/env python3
"""Seed corpora for the fuzz targets, made from the project's example files and small valid
files of each format: fuzz/make_seeds.py OUT writes OUT/<target>/... (scripts/fuzz.sh calls
it). The state target's seed is the model's own save(), written by the target itself."""
import pathlib
import shutil
import struct
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
out = pathlib.Path(sys.argv[1])


def put(target, name, data):
    d = out / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


# scenes: every example scene
for scene in sorted((ROOT / "scenes").glob("*.toml")):
    put("fuzz_scene", scene.name, scene.read_bytes())

# meshes: a tetrahedron in each form the readers take
verts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
head = "ply\nformat {}\ncomment tetrahedron\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n" \
       "property float nx\nproperty float ny\nproperty float nz\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
ascii_body = "".join(f"{x} {y} {z} 0 0 1\n" for x, y, z in verts) + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces)
put("fuzz_ply", "tetra_ascii.ply", head.format("ascii 1.0") + ascii_body)
binary = head.format("binary_little_endian 1.0").encode()
binary += b"".join(struct.pack("<6f", x, y, z, 0, 0, 1) for x, y, z in verts)
binary += b"".join(struct.pack("<B3i", 3, a, b, c) for a, b, c in faces)
put("fuzz_ply", "tetra_binary.ply", binary)
put("fuzz_ply", "quad_polygon.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
    "element face 1\nproperty list uint uint vertex_index\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
obj = "# tetrahedron\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in verts) + "vt 0 0\nvt 1 0\nvn 0 0 1\n"
put("fuzz_obj", "tetra.obj", obj + "f 1/1/1 3/2/1 2//1\nf 1 2 4\nf -4 -1 -2\nf 2/1 3/2 4/1\n")

# height maps: the selector byte (0 .png, 1 .tif, 2 .exr, 3 .asc) then the file
put("fuzz_heightmap", "ridge.png", b"\x00" + (ROOT / "data" / "ridge.png").read_bytes())
put("fuzz_heightmap", "grid.asc", b"\x03" + b"ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 30\nNODATA_value -9999\n"
    b"1 2 3 4\n5 6 7 8\n9 10 11 -9999\n")
try:
    from osgeo import gdal
    import numpy as np
    gdal.UseExceptions()
    tmp = out / "dem.tif"
    ds = gdal.GetDriverByName("GTiff").Create(str(tmp), 8, 6, 1, gdal.GDT_Float32)
    ds.SetGeoTransform((500000, 30, 0, 4100000, 0, -30))
    ds.SetProjection('PROJCS["UTM 17N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],'
                     'PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Transverse_Mercator"],'
                     'PARAMETER["central_meridian",-81],PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],'
                     'UNIT["metre",1]]')
    ds.GetRasterBand(1).WriteArray(np.arange(48, dtype=np.float32).reshape(6, 8) * 3.0)
    ds = None
    put("fuzz_heightmap", "dem.tif", b"\x01" + tmp.read_bytes())
    tmp.unlink()
except ImportError:
    print("make_seeds: no GDAL Python bindings; the GeoTIFF seed is left out", file=sys.stderr)
try:
    import OpenImageIO as oiio
    import numpy as np
    tmp = out / "h.exr"
    o = oiio.ImageOutput.create(str(tmp))
    o.open(str(tmp), oiio.ImageSpec(8, 6, 1, "float"))
    o.write_image(np.linspace(0, 100, 48, dtype=np.float32).reshape(6, 8, 1))
    o.close()
    put("fuzz_heightmap", "h.exr", b"\x02" + tmp.read_bytes())
    tmp.unlink()
except ImportError:
    print("make_seeds: no OpenImageIO Python bindings; the EXR seed is left out", file=sys.stderr)

# .vdb: a small fog volume with metadata, written by OpenVDB's own Python bindings
try:
    import pyopenvdb as vdb
    import numpy as np
    g = vdb.FloatGrid()
    a = np.zeros((6, 6, 6), dtype=np.float32)
    a[1:5, 1:5, 1:5] = np.linspace(0.1, 1.0, 64, dtype=np.float32).reshape(4, 4, 4)
    g.copyFromArray(a)
    g.name = "density"
    g.gridClass = vdb.GridClass.FOG_VOLUME
    g.transform = vdb.createLinearTransform(voxelSize=0.5)
    i = vdb.BoolGrid()
    i.copyFromArray(a > 0.5)
    i.name = "mask"
    tmp = out / "small.vdb"
    vdb.write(str(tmp), grids=[g, i], metadata={"worldgen:kind": "seed", "count": 3})
    for target in ("fuzz_vdb_header", "fuzz_vdb"):
        put(target, "small.vdb", tmp.read_bytes())
    tmp.unlink()
except ImportError:
    print("make_seeds: no pyopenvdb; the .vdb seeds are left out", file=sys.stderr)

# kept findings join their target's corpus
for d in sorted((ROOT / "fuzz" / "regressions").glob("*")):
    for f in sorted(d.iterdir()):
        if f.is_file():
            put(d.name, "regression-" + f.name, f.read_bytes())
print(f"make_seeds: {sum(1 for _ in out.rglob('*') if _.is_file())} seeds in {out}")
