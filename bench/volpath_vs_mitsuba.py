"""volpath against Mitsuba 3 on the issue's cumulus: time to equal error (not a test).

    .venv/bin/python bench/volpath_vs_mitsuba.py [--threads 2] [--reference-spp 4096] [--quick]

Scene: a 256 × 256 view of one cumulus of our model on a 128³ grid (1 m box, nearest
voxels), σ_t 12 /m per unit density, albedo 0.99, HG g 0.85, a sun, a uniform sky and a
diffuse ground. Both renderers run at a series of sample counts on the same number of
threads, in one run; each image's relative RMSE, sqrt(mean((x − ref)²)) / mean(ref) over the
RGB pixels, is taken against a high-sample Mitsuba reference (and, as a check, ours against
our own high-sample image). The figure of merit is the time each needs to reach Mitsuba's
error at 256 spp, interpolated on the log–log error/time curve: our time over Mitsuba's.
Times are render times: ours the integrator's (majorants + sampling, from --report), Mitsuba's
mi.render after a warm-up render (JIT kernels compiled and cached). Also printed: where our
time goes (tracking steps per camera ray, null-collision share, rays/s).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "mitsuba"))
import harness  # noqa: E402

WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))

SCENE = """
[world]
seed = 2
memory_budget_mib = 4096
[camera]
position = [0.0, 0.75, -2.2]
look_at = [0.0, 0.6, 0.0]
fov = 35.0
width = 256
height = 256
[render]
max_depth = -1
[sky]
zenith = [0.45, 0.6, 0.9]
horizon = [0.45, 0.6, 0.9]
[[light]]
kind = "sun"
direction = [-0.6, 0.55, -0.45]
irradiance = [3.0, 3.0, 3.0]
[[material]]
name = "cloud"
sigma_s = 11.88
sigma_a = 0.12
phase_g = 0.85
[[material]]
name = "ground"
color = [0.3, 0.3, 0.3]
[[object]]
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "ground"
[[volume]]
name = "puff"
kind = "cumulus"
min = [-0.5, 0.1, -0.5]
max = [0.5, 1.1, 0.5]
voxel_size = 0.0078125
clouds = 1
blob_count = 60
radius = [0.1, 0.26]
flat_base = true
base_height = 0.2
noise_amplitude = 0.02
turbulence_amplitude = 0.015
noise_frequency = 12.0
B = 0.8
max_density = 1.0
k = 0.5
"""


def read_exr(path):
    import OpenImageIO as oiio
    return np.asarray(oiio.ImageBuf(str(path)).get_pixels(oiio.FLOAT), np.float64)[..., :3]


def rel_rmse(x, ref):
    return float(np.sqrt(np.mean((x - ref) ** 2)) / np.mean(ref))


def time_at(err_target, series):
    """Time at which a renderer's (time, err) series reaches err_target, log-log interpolated
    (extrapolated with the 1/sqrt(time) law beyond its ends)."""
    ts = np.array([t for t, _ in series]); es = np.array([e for _, e in series])
    order = np.argsort(ts); ts, es = ts[order], es[order]
    if err_target >= es[0]:
        return ts[0] * (es[0] / err_target) ** 2
    if err_target <= es[-1]:
        return ts[-1] * (es[-1] / err_target) ** 2
    for i in range(len(ts) - 1):
        if es[i] >= err_target >= es[i + 1]:
            f = (math.log(err_target) - math.log(es[i])) / (math.log(es[i + 1]) - math.log(es[i]))
            return math.exp(math.log(ts[i]) + f * (math.log(ts[i + 1]) - math.log(ts[i])))
    return float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--quick", action="store_true", help="smaller series and reference, for a smoke run")
    ap.add_argument("--variant", default=None)
    args = ap.parse_args()
    series_spp = [16, 32, 64, 128, 256] if not args.quick else [16, 64]
    ref_spp = args.reference_spp if not args.quick else 512

    work = pathlib.Path(tempfile.mkdtemp(prefix="wg_bench_"))
    scene = work / "cumulus.toml"
    scene.write_text(SCENE)
    subprocess.run([str(WORLDGEN), "build", str(scene), "--out", str(work / "out")], check=True, capture_output=True)
    import tomllib
    sc = tomllib.loads(SCENE)
    v = sc["volume"][0]
    dims = tuple(int(round((b - a) / v["voxel_size"])) for a, b in zip(v["min"], v["max"]))
    grid = harness.read_density_vdb(work / "out" / "puff.vdb", extent="lattice", dims=dims)
    cam = sc["camera"]
    desc = {"camera": {"position": cam["position"], "look_at": cam["look_at"], "up": [0, 1, 0], "fov": cam["fov"],
                       "width": cam["width"], "height": cam["height"]},
            "sun": {"direction": sc["light"][0]["direction"], "irradiance": sc["light"][0]["irradiance"]},
            "sky": sc["sky"]["zenith"], "ground": {"y": 0.0, "albedo": [0.3, 0.3, 0.3]},
            "media": [{"density": grid["density"], "origin": grid["origin"], "voxel": grid["voxel"], "sigma_t": 12.0,
                       "albedo": 0.99, "g": 0.85, "filter": "nearest"}]}
    variant = args.variant or harness.default_variant()
    print(f"machine: {os.cpu_count()} cores; {args.threads} threads each; Mitsuba {variant}; grid {dims}; "
          f"active density voxels {int((grid['density'] > 0).sum())}")

    def mitsuba(spp, seed):
        t0 = time.perf_counter()
        img = harness.render(desc, spp=spp, max_depth=-1, seed=seed, variant=variant, threads=args.threads)
        return time.perf_counter() - t0, np.asarray(img, np.float64)

    def ours(spp, seed):
        img, rep = work / f"o_{spp}_{seed}.exr", work / f"o_{spp}_{seed}.json"
        subprocess.run([str(WORLDGEN), "render", str(scene), "-o", str(img), "--integrator", "volpath", "--spp", str(spp),
                        "--seed", str(seed), "--threads", str(args.threads), "--report", str(rep)], check=True, capture_output=True)
        r = json.loads(rep.read_text())
        return r["render_seconds"], read_exr(img), r

    mitsuba(16, 99)  # warm-up: compile and cache the JIT kernels
    t_ref, ref = mitsuba(ref_spp, 12345)
    print(f"Mitsuba reference: {ref_spp} spp in {t_ref:.1f} s")
    t_oref, oref, _ = ours(ref_spp, 54321)
    print(f"our reference: {ref_spp} spp in {t_oref:.1f} s; relative RMSE of ours against Mitsuba's reference "
          f"{rel_rmse(oref, ref):.4f}, image mean ratio {oref.mean() / ref.mean():.4f}")

    ms, os_ = [], []
    print(f"{'spp':>6} {'Mitsuba s':>10} {'rel RMSE':>9} {'ours s':>8} {'rel RMSE':>9} {'(vs ours)':>9}")
    last = None
    for spp in series_spp:
        tm, im = mitsuba(spp, spp)
        to, io, rep = ours(spp, spp)
        ms.append((tm, rel_rmse(im, ref)))
        os_.append((to, rel_rmse(io, ref)))
        last = rep
        print(f"{spp:>6} {tm:>10.2f} {ms[-1][1]:>9.4f} {to:>8.2f} {os_[-1][1]:>9.4f} {rel_rmse(io, oref):>9.4f}")
    target = ms[-1][1]
    t_m, t_o = ms[-1][0], time_at(target, os_)
    print(f"Mitsuba's error at {series_spp[-1]} spp: {target:.4f} in {t_m:.2f} s; ours reaches it in {t_o:.2f} s: "
          f"time-to-equal-error ratio {t_o / t_m:.3f} (target <= 0.5)")
    cam_rays = last["camera_rays"]
    print(f"our last render: {last['rays_per_second'] / 1e6:.2f} M rays/s, {last['tracking_steps'] / cam_rays:.1f} tracking steps "
          f"and {last['scatter_events'] / cam_rays:.2f} scattering events per camera ray, "
          f"majorant tightness (mean σ_t/σ̄ at tentative collisions) {last['majorant_tightness']:.3f}, "
          f"{last['majorant_segments'] / cam_rays:.1f} majorant segments per camera ray")


if __name__ == "__main__":
    main()
