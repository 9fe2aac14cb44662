"""Bricked builds on a Dask cluster (``dask.distributed``): every brick of every volume is a task.

    from dask.distributed import Client, LocalCluster
    import worldgen, worldgen.dask
    scene = worldgen.Scene.load("scenes/default.toml")
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        report = worldgen.dask.build(scene, "out", client)

The result is byte for byte what ``worldgen build --bricks always`` writes (docs/scale.md): each
brick is baked where Dask sends it (the earlier volumes' parts it needs are baked beside it, so
no task waits on another's files), written to a staging folder beside the output — which every
worker must see: a shared file system on a cluster — and moved in only when every brick is
there. A worker that dies takes its tasks with it; the scheduler runs them again elsewhere
(``retries`` more times for a task that fails itself). The volumes go one after another: a
volume's bricks need to know which earlier volumes hold occupying voxels.

Any Dask deployment works (SSH, Kubernetes, SLURM through Dask's own tools); the workers need
this package installed. ``worldgen-dask`` is the command-line form.
"""
from __future__ import annotations

import os
import pathlib
import shutil
import time
import uuid

from . import _worldgen
from ._worldgen import Scene


def _scene_on_worker(text: str, file: str) -> Scene:
    return Scene.from_toml(text, file=file)


def _bake_brick(text, file, volume, index, brick_blocks, occupying, folder, up_axis, nanovdb):
    """One task: brick `index` of volume `volume` into `folder`; its manifest entry or None."""
    scene = _scene_on_worker(text, file)
    return _worldgen._write_brick(scene, volume, tuple(index), brick_blocks, list(occupying), folder, up_axis, nanovdb)


def build(scene: Scene, out_dir, client, *, up_axis: str | None = None, nanovdb: bool | None = None, retries: int = 2,
          progress=None, log=print) -> dict:
    """Bakes and writes every volume of `scene` brick by brick on `client`'s cluster into
    OUT_DIR/<name>/ (bricks.toml and a .vdb per brick holding voxels), and the terrains' meshes
    and height maps; all or nothing. progress(done, total) after each brick. Returns a report:
    per volume its bricks, active voxels and seconds; the total seconds and the dashboard link."""
    t0 = time.monotonic()
    out = pathlib.Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    staging = out / f".worldgen-dask-staging-{uuid.uuid4().hex[:12]}"
    staging.mkdir()
    text, file = scene.text, str(scene.file)
    dashboard = getattr(client, "dashboard_link", None)
    if log and dashboard:
        log(f"worldgen.dask: Dask dashboard at {dashboard}")
    report = {"scene": file, "volumes": [], "dashboard": dashboard}
    try:
        plan = _worldgen._brick_plan(scene)
        total = sum(n[0] * n[1] * n[2] for _, _, _, n in plan)
        done = 0
        occupying: list[bool] = []
        for v, (name, kind, brick_blocks, counts) in enumerate(plan):
            tv = time.monotonic()
            folder = staging / name
            folder.mkdir()
            futures = []
            for i in range(counts[0]):
                for j in range(counts[1]):
                    for k in range(counts[2]):
                        futures.append(client.submit(_bake_brick, text, file, v, (i, j, k), brick_blocks, tuple(occupying), str(folder),
                                                     up_axis, nanovdb, key=f"worldgen-brick-{name}-{i}-{j}-{k}-{staging.name}",
                                                     retries=retries, pure=False))
            entries = []
            from dask.distributed import as_completed
            for future in as_completed(futures):
                entry = future.result()
                done += 1
                if progress:
                    progress(done, total)
                if entry is not None:
                    entries.append(entry)
            occupying.append(any(e["occupying"] for e in entries))
            _worldgen._write_manifest(scene, v, brick_blocks, entries, folder, up_axis)
            report["volumes"].append({"name": name, "kind": kind, "bricks": len(entries), "brick_blocks": brick_blocks,
                                      "active_voxels": sum(e["active_voxels"] for e in entries),
                                      "seconds": time.monotonic() - tv})
            if log:
                r = report["volumes"][-1]
                log(f"{name:<16} {r['active_voxels']:>12} active voxels in {r['bricks']} bricks {r['seconds']:>7.2f} s")
        _worldgen._write_terrain_outputs(scene, staging, up_axis)
        _worldgen._move_staged_into(staging, out)  # as `worldgen build` does
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    report["seconds"] = time.monotonic() - t0
    return report


def main(argv=None) -> int:
    """`worldgen-dask build SCENE --out DIR [--scheduler ADDRESS | --workers N]`."""
    import argparse

    ap = argparse.ArgumentParser(prog="worldgen-dask", description="Bricked builds on a Dask cluster (worldgen.dask)")
    sub = ap.add_subparsers(dest="verb", required=True)
    b = sub.add_parser("build", help="bake every volume brick by brick on the cluster into DIR/<name>/, as `worldgen build --bricks always`")
    b.add_argument("scene", help="scene file (TOML)")
    b.add_argument("--out", required=True, help="output folder (created if missing; a shared file system for a remote cluster)")
    b.add_argument("--scheduler", help="a running Dask scheduler's address (tcp://host:8786); default: a local cluster")
    b.add_argument("--workers", type=int, default=os.cpu_count(), help="local cluster: worker processes (default: the cores)")
    b.add_argument("--threads-per-worker", type=int, default=1, help="local cluster: threads per worker process")
    b.add_argument("--up-axis", choices=["y", "z"], help="up axis of the written files (overrides export.up_axis)")
    b.add_argument("--nanovdb", action="store_true", default=None, help="also write a .nvdb per brick")
    a = ap.parse_args(argv)
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("worldgen-dask: needs dask.distributed (pip install distributed)", flush=True)
        return 2
    import worldgen

    try:
        scene = worldgen.Scene.load(a.scene)
    except worldgen.InputError as e:
        print(f"worldgen-dask: error: {e}", flush=True)
        return 2
    cluster = None
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=a.threads_per_worker, processes=True, dashboard_address=":0")
        client = Client(cluster)
    try:
        rep = build(scene, a.out, client, up_axis=a.up_axis, nanovdb=a.nanovdb)
    except worldgen.InputError as e:
        print(f"worldgen-dask: error: {e}", flush=True)
        return 2
    finally:
        client.close()
        if cluster:
            cluster.close()
    voxels = sum(v["active_voxels"] for v in rep["volumes"])
    print(f"built {len(rep['volumes'])} volumes ({voxels} active voxels) into {a.out} in {rep['seconds']:.2f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
