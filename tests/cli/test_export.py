"""Files for other tools (export.up_axis, .glb, .nvdb, GeoTIFF heights), checked by the tools
and formats themselves: OpenVDB's vdb_print and Python module, trimesh's glTF reader, GDAL's
GeoTIFF reader, NanoVDB's file header, and Blender importing the z-up files (slow)."""
import json
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT, run
from test_render import read_png

DEM = ROOT / "data" / "jacksboro_fault_dem.tif"

SCENE = f"""
[world]
seed = 1
[[material]]
name = "forest"
color = [0.1, 0.3, 0.1]
[[material]]
name = "rock"
color = [0.45, 0.42, 0.4]
[[volume]]
name = "valley"
kind = "terrain"
heightmap = "{DEM}"
fit = "dem"
min = [-15000.0, 0.0, -16000.0]
max = [15000.0, 1800.0, 16000.0]
voxel_size = 240.0
height_scale = 1.8
material = "forest"
surface_depth = 240.0
[[volume.rule]]
type = "rock"
material = "rock"
slope = [12.0, 90.0]
[volume.output]
mesh = ["ply", "glb"]
heightmap = ["tif", "tif16"]
"""


def rot(p):
    """Our y-up frame to Blender's z-up one: +90° about x, (x, y, z) → (x, −z, y)."""
    p = np.asarray(p, dtype=np.float64)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    scene = d / "valley.toml"
    scene.write_text(SCENE)
    run("build", scene, "--out", d / "y", check=True)
    run("build", scene, "--out", d / "z", "--up-axis", "z", "--nanovdb", check=True)
    return d


def read_ply_vertices(path):
    import trimesh
    return np.asarray(trimesh.load(path, process=False).vertices, dtype=np.float64)


def test_vdb_transform_turns_z_up(builds):
    vdb = pytest.importorskip("pyopenvdb")
    gy = vdb.read(str(builds / "y" / "valley.vdb"), "density")
    gz = vdb.read(str(builds / "z" / "valley.vdb"), "density")
    for ijk in [(0, 0, 0), (10, 3, 7), (124, 6, 132)]:
        wy = np.array(gy.transform.indexToWorld(ijk))
        wz = np.array(gz.transform.indexToWorld(ijk))
        assert np.allclose(wz, rot(wy), atol=1e-6), (ijk, wy, wz)
    assert gz.activeVoxelCount() == gy.activeVoxelCount()


def test_vdb_print_lists_our_grids(builds):
    vdb_print = shutil.which("vdb_print")
    if vdb_print is None:
        pytest.skip("vdb_print is not installed (libopenvdb-tools)")
    path = str(builds / "z" / "valley.vdb")
    short = subprocess.run([vdb_print, path], capture_output=True, text=True, check=True).stdout
    rows = {line.split()[0]: line.split()[1] for line in short.splitlines() if line.strip()}
    assert rows == {"density": "float", "material": "int32", "type": "int32"}, short
    long = subprocess.run([vdb_print, "-l", path], capture_output=True, text=True, check=True).stdout
    assert "worldgen:up_axis: z" in long and "class: fog volume" in long
    # the index-to-world matrix (row vectors): i → +x, j (our up) → +z, k → −y
    text = long[long.index("index to world:"):].splitlines()[1:5]
    m = np.array([[float(v) for v in r.strip().strip("[]").split(",")] for r in text])
    assert np.allclose(m[:3, :3], [[240, 0, 0], [0, 0, 240], [0, -240, 0]], atol=1e-9), m


def glb_attribute(path, name):
    """A float VEC3 vertex attribute of a .glb's first primitive, read by the format's layout
    (12-byte header, a JSON chunk, a BIN chunk)."""
    data = path.read_bytes()
    magic, version, _ = np.frombuffer(data[:12], "<u4")
    assert magic == 0x46546C67 and version == 2
    jlen = int(np.frombuffer(data[12:16], "<u4")[0])
    doc = json.loads(data[20:20 + jlen])
    binary = data[20 + jlen + 8:]
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"][name]]
    view = doc["bufferViews"][acc["bufferView"]]
    assert acc["componentType"] == 5126 and acc["type"] == "VEC3"
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return np.frombuffer(binary[start:start + 12 * acc["count"]], "<f4").reshape(-1, 3)


def test_meshes_turn_and_glb_stays_y_up(builds):
    trimesh = pytest.importorskip("trimesh")
    vy = read_ply_vertices(builds / "y" / "valley.ply")
    vz = read_ply_vertices(builds / "z" / "valley.ply")
    assert np.array_equal(vz.astype(np.float32), rot(vy).astype(np.float32))
    # glTF is y up by its specification, whatever export.up_axis says (importers turn it)
    for d in ("y", "z"):
        g = trimesh.load(builds / d / "valley.glb", force="mesh", process=False)
        assert np.allclose(np.asarray(g.vertices), vy, atol=1e-3)
        assert len(g.faces) * 3 == len(trimesh.load(builds / "y" / "valley.ply", process=False).faces) * 3
        colors = np.unique(np.round(glb_attribute(builds / d / "valley.glb", "COLOR_0").astype(np.float64), 3), axis=0)
        forest, rock = (0.1, 0.3, 0.1), (0.45, 0.42, 0.4)
        assert {tuple(c) for c in colors} <= {forest, rock} and len(colors) == 2, colors
    assert (builds / "y" / "valley.glb").read_bytes() == (builds / "z" / "valley.glb").read_bytes()


def test_geotiff_heights_carry_the_dems_georeference(builds):
    gdal = pytest.importorskip("osgeo.gdal")
    dem = gdal.Open(str(DEM))
    dt = dem.GetGeoTransform()
    f = gdal.Open(str(builds / "y" / "valley_height.tif"))
    t = f.GetGeoTransform()
    # fit = "dem": the box is the DEM's extent (30.0 km across its 403 columns, in degrees of
    # WGS 84), so pixel (0, 0) is the DEM's corner and a 240 m pixel spans 240/30000 of the
    # DEM's width in its own units
    assert t[0] == pytest.approx(dt[0], abs=1e-9) and t[3] == pytest.approx(dt[3], abs=1e-9)
    assert t[1] == pytest.approx(240.0 / 30000.0 * dem.RasterXSize * dt[1], rel=0.01)
    assert t[5] < 0 and t[2] == 0.0 and t[4] == 0.0
    assert f.RasterXSize == 125  # ceil(30 km / 240 m)
    assert f.GetProjection() == dem.GetProjection() and f.GetProjection()
    h = f.ReadAsArray().astype(np.float64)
    assert 0.0 <= h.min() < h.max() <= 1800.0
    f16 = gdal.Open(str(builds / "y" / "valley_height16.tif"))
    assert f16.GetGeoTransform() == t and f16.GetProjection() == f.GetProjection()
    b = f16.GetRasterBand(1)
    assert b.DataType == gdal.GDT_UInt16
    h16 = b.ReadAsArray() * b.GetScale() + b.GetOffset()
    assert np.abs(h16 - h).max() <= (h.max() - h.min()) / 65535.0 * 0.5 + 1e-3


def test_nanovdb_file_beside_the_vdb(builds):
    data = (builds / "z" / "valley.nvdb").read_bytes()
    assert data[:8] == (0x304244566F6E614E).to_bytes(8, "little"), "NanoVDB's file magic"
    for name in (b"density", b"type", b"material"):
        assert name in data
    assert not (builds / "y" / "valley.nvdb").exists(), "only where asked"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("blender") is None, reason="blender is not installed (scripts/bootstrap.sh --with-blender)")
def test_blender_sees_the_terrain_standing_upright(builds, tmp_path):
    png, facts = tmp_path / "z.png", tmp_path / "facts.json"
    script = ROOT / "tests" / "blender" / "import_z_up.py"
    proc = subprocess.run([shutil.which("blender"), "-b", "--factory-startup", "--python", str(script), "--",
                           str(builds / "z" / "valley.vdb"), str(builds / "z" / "valley.glb"), str(png), str(facts)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and facts.exists(), proc.stdout[-2000:] + proc.stderr[-2000:]
    f = json.loads(facts.read_text())
    assert f["grids"] == ["density", "material", "type"]
    for key in ("volume_bounds", "glb_bounds"):
        lo, hi = (np.array(v) for v in f[key])
        size = hi - lo
        # upright: 30 × 32 km across in x and y, the relief (under 1.8 km) along Blender's z
        assert size[0] > 25000 and size[1] > 25000 and size[2] < 2200, (key, size)
        assert -300 < lo[2] and hi[2] < 2200, (key, lo, hi)
    vlo, vhi = (np.array(v) for v in f["volume_bounds"])
    glo, ghi = (np.array(v) for v in f["glb_bounds"])
    # the mesh lies where the volume is (within a leaf of 8 voxels)
    assert np.all(np.abs(vlo[:2] - glo[:2]) < 8 * 240) and np.all(np.abs(vhi[:2] - ghi[:2]) < 8 * 240)
    assert f["glb_colors"], "the surface colours came through"
    # Cycles rendered the density: the terrain's band is brighter than the sky above it
    px = read_png(png).astype(float)
    h = px.shape[0]
    assert px[h // 2:].mean() > px[:h // 8].mean() + 5


@pytest.mark.parametrize("table,key,message", [
    ('up_axis = "x"', "export.up_axis", 'must be one of "y", "z", got "x"'),
    ("nanovdb = 3", "export.nanovdb", "must be true or false"),
    ('upaxis = "z"', "export.upaxis", 'unknown key (did you mean "up_axis"?)'),
])
def test_bad_export_keys_exit_2_naming_them(tmp_path, table, key, message):
    scene = tmp_path / "bad.toml"
    scene.write_text(f"[export]\n{table}\n")
    proc = run("build", scene, "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert f"{scene}: {key}: {message}" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_bad_up_axis_flag_is_refused(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[world]\nseed = 1\n")
    proc = run("build", scene, "--out", tmp_path / "out", "--up-axis", "x")
    assert proc.returncode == 2 and "--up-axis" in proc.stderr and "{y,z}" in proc.stderr
    assert not (tmp_path / "out").exists()
