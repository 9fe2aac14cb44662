"""worldgen.dask: bricked builds on a LocalCluster of worker processes give the bytes of a
single-process `worldgen build --bricks always`, also when a worker is killed mid-run."""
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
    bad = subprocess.run([str(pathlib.Path(sys.executable).parent / "worldgen-dask"), "build", str(tmp_path / "missing.toml"), "--out",
                          str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "missing.toml" in bad.stdout
