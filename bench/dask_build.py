"""worldgen.dask against one process at equal cores: the default scene refined (--refine, default
2: 586 M active voxels) built brick by brick by `worldgen build --bricks always` on all cores, then
by a Dask LocalCluster of one single-threaded worker process per core; wall times, active voxels
per second per core, and Dask's overhead. Needs scripts/build.sh, scripts/install-python.sh and
`distributed` (scripts/bootstrap.sh installs it).

    .venv/bin/python bench/dask_build.py [--refine 2] [--workers N]
"""
import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))
sys.path.insert(0, str(ROOT / "bench"))
from scale_build import scene_copy  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--refine", type=float, default=2)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    a = ap.parse_args()
    import worldgen
    import worldgen.dask
    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        scene_path = scene_copy(tmp, a.refine, 20000)
        t0 = time.monotonic()
        subprocess.run([str(WORLDGEN), "build", str(scene_path), "--out", f"{tmp}/single", "--bricks", "always", "--threads",
                        str(a.workers)], check=True, capture_output=True)
        single = time.monotonic() - t0
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, Client(cluster) as client:
            client.run(lambda: None)  # the workers are up
            t0 = time.monotonic()
            rep = worldgen.dask.build(worldgen.Scene.load(scene_path), f"{tmp}/dask", client, log=None)
            dask = time.monotonic() - t0
    active = sum(v["active_voxels"] for v in rep["volumes"])
    bricks = sum(v["bricks"] for v in rep["volumes"])
    print(f"machine: {os.cpu_count()} cores; default scene refined {a.refine:g}: {active / 1e6:.0f} M active voxels, {bricks} bricks")
    print(f"  one process, {a.workers} threads: {single:.1f} s, {active / single / a.workers / 1e6:.2f} M active voxels/s per core")
    print(f"  Dask LocalCluster, {a.workers} workers x 1 thread: {dask:.1f} s, {active / dask / a.workers / 1e6:.2f} M active voxels/s per core")
    print(f"  Dask overhead: {100 * (dask / single - 1):+.1f} % (target <= 15 %)")


if __name__ == "__main__":
    main()
