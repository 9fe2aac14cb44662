"""worldgen.dask's tiled render against one process at equal cores: the default scene (refined by
--refine) rendered by `worldgen render` on all cores, then in tiles by a Dask LocalCluster of one
single-threaded worker process per core; wall times, the workers' preparation (each bakes the
scene and builds the light cache once), Dask's overhead, and whether the files are the same bytes.
Needs scripts/build.sh, scripts/install-python.sh and `distributed` (scripts/bootstrap.sh).

    .venv/bin/python bench/dask_render.py [--refine 1] [--width 640 --height 360 --spp 16] [--tile 64]
"""
import argparse
import filecmp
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
    ap.add_argument("--refine", type=float, default=1)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--tile", type=int, default=64)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--budget-mib", type=int, default=12000)
    a = ap.parse_args()
    import worldgen
    import worldgen.dask
    from dask.distributed import Client, LocalCluster

    size = ["--width", str(a.width), "--height", str(a.height), "--spp", str(a.spp)]
    with tempfile.TemporaryDirectory() as tmp:
        scene_path = scene_copy(tmp, a.refine, a.budget_mib)
        t0 = time.monotonic()
        subprocess.run([str(WORLDGEN), "render", str(scene_path), "-o", f"{tmp}/single.exr", *size, "--threads", str(a.workers)],
                       check=True, capture_output=True)
        single = time.monotonic() - t0
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, Client(cluster) as client:
            client.run(lambda: None)  # the workers are up
            t0 = time.monotonic()
            rep = worldgen.dask.render(worldgen.Scene.load(scene_path), f"{tmp}/dask.exr", client, tile=a.tile, width=a.width,
                                       height=a.height, spp=a.spp, log=None)
            dask = time.monotonic() - t0
        same = filecmp.cmp(f"{tmp}/single.exr", f"{tmp}/dask.exr", shallow=False)
    print(f"machine: {os.cpu_count()} cores; default scene refined {a.refine:g}, {a.width} x {a.height}, {a.spp} spp, "
          f"{rep['tiles']} tiles of {a.tile} px")
    print(f"  one process, {a.workers} threads: {single:.1f} s")
    print(f"  Dask LocalCluster, {a.workers} workers x 1 thread: {dask:.1f} s (each worker's preparation up to "
          f"{rep['prepare_seconds']:.1f} s)")
    print(f"  Dask overhead: {100 * (dask / single - 1):+.1f} % (target <= 15 %); the same bytes: {same}")


if __name__ == "__main__":
    main()
