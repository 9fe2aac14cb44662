"""Bricked builds, tiled renders and simulation frames on a Dask cluster (``dask.distributed``):
every brick of every volume, every tile of an image, every frame of a simulation is a task.

    from dask.distributed import Client, LocalCluster
    import worldgen, worldgen.dask
    scene = worldgen.Scene.load("scenes/default.toml")
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        report = worldgen.dask.build(scene, "out", client)
        worldgen.dask.render(scene, "out/view.exr", client, tile=64)

The result is byte for byte what ``worldgen build --bricks always`` writes (docs/scale.md): each
brick is baked where Dask sends it (the earlier volumes' parts it needs are baked beside it, so
no task waits on another's files), written to a staging folder beside the output — which every
worker must see: a shared file system on a cluster — and moved in only when every brick is
there. A worker that dies takes its tasks with it; the scheduler runs them again elsewhere
(``retries`` more times for a task that fails itself). The volumes go one after another: a
volume's bricks need to know which earlier volumes hold occupying voxels.

A render sends tiles: each worker bakes the scene and builds the integrator's caches once, on
its first tile, then keeps them for its next ones; the client assembles the tiles' linear
radiance and writes the image as ``worldgen render`` does — the same bytes (each pixel's random
streams follow its place in the whole image; the EXR's capture date is the scene's).

A simulation steps in sequence, so ``worldgen simulate`` runs it; ``render_frames`` then renders
its frames from their files (frame_NNNN.vdb, rain_NNNN.ply), a task each, into the bytes
``simulate --render`` writes.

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


def _render_tile(text, file, window, width, height, spp, integrator, seed, aovs):
    """One task: the pixels of `window`; the worker bakes and prepares the scene once for all its windows."""
    scene = _scene_on_worker(text, file)
    return _worldgen._render_window(scene, tuple(window), width, height, spp, integrator, seed, list(aovs))


def release_prepared() -> bool:
    """Frees the render this process prepared (run on every worker: ``client.run(release_prepared)``)."""
    return _worldgen._release_render_session()


def render(scene: Scene, image, client, *, tile: int = 64, width: int | None = None, height: int | None = None,
           spp: int | None = None, integrator: str | None = None, seed: int | None = None, aovs=(), retries: int = 2,
           keep_prepared: bool = False, progress=None, log=print) -> dict:
    """Renders `scene` in tiles of `tile` × `tile` pixels on `client`'s cluster and writes IMAGE
    (.png or .exr, and IMAGE_<aov>.exr) as `worldgen render` does: byte for byte the same files,
    each pixel's samples following its place in the whole image. Every worker bakes the scene
    and builds the integrator's caches once (its first tile) and keeps them for its next
    tiles, and frees them at the end unless `keep_prepared` (for another render of the same scene
    and options, an image in another format say). A fixed number of samples (render.spp or
    `spp`): a time limit cannot be split. progress(done, total) after each tile. Returns a report: tiles, samples, rays, seconds and
    the dashboard link."""
    import numpy as np

    t0 = time.monotonic()
    if not isinstance(tile, int) or not 8 <= tile <= 4096:
        raise _worldgen.InputError(f"tile: must be a whole number of pixels in [8, 4096], got {tile!r}")
    aovs = list(aovs)
    # the options are checked here, before any task: the same errors as `worldgen render`
    w, h, _, time_limit = _worldgen._check_render_options(scene, str(image), width, height, spp, integrator, aovs)
    if time_limit > 0 and spp is None:
        raise _worldgen.InputError(f"{scene.file}: render.time: a render in tiles takes a fixed number of samples "
                                   "(render.spp or spp=), not a time limit, so that its tiles assemble into one image")
    text, file = scene.text, str(scene.file)
    dashboard = getattr(client, "dashboard_link", None)
    if log and dashboard:
        log(f"worldgen.dask: Dask dashboard at {dashboard}")
    windows = [(x, y, min(x + tile, w), min(y + tile, h)) for y in range(0, h, tile) for x in range(0, w, tile)]
    key = uuid.uuid4().hex[:12]
    futures = [client.submit(_render_tile, text, file, win, width, height, spp, integrator, seed, tuple(aovs),
                             key=f"worldgen-tile-{win[0]}-{win[1]}-{key}", retries=retries, pure=False) for win in windows]
    rgb = np.zeros((h, w, 3), dtype=np.float32)
    depth = np.zeros((h, w), dtype=np.float32) if "depth" in aovs else None
    trans = np.zeros((h, w), dtype=np.float32) if "transmittance" in aovs else None
    from dask.distributed import as_completed

    done, rays, spp_done, prepare = 0, 0, None, 0.0
    try:
        for future in as_completed(futures):
            r = future.result()
            x0, y0, x1, y1 = r["window"]
            rgb[y0:y1, x0:x1] = r["rgb"]
            if depth is not None:
                depth[y0:y1, x0:x1] = r["depth"]
            if trans is not None:
                trans[y0:y1, x0:x1] = r["transmittance"]
            rays += r["rays"]
            prepare = max(prepare, r["prepare_seconds"])
            spp_done = r["spp"]
            done += 1
            if progress:
                progress(done, len(windows))
    finally:
        if not keep_prepared:
            client.run(release_prepared)
    written = _worldgen._write_render_outputs(scene, str(image), rgb, depth, trans, spp_done or 0)
    report = {"scene": file, "image": str(image), "width": w, "height": h, "tiles": len(windows), "tile": tile, "spp": spp_done,
              "rays": rays, "prepare_seconds": prepare, "files": written["files"], "exposure_ev": written["exposure_ev"],
              "dashboard": dashboard, "seconds": time.monotonic() - t0}
    if log:
        log(f"rendered {w} × {h} in {len(windows)} tiles, {spp_done} spp, {rays} rays in {report['seconds']:.2f} s")
    return report


def _render_frame(text, file, folder, frame, width, height, spp):
    """One task: frame `frame` of the simulation in `folder` to its frame_NNNN.png."""
    scene = _scene_on_worker(text, file)
    return _worldgen.render_frame(scene, folder, frame, width=width, height=height, spp=spp)


def render_frames(scene: Scene, sim_dir, client, *, frames=None, every: int = 1, width: int | None = None,
                  height: int | None = None, spp: int | None = None, retries: int = 2, progress=None, log=print) -> dict:
    """Renders the frames of a simulation `worldgen simulate` wrote into SIM_DIR — each frame a
    task, every frame_NNNN.vdb found (or those in `frames`), every `every`-th — to
    SIM_DIR/frame_NNNN.png on `client`'s cluster (a folder every worker sees): the bytes
    `worldgen simulate --render` writes for them, each file written atomically by its worker.
    The simulation itself is sequential; its frames' renders are not. progress(done, total)
    after each frame. Returns a report: the frames, their images and the seconds."""
    t0 = time.monotonic()
    folder = pathlib.Path(sim_dir).resolve()
    if not isinstance(every, int) or every < 1:
        raise _worldgen.InputError(f"every: must be a whole number >= 1, got {every!r}")
    found = sorted(int(p.stem[len("frame_"):]) for p in folder.glob("frame_[0-9][0-9][0-9][0-9]*.vdb") if p.stem[len("frame_"):].isdigit())
    if frames is None:
        frames = [f for f in found if f % every == 0]
    else:
        frames = [int(f) for f in frames]
        missing = [f for f in frames if f not in found]
        if missing:
            raise _worldgen.InputError(f"{folder}: no frame_NNNN.vdb for frames {missing} (`worldgen simulate` writes them)")
    if not frames:
        raise _worldgen.InputError(f"{folder}: no frame_NNNN.vdb to render (`worldgen simulate --out {folder}` writes them)")
    text, file = scene.text, str(scene.file)
    dashboard = getattr(client, "dashboard_link", None)
    if log and dashboard:
        log(f"worldgen.dask: Dask dashboard at {dashboard}")
    key = uuid.uuid4().hex[:12]
    futures = [client.submit(_render_frame, text, file, str(folder), f, width, height, spp, key=f"worldgen-frame-{f}-{key}",
                             retries=retries, pure=False) for f in frames]
    from dask.distributed import as_completed

    images, done = [], 0
    for future in as_completed(futures):
        images.append(future.result()["image"])
        done += 1
        if progress:
            progress(done, len(frames))
    report = {"dir": str(folder), "frames": frames, "images": sorted(images), "dashboard": dashboard, "seconds": time.monotonic() - t0}
    if log:
        log(f"rendered {len(frames)} frames of {folder} in {report['seconds']:.2f} s")
    return report


def _cluster(a):
    from dask.distributed import Client, LocalCluster

    if a.scheduler:
        return Client(a.scheduler), None
    cluster = LocalCluster(n_workers=a.workers, threads_per_worker=a.threads_per_worker, processes=True, dashboard_address=":0")
    return Client(cluster), cluster


def main(argv=None) -> int:
    """`worldgen-dask build SCENE --out DIR` / `render SCENE -o IMAGE` / `frames SCENE --dir DIR`,
    on a local cluster or `--scheduler ADDRESS`."""
    import argparse

    ap = argparse.ArgumentParser(prog="worldgen-dask", description="Bricked builds and tiled renders on a Dask cluster (worldgen.dask)")
    sub = ap.add_subparsers(dest="verb", required=True)

    def cluster_args(p):
        p.add_argument("scene", help="scene file (TOML)")
        p.add_argument("--scheduler", help="a running Dask scheduler's address (tcp://host:8786); default: a local cluster")
        p.add_argument("--workers", type=int, default=os.cpu_count(), help="local cluster: worker processes (default: the cores)")
        p.add_argument("--threads-per-worker", type=int, default=1, help="local cluster: threads per worker process")

    b = sub.add_parser("build", help="bake every volume brick by brick on the cluster into DIR/<name>/, as `worldgen build --bricks always`")
    cluster_args(b)
    b.add_argument("--out", required=True, help="output folder (created if missing; a shared file system for a remote cluster)")
    b.add_argument("--up-axis", choices=["y", "z"], help="up axis of the written files (overrides export.up_axis)")
    b.add_argument("--nanovdb", action="store_true", default=None, help="also write a .nvdb per brick")
    r = sub.add_parser("render", help="render the scene in tiles on the cluster, the same bytes as `worldgen render`")
    cluster_args(r)
    r.add_argument("-o", "--output", required=True, help="image: .png (sRGB) or .exr (linear), written here by the client")
    r.add_argument("--tile", type=int, default=64, help="tile edge in pixels, [8, 4096] (default 64)")
    r.add_argument("--width", type=int, help="overrides camera.width")
    r.add_argument("--height", type=int, help="overrides camera.height")
    r.add_argument("--spp", type=int, help="samples per pixel (overrides render.spp; a time limit cannot be split into tiles)")
    r.add_argument("--integrator", choices=["raycast", "volpath"], help="overrides render.integrator")
    r.add_argument("--seed", type=int, help="overrides world.seed for the sampler")
    r.add_argument("--aov", action="append", default=[], choices=["depth", "transmittance"], help="also write IMAGE_<aov>.exr")
    f = sub.add_parser("frames", help="render the frames `worldgen simulate` wrote into DIR, one task per frame, as `simulate --render`")
    cluster_args(f)
    f.add_argument("--dir", required=True, help="the simulation's output folder (frame_NNNN.vdb); the images go beside them")
    f.add_argument("--every", type=int, default=1, help="frames 0, n, 2n ... only (as simulate's render_every)")
    f.add_argument("--width", type=int, help="overrides camera.width")
    f.add_argument("--height", type=int, help="overrides camera.height")
    f.add_argument("--spp", type=int, help="overrides render.spp")
    a = ap.parse_args(argv)
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("worldgen-dask: needs dask.distributed (pip install distributed)", flush=True)
        return 2
    import worldgen

    try:
        scene = worldgen.Scene.load(a.scene)
    except worldgen.InputError as e:
        print(f"worldgen-dask: error: {e}", flush=True)
        return 2
    client, cluster = _cluster(a)
    try:
        if a.verb == "build":
            rep = build(scene, a.out, client, up_axis=a.up_axis, nanovdb=a.nanovdb)
        elif a.verb == "frames":
            rep = render_frames(scene, a.dir, client, every=a.every, width=a.width, height=a.height, spp=a.spp)
        else:
            rep = render(scene, a.output, client, tile=a.tile, width=a.width, height=a.height, spp=a.spp, integrator=a.integrator,
                         seed=a.seed, aovs=a.aov)
    except worldgen.InputError as e:
        print(f"worldgen-dask: error: {e}", flush=True)
        return 2
    finally:
        client.close()
        if cluster:
            cluster.close()
    if a.verb == "build":
        voxels = sum(v["active_voxels"] for v in rep["volumes"])
        print(f"built {len(rep['volumes'])} volumes ({voxels} active voxels) into {a.out} in {rep['seconds']:.2f} s", flush=True)
    elif a.verb == "frames":
        print(f"rendered {len(rep['frames'])} frames into {rep['dir']} in {rep['seconds']:.2f} s", flush=True)
    else:
        print(f"wrote {', '.join(rep['files'])} ({rep['width']} × {rep['height']}, {rep['spp']} spp, {rep['tiles']} tiles) "
              f"in {rep['seconds']:.2f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
