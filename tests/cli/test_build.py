"""`worldgen build` and `worldgen info` end to end: files, grids, transforms, metadata, the
insertion priority in the default scene, meshes in a mesh reader, determinism."""
import json
import struct
import textwrap
import tomllib

import numpy as np
import pyopenvdb as vdb
import pytest
import trimesh

from conftest import ROOT, run

VOLUMES = ("valley", "deck", "cumulus")
DEFAULT = tomllib.loads((ROOT / "scenes" / "default.toml").read_text())
VOL = {v["name"]: v for v in DEFAULT["volume"]}


def dense(grid):
    """The grid's active bounding box as a numpy array, with its index origin."""
    (lo, hi) = grid.evalActiveVoxelBoundingBox()
    shape = tuple(h - l + 1 for l, h in zip(lo, hi))
    arr = np.zeros(shape, dtype=np.float32)
    grid.copyToArray(arr, ijk=lo)
    return arr, np.array(lo)


def test_default_scene_writes_one_vdb_per_volume_and_the_mesh(default_build):
    out, report, proc = default_build
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([f"{v}.vdb" for v in VOLUMES] + ["valley.ply"])
    assert "built 3 volumes" in proc.stdout
    rep = json.loads(report.read_text())
    assert [v["name"] for v in rep["volumes"]] == list(VOLUMES)
    for v in rep["volumes"]:
        assert v["active_voxels"] > 100_000
        assert 0 < v["memory_bytes"] <= v["estimated_bytes"]
        assert v["seconds"] > 0


def test_grids_transforms_and_metadata_read_back(default_build):
    out, _, _ = default_build
    meta = vdb.readMetadata(str(out / "valley.vdb"))
    assert meta["worldgen:materials"].split("\n") == ["cloud", "grass", "forest", "rock", "snow", "water"]
    assert meta["worldgen:kind"] == "terrain"
    assert meta["worldgen:types"].split("\n")[:5] == ["air", "soil", "rock", "water", "cloud"]
    # Debian's pyopenvdb cannot open int32 grids; the C++ tests read those back with OpenVDB
    listed = run("info", out / "valley.vdb", check=True).stdout
    for grid in ("'density' float", "'type' int32", "'material' int32"):
        assert f"grid {grid}" in listed
    deck = vdb.read(str(out / "deck.vdb"), "density")
    d = VOL["deck"]
    v = d["voxel_size"]
    assert deck.gridClass == vdb.GridClass.FOG_VOLUME
    assert deck.transform.voxelSize() == (v, v, v)
    # voxel (0, 0, 0)'s centre is half a voxel inside the box's min corner
    assert deck.transform.indexToWorld((0, 0, 0)) == tuple(m + v / 2 for m in d["min"])
    lo, hi = deck.evalActiveVoxelBoundingBox()
    assert deck.transform.indexToWorld(lo)[1] >= d["y0"] - v / 2 and deck.transform.indexToWorld(hi)[1] <= d["y1"] + v / 2
    valley = vdb.read(str(out / "valley.vdb"), "density")
    # fit = "dem": 403 × 344 texels of 74 m × 93 m
    (vlo, vhi) = valley.evalActiveVoxelBoundingBox()
    extent_x = (vhi[0] - vlo[0] + 1) * VOL["valley"]["voxel_size"]
    assert 29_500 < extent_x < 30_500


def test_info_describes_the_files(default_build):
    out, _, _ = default_build
    proc = run("info", out / "cumulus.vdb", check=True)
    assert "grid 'density' float class fog volume" in proc.stdout
    assert "grid 'type' int32" in proc.stdout and "grid 'material' int32" in proc.stdout
    assert "worldgen:materials = cloud,grass" in proc.stdout


def test_ridges_pierce_the_deck_and_no_cloud_sits_inside_the_ground(default_build):
    out, _, _ = default_build
    valley = vdb.read(str(out / "valley.vdb"), "density")
    deck = vdb.read(str(out / "deck.vdb"), "density")
    v, vlo = dense(valley)
    d, dlo = dense(deck)
    # world centres of every deck voxel → the valley voxel containing them
    ii, jj, kk = np.meshgrid(*(np.arange(n) for n in d.shape), indexing="ij")
    dv, vv = VOL["deck"]["voxel_size"], VOL["valley"]["voxel_size"]
    world = np.stack([ii + dlo[0], jj + dlo[1], kk + dlo[2]], axis=-1) * dv + np.array(VOL["deck"]["min"]) + dv / 2
    vidx = np.floor((world - np.array(VOL["valley"]["min"])) / vv).astype(int) - vlo
    inside = np.all((vidx >= 0) & (vidx < np.array(v.shape)), axis=-1)
    ground = np.zeros(d.shape, dtype=bool)
    sel = vidx[inside]
    ground[inside] = v[sel[:, 0], sel[:, 1], sel[:, 2]] > 0.0
    assert ground.sum() > 10_000, "the ridges must reach into the deck"
    assert np.count_nonzero(d[ground]) == 0, "cloud density inside the ground"
    assert np.count_nonzero(d[~ground]) > 1_000_000


def test_terrain_mesh_loads_in_a_mesh_reader(default_build):
    out, _, _ = default_build
    mesh = trimesh.load(out / "valley.ply", force="mesh")
    assert len(mesh.vertices) > 100_000 and len(mesh.faces) > 200_000
    lo, hi = mesh.bounds
    assert lo[0] == pytest.approx(-15000, abs=1) and hi[0] == pytest.approx(-15000 + 403 * 74.4, rel=0.01)
    relief = 840.0 * VOL["valley"]["height_scale"]  # 236 … 1076 m in the DEM
    assert lo[1] >= 0 and hi[1] - lo[1] == pytest.approx(relief, rel=0.05)
    assert (mesh.face_normals[:, 1] > 0).all(), "every face points up (counter-clockwise seen from above)"
    assert mesh.face_normals[:, 1].mean() > 0.8


def test_same_result_with_one_and_two_threads(tmp_path):
    scene = ROOT / "scenes" / "cumulus_study.toml"
    for t in (1, 2):
        run("build", scene, "--out", tmp_path / f"t{t}", "--threads", t, check=True)
    a = vdb.read(str(tmp_path / "t1" / "puff.vdb"), "density")
    b = vdb.read(str(tmp_path / "t2" / "puff.vdb"), "density")
    assert a.activeVoxelCount() == b.activeVoxelCount() > 10_000
    (da, la), (db, lb) = dense(a), dense(b)
    assert (la == lb).all() and np.array_equal(da, db)


def png_bit_depth(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height, depth = struct.unpack(">IIB", data[16:25])
    return width, height, depth


def test_procedural_terrain_exports_obj_and_height_maps(tmp_path):
    out = tmp_path / "out"
    run("build", ROOT / "scenes" / "procedural.toml", "--out", out, check=True)
    names = sorted(p.name for p in out.iterdir())
    assert names == ["ridges.obj", "ridges.ply", "ridges.vdb", "ridges_height.exr", "ridges_height.png", "sky.vdb"]
    assert trimesh.load(out / "ridges.obj", force="mesh").faces.shape[1] == 3
    w, h, depth = png_bit_depth(out / "ridges_height.png")
    assert depth == 16 and w > 100 and h > 100
    assert (out / "ridges_height.exr").read_bytes()[:4] == b"\x76\x2f\x31\x01"  # OpenEXR magic


@pytest.fixture(scope="module")
def bricked_build(tmp_path_factory):
    """The default scene built brick by brick: (output folder, report)."""
    out = tmp_path_factory.mktemp("bricked") / "out"
    report = out.parent / "report.json"
    run("build", ROOT / "scenes" / "default.toml", "--out", out, "--report", report, "--bricks", "always", check=True)
    return out, json.loads(report.read_text())


def test_bricked_default_scene_is_the_in_memory_one(default_build, bricked_build):
    """Every brick's density equals the in-memory volume's over the brick's blocks, and the
    bricks hold the same active voxels (their type and material: the C++ BrickedBuild tests,
    pyopenvdb reading no int32 grids)."""
    whole_out, whole_report, _ = default_build
    out, rep = bricked_build
    whole = {v["name"]: v for v in json.loads(whole_report.read_text())["volumes"]}
    assert sorted(p.name for p in out.iterdir()) == sorted(list(VOLUMES) + ["valley.ply"])
    for v in rep["volumes"]:
        name = v["name"]
        manifest = tomllib.loads((out / name / "bricks.toml").read_text())
        assert manifest["format"] == "worldgen-bricks" and manifest["volume"] == name
        assert v["active_voxels"] == whole[name]["active_voxels"] == manifest["active_voxels"]
        assert v["leaf_nodes"] == whole[name]["leaf_nodes"]
        assert v["bricks"] == len(manifest["brick"]) > 1
        assert sorted(p.name for p in (out / name).iterdir()) == sorted([b["file"] for b in manifest["brick"]] + ["bricks.toml"])
        ref = vdb.read(str(whole_out / f"{name}.vdb"), "density")
        total = 0
        for b in manifest["brick"]:
            grid = vdb.read(str(out / name / b["file"]), "density")
            assert grid.transform.indexToWorld((3, 4, 5)) == ref.transform.indexToWorld((3, 4, 5))
            lo = [8 * x for x in b["blocks_lo"]]
            shape = tuple(8 * (h - l) for l, h in zip(b["blocks_lo"], b["blocks_hi"]))
            mine, theirs = np.zeros(shape, np.float32), np.zeros(shape, np.float32)
            grid.copyToArray(mine, ijk=lo)
            ref.copyToArray(theirs, ijk=lo)
            assert np.array_equal(mine, theirs), f"{name} brick {b['index']}"
            (alo, ahi) = grid.evalActiveVoxelBoundingBox()
            assert all(l <= a and h >= z for l, a, h, z in zip(lo, alo, [l + s - 1 for l, s in zip(lo, shape)], ahi)), "a brick stays in its blocks"
            assert grid.activeVoxelCount() == b["active_voxels"]
            total += b["active_voxels"]
        assert total == whole[name]["active_voxels"]
    listed = run("info", out / "deck" / "bricks.toml", check=True).stdout
    assert f"{whole['deck']['active_voxels']} active voxels" in listed
    assert "256 voxels a side" in listed


def test_a_world_above_the_budget_is_bricked_and_render_refuses_it(tmp_path):
    """Above world.memory_budget_mib `build` bakes brick by brick on its own; `render` refuses,
    naming each volume's share and a coarsening that fits; `--bricks never` refuses too."""
    text = (ROOT / "scenes" / "cumulus_study.toml").read_text().replace("memory_budget_mib = 2048", "memory_budget_mib = 16")
    scene = tmp_path / "tight.toml"
    scene.write_text(text)
    dry = run("build", scene, "--out", tmp_path / "x", "--dry-run", check=True)
    assert "above it: `build` bakes brick by brick" in dry.stdout
    run("build", scene, "--out", tmp_path / "out", check=True)
    assert (tmp_path / "out" / "puff" / "bricks.toml").exists() and not (tmp_path / "out" / "puff.vdb").exists()
    refused = run("render", scene, "-o", tmp_path / "img.png", "--spp", "1", "--width", "8", "--height", "8")
    assert refused.returncode == 2
    assert "world.memory_budget_mib" in refused.stderr and "coarsen every voxel_size by" in refused.stderr and "puff (cumulus)" in refused.stderr
    never = run("build", scene, "--out", tmp_path / "never", "--bricks", "never")
    assert never.returncode == 2 and "world.memory_budget_mib" in never.stderr and not (tmp_path / "never").exists()
    # an in-memory build into the same folder replaces the bricks by the one file
    run("build", ROOT / "scenes" / "cumulus_study.toml", "--out", tmp_path / "out", check=True)
    assert (tmp_path / "out" / "puff.vdb").exists() and not (tmp_path / "out" / "puff").exists()
    bad = run("build", scene, "--out", tmp_path / "out", "--bricks", "sometimes")
    assert bad.returncode == 2 and "--bricks" in bad.stderr


def test_info_names_a_wrong_manifest_field(tmp_path, bricked_build):
    out, _ = bricked_build
    text = (out / "cumulus" / "bricks.toml").read_text()
    bad = tmp_path / "bricks.toml"
    bad.write_text(text.replace("brick_blocks = 32", "brick_blocks = 9000"))
    proc = run("info", bad)
    assert proc.returncode == 2
    assert f"{bad}: brick_blocks: must be an integer in [1, 4096], got 9000" in proc.stderr


def test_render_reads_a_bricked_volume_as_the_whole_one(tmp_path, default_build, bricked_build):
    """A scene's `kind = "vdb"` volume given the bricked deck's bricks.toml renders to the same
    EXR bytes as one given the in-memory build's deck.vdb: render takes a bricked build as input."""
    whole_out, _, _ = default_build
    out, _ = bricked_build
    scene = textwrap.dedent("""\
        [camera]
        position = [-20000.0, 2500.0, 0.0]
        look_at = [0.0, 700.0, 0.0]
        fov = 60.0
        width = 64
        height = 36
        [render]
        spp = 1
        [[light]]
        kind = "sun"
        direction = [0.3, 0.8, 0.2]
        [[volume]]
        name = "deck"
        kind = "vdb"
        file = "{file}"
        min = [-15000.0, 300.0, -16000.0]
        max = [8000.0, 1100.0, 16000.0]
        voxel_size = 30.0
        """)
    for name, file in [("whole", whole_out / "deck.vdb"), ("bricks", out / "deck" / "bricks.toml")]:
        (tmp_path / f"{name}.toml").write_text(scene.format(file=file))
        run("render", tmp_path / f"{name}.toml", "-o", tmp_path / f"{name}.exr", check=True)
    assert (tmp_path / "whole.exr").read_bytes() == (tmp_path / "bricks.exr").read_bytes()
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(str(tmp_path / "bricks.exr"))
    assert buf.getpixel(32, 18)[1] > 0, "the deck is lit, not a black image"
