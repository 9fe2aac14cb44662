"""`worldgen simulate` on scenes/front.toml: seconds per simulated minute and cell updates per
second, at the scene's own resolution (500 m cells) and at the valley target's 250 m cells
(about 0.7 M cells; the target is one simulated hour in under a minute). Prints the figures
the issue notes record; the model's own phases (wind, projection, transport, physics) from
the run's --report. Needs scripts/build.sh done."""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))


def scene_copy(tmp, cell, duration, interval):
    text = (ROOT / "scenes" / "front.toml").read_text()
    doc = tomllib.loads(text)
    sim = doc["simulation"]
    # edit the [simulation] keys in the text (tomllib cannot write); the heightmap made absolute
    lines = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if line.startswith("heightmap"):
            line = f'heightmap = "{(ROOT / "scenes" / doc["volume"][0]["heightmap"]).resolve()}"'
        elif key == "cell_size":
            line = f"cell_size = {cell}"
        elif key == "duration":
            line = f"duration = {duration}"
        elif key == "output_interval":
            line = f"output_interval = {interval}"
        lines.append(line)
    path = pathlib.Path(tmp) / f"front_{int(cell)}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path, sim


def run(cell, duration, interval, threads):
    with tempfile.TemporaryDirectory() as tmp:
        scene, _ = scene_copy(tmp, cell, duration, interval)
        report = pathlib.Path(tmp) / "report.json"
        subprocess.run([str(WORLDGEN), "simulate", str(scene), "--out", str(pathlib.Path(tmp) / "out"), "--threads", str(threads),
                        "--report", str(report)], check=True, capture_output=True, text=True)
        r = json.loads(report.read_text())
        frames = sorted((pathlib.Path(tmp) / "out").glob("frame_*.json"))[1:]
        iters = [json.loads(f.read_text())["solver_iterations"]["mean"] for f in frames]
    cells = r["cells"]
    per_min = r["step_seconds"] / (r["simulated_seconds"] / 60.0)
    ph = r["phase_seconds"]
    total = sum(ph.values())
    print(f"front at {cell:g} m: {r['grid'][0]} x {r['grid'][1]} x {r['grid'][2]} = {cells} cells ({r['solid_cells']} solid), "
          f"{r['steps']} steps for {r['simulated_seconds']:g} s simulated, {threads} threads")
    print(f"  {per_min:.2f} s per simulated minute (steps only; {r['seconds']:.1f} s wall with setup and output), "
          f"{r['cell_updates_per_second'] / 1e6:.3f} M cell updates/s")
    # the transport and the moist physics run beside the projection with two threads or more
    # (summed over the threads that ran them), so the phases' sum exceeds the step time there
    print("  phases, ms per step: " + ", ".join(f"{k} {v / r['steps'] * 1e3:.0f}" for k, v in ph.items()) +
          f" (sum {total / r['steps'] * 1e3:.0f}, step {r['step_seconds'] / r['steps'] * 1e3:.0f}: the transport and physics run beside the projection)")
    print(f"  pressure solver: {sum(iters) / max(len(iters), 1):.1f} iterations a step")
    print(f"  one simulated hour: {per_min * 60:.0f} s (target < 60 s at 250 m); max water drift {r['max_water_drift']:.1e}")
    return per_min


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--target-minutes", type=float, default=60.0,
                    help="simulated minutes at 250 m cells (the target is a whole hour: its winds, and so its steps, grow as the front develops)")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores")
    run(500.0, 1800.0, 300.0, a.threads)
    run(250.0, a.target_minutes * 60.0, 60.0, a.threads)


if __name__ == "__main__":
    sys.exit(main())
