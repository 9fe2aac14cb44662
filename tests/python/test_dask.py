"""worldgen.dask: bricked builds and tiled renders on a LocalCluster of worker processes give the
bytes of a single-process `worldgen build --bricks always` and `worldgen render`, also when a
worker is killed mid-run."""
import filecmp
import os
import pathlib
import signal
import subprocess
import sys
import threading

import pytest

import worldgen
import worldgen.dask

distributed = pytest.importorskip("distributed")

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen")).resolve()
sys.path.insert(0, str(ROOT / "bench"))
from scale_build import scene_copy  # noqa: E402  (the default scene refined, as the benchmark builds it)


def scene_at(tmp_path, refine):
    """The default scene with every voxel_size divided by `refine` (its own 4096 MiB budget)."""
    return scene_copy(tmp_path, refine, 4096)


def same_tree(a: pathlib.Path, b: pathlib.Path):
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    assert fa == fb
    _, mismatch, errors = filecmp.cmpfiles(a, b, [str(p) for p in fa], shallow=False)
    assert not mismatch and not errors, (mismatch, errors)
    return len(fa)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        with distributed.Client(c) as client:
            yield c, client


def single_process(scene_path, out):
    subprocess.run([str(WORLDGEN), "build", str(scene_path), "--out", str(out), "--bricks", "always"], check=True, capture_output=True)


def test_dask_build_gives_the_single_process_bytes(tmp_path, cluster):
    _, client = cluster
    scene_path = scene_at(tmp_path, 1)
    single_process(scene_path, tmp_path / "single")
    lines = []
    rep = worldgen.dask.build(worldgen.Scene.load(scene_path), tmp_path / "dask", client, log=lines.append)
    assert [v["name"] for v in rep["volumes"]] == ["valley", "deck", "cumulus"]
    assert any("dashboard" in line for line in lines)
    assert same_tree(tmp_path / "single", tmp_path / "dask") > 60
    assert not any(p.name.startswith(".worldgen") for p in (tmp_path / "dask").iterdir()), "no staging folder left"


@pytest.mark.slow
def test_half_voxel_build_survives_a_killed_worker(tmp_path, cluster):
    """The half-voxel default scene (586 M active voxels, 227 bricks) on 2 worker processes, one
    of them killed (SIGKILL) once some bricks are done: the scheduler reruns its tasks and the
    files are the single-process build's, byte for byte."""
    c, client = cluster
    scene_path = scene_at(tmp_path, 2)
    single_process(scene_path, tmp_path / "single")
    pids = client.run(os.getpid)  # worker address → pid
    killed = threading.Event()

    def progress(done, total):
        if done == 20 and not killed.is_set():
            os.kill(next(iter(pids.values())), signal.SIGKILL)
            killed.set()

    rep = worldgen.dask.build(worldgen.Scene.load(scene_path), tmp_path / "dask", client, progress=progress, log=None)
    assert killed.is_set()
    assert sum(v["bricks"] for v in rep["volumes"]) > 200
    same_tree(tmp_path / "single", tmp_path / "dask")


def test_command_line_form(tmp_path):
    scene = tmp_path / "puff.toml"
    scene.write_text((ROOT / "scenes" / "cumulus_study.toml").read_text())
    proc = subprocess.run([str(pathlib.Path(sys.executable).parent / "worldgen-dask"), "build", str(scene), "--out", str(tmp_path / "out"),
                           "--workers", "2"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Dask dashboard at http" in proc.stdout and "built 1 volumes" in proc.stdout
    assert (tmp_path / "out" / "puff" / "bricks.toml").exists()
    proc = subprocess.run([str(pathlib.Path(sys.executable).parent / "worldgen-dask"), "render", str(scene), "-o", str(tmp_path / "puff.exr"),
                           "--workers", "2", "--width", "48", "--height", "32", "--spp", "2", "--tile", "16"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Dask dashboard at http" in proc.stdout and "48 × 32, 2 spp, 6 tiles" in proc.stdout
    single_render(scene, tmp_path / "single.exr", "--width", "48", "--height", "32", "--spp", "2")
    assert filecmp.cmp(tmp_path / "single.exr", tmp_path / "puff.exr", shallow=False)
    bad = subprocess.run([str(pathlib.Path(sys.executable).parent / "worldgen-dask"), "build", str(tmp_path / "missing.toml"), "--out",
                          str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "missing.toml" in bad.stdout


def single_render(scene_path, image, *extra):
    subprocess.run([str(WORLDGEN), "render", str(scene_path), "-o", str(image), *extra], check=True, capture_output=True)


def test_dask_render_gives_the_single_process_bytes(tmp_path, cluster):
    """Tiles of 32 pixels (not multiples of the image: 160 × 90) on 2 workers, assembled by the
    client: the EXR and its depth AOV, then the PNG (auto exposure of the assembled image), are
    `worldgen render`'s files byte for byte."""
    _, client = cluster
    scene_path = ROOT / "scenes" / "default.toml"
    size = ["--width", "160", "--height", "90", "--spp", "2"]
    single_render(scene_path, tmp_path / "single.exr", *size, "--aov", "depth")
    single_render(scene_path, tmp_path / "single.png", *size)
    scene = worldgen.Scene.load(scene_path)
    lines = []
    rep = worldgen.dask.render(scene, tmp_path / "dask.exr", client, tile=32, width=160, height=90, spp=2, aovs=["depth"],
                               keep_prepared=True, log=lines.append)
    assert rep["tiles"] == 15 and rep["spp"] == 2
    assert any("dashboard" in line for line in lines)
    worldgen.dask.render(scene, tmp_path / "dask.png", client, tile=32, width=160, height=90, spp=2, log=None)
    for a, b in [("single.exr", "dask.exr"), ("single_depth.exr", "dask_depth.exr"), ("single.png", "dask.png")]:
        assert filecmp.cmp(tmp_path / a, tmp_path / b, shallow=False), (a, b)
    # and not trivially: another seed (the scene's is 7) changes the pixels
    worldgen.dask.render(scene, tmp_path / "seed.exr", client, tile=32, width=160, height=90, spp=2, seed=8, log=None)
    assert not filecmp.cmp(tmp_path / "single.exr", tmp_path / "seed.exr", shallow=False)
    assert client.run(worldgen.dask.release_prepared) == {w: False for w in client.run(os.getpid)}, "freed after each render"


def test_dask_render_survives_a_killed_worker(tmp_path, cluster):
    """One worker SIGKILLed once two tiles are in: its tiles run again elsewhere (a restarted
    worker prepares the scene afresh) and the image is still `worldgen render`'s."""
    _, client = cluster
    scene_path = ROOT / "scenes" / "default.toml"
    single_render(scene_path, tmp_path / "single.exr", "--width", "96", "--height", "64", "--spp", "3")
    pids = client.run(os.getpid)
    killed = threading.Event()

    def progress(done, total):
        if done == 2 and not killed.is_set():
            os.kill(next(iter(pids.values())), signal.SIGKILL)
            killed.set()

    rep = worldgen.dask.render(worldgen.Scene.load(scene_path), tmp_path / "dask.exr", client, tile=16, width=96, height=64, spp=3,
                               progress=progress, log=None)
    assert killed.is_set() and rep["tiles"] == 24
    assert filecmp.cmp(tmp_path / "single.exr", tmp_path / "dask.exr", shallow=False)


@pytest.mark.slow
def test_half_voxel_tiled_render_gives_the_single_process_bytes(tmp_path, cluster):
    """The half-voxel default scene (586 M active voxels; each worker bakes it whole, within a
    12000 MiB budget) rendered at 160 × 90 in 48-pixel tiles on 2 workers: `worldgen render`'s
    EXR byte for byte."""
    _, client = cluster
    scene_path = scene_copy(tmp_path, 2, 12000)
    single_render(scene_path, tmp_path / "single.exr", "--width", "160", "--height", "90", "--spp", "2")
    rep = worldgen.dask.render(worldgen.Scene.load(scene_path), tmp_path / "dask.exr", client, tile=48, width=160, height=90, spp=2,
                               log=None)
    assert rep["tiles"] == 8
    assert filecmp.cmp(tmp_path / "single.exr", tmp_path / "dask.exr", shallow=False)


def test_dask_render_refuses_what_cannot_be_tiled(tmp_path, cluster):
    _, client = cluster
    scene = worldgen.Scene.load(ROOT / "scenes" / "default.toml")
    with pytest.raises(worldgen.InputError, match=r"tile: must be a whole number of pixels in \[8, 4096\]"):
        worldgen.dask.render(scene, tmp_path / "x.exr", client, tile=4)
    with pytest.raises(worldgen.InputError, match=r"--spp: must be in \[1, 65536\]"):
        worldgen.dask.render(scene, tmp_path / "x.exr", client, spp=0)
    with pytest.raises(worldgen.InputError, match=r"\.png \(sRGB\) or \.exr"):
        worldgen.dask.render(scene, tmp_path / "x.jpg", client)
    timed = scene_at(tmp_path, 1)
    timed.write_text(timed.read_text().replace("spp        = 4", "spp        = 4\ntime       = 30"))
    with pytest.raises(worldgen.InputError, match="render.time: a render in tiles takes a fixed number of samples"):
        worldgen.dask.render(worldgen.Scene.load(timed), tmp_path / "x.exr", client)
    assert not list(tmp_path.glob("x.*"))


def test_dask_renders_a_simulations_frames_as_simulate_render_does(tmp_path, cluster):
    """The orographic example on a 2 km slice for an hour (frames 0-3, raining from frame 1 on):
    `worldgen simulate --render` against `worldgen simulate` then worldgen.dask.render_frames
    over its files, a frame per task: the same PNG bytes (the drops read back from
    rain_NNNN.ply, 90 000 a frame, rendered as their 20 000 spheres)."""
    import tomllib

    import toml

    _, client = cluster
    doc = tomllib.loads((ROOT / "scenes" / "orographic.toml").read_text())
    for v in doc.get("volume", []):
        if "heightmap" in v:
            v["heightmap"] = str((ROOT / "scenes" / v["heightmap"]).resolve())
    doc["simulation"]["min"][2], doc["simulation"]["max"][2] = -1000.0, 1000.0
    doc["simulation"]["duration"] = 3600.0
    doc["simulation"]["output_interval"] = 1200.0
    doc["render"].update(spp=1, max_depth=4)
    scene_path = tmp_path / "oro.toml"
    scene_path.write_text(toml.dumps(doc))
    size = ["--width", "48", "--height", "27"]
    subprocess.run([str(WORLDGEN), "simulate", str(scene_path), "--out", str(tmp_path / "single"), "--render", *size], check=True,
                   capture_output=True)
    subprocess.run([str(WORLDGEN), "simulate", str(scene_path), "--out", str(tmp_path / "dask")], check=True, capture_output=True)
    assert not list((tmp_path / "dask").glob("*.png")) or all(p.name.startswith("precipitation") for p in (tmp_path / "dask").glob("*.png"))
    rep = worldgen.dask.render_frames(worldgen.Scene.load(scene_path), tmp_path / "dask", client, width=48, height=27, log=None)
    assert rep["frames"] == [0, 1, 2, 3]
    assert b"element vertex 0\n" not in (tmp_path / "dask" / "rain_0002.ply").read_bytes()[:400], "the frames show rain"
    for f in rep["frames"]:
        name = f"frame_{f:04d}.png"
        assert (tmp_path / "single" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes(), name
    with pytest.raises(worldgen.InputError, match="no frame_NNNN.vdb for frames \\[7\\]"):
        worldgen.dask.render_frames(worldgen.Scene.load(scene_path), tmp_path / "dask", client, frames=[7], log=None)
    with pytest.raises(worldgen.InputError, match="no such file: frame 7"):
        worldgen.render_frame(worldgen.Scene.load(scene_path), tmp_path / "dask", 7)
