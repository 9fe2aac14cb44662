"""The default scene's build as its voxels are refined: active voxels, wall time, active voxels
per second per core, peak resident memory and the baked grids' bytes per active voxel, from
`worldgen build --report` and the kernel's peak RSS (/usr/bin/time). Refinement f divides every
volume's voxel_size by f (f = 2: 8× the voxels). Needs scripts/build.sh done.

    python3 bench/scale_build.py [--refine 1 2] [--threads N] [--budget-mib M] [--bricks auto|always|never]
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))


def scene_copy(tmp, refine, budget):
    text = (ROOT / "scenes" / "default.toml").read_text()
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if key == "heightmap":
            path = line.split("=", 1)[1].split("#")[0].strip().strip('"')
            line = f'heightmap = "{(ROOT / "scenes" / path).resolve()}"'
        elif key == "voxel_size":
            value = float(line.split("=", 1)[1].split("#")[0])
            line = f"voxel_size = {value / refine!r}"
        elif key == "memory_budget_mib":
            line = f"memory_budget_mib = {budget}"
        lines.append(line)
    path = pathlib.Path(tmp) / f"default_x{refine:g}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def run(refine, threads, budget, bricks):
    with tempfile.TemporaryDirectory() as tmp:
        scene = scene_copy(tmp, refine, budget)
        report = pathlib.Path(tmp) / "report.json"
        timing = pathlib.Path(tmp) / "time.txt"
        cmd = ["/usr/bin/time", "-f", "%e %M", "-o", str(timing), str(WORLDGEN), "build", str(scene), "--out",
               str(pathlib.Path(tmp) / "out"), "--report", str(report)]
        if threads:
            cmd += ["--threads", str(threads)]
        cmd += ["--bricks", bricks]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print(f"refine {refine:g}: build failed ({p.returncode}): {p.stderr.strip()[-400:]}")
            return
        wall, peak_kib = timing.read_text().split()[-2:]
        r = json.loads(report.read_text())
        out_bytes = sum(f.stat().st_size for f in (pathlib.Path(tmp) / "out").rglob("*") if f.is_file())
    active = sum(v["active_voxels"] for v in r["volumes"])
    baked = sum(v["memory_bytes"] for v in r["volumes"])  # bricked: the largest brick of each
    bricks = sum(v.get("bricks", 0) for v in r["volumes"])
    leaf_voxels = 512 * sum(v["leaf_nodes"] for v in r["volumes"])
    bake_s = sum(v["seconds"] for v in r["volumes"])
    cores = threads or os.cpu_count()
    how = f"in {bricks} bricks" if bricks else f"in memory, baked grids {baked / active:.2f} B per active voxel"
    print(f"refine {refine:g}, budget {budget} MiB, {how}: {active / 1e6:.1f} M active voxels, "
          f"build {float(wall):.1f} s wall (volumes {bake_s:.1f} s), "
          f"{active / float(wall) / cores / 1e6:.2f} M active voxels/s per core ({cores} cores), "
          f"peak RSS {int(peak_kib) / 1024:.0f} MiB, files {out_bytes / 2**30:.2f} GiB ({out_bytes / active:.2f} B per active voxel), "
          f"{leaf_voxels / 1e6:.0f} M voxels in leaves", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--refine", type=float, nargs="+", default=[1, 2])
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--budget-mib", type=int, default=20000)
    ap.add_argument("--bricks", default="auto", choices=["auto", "always", "never"])
    a = ap.parse_args()
    if not WORLDGEN.exists():
        sys.exit(f"{WORLDGEN}: not built (scripts/build.sh)")
    print(f"machine: {os.cpu_count()} cores")
    for f in a.refine:
        run(f, a.threads, a.budget_mib, a.bricks)


if __name__ == "__main__":
    main()
