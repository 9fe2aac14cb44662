"""Times harness.render on a dense scattering cloud (not a test; run by hand).

    .venv/bin/python tests/mitsuba/time_render.py [--variant llvm_ad_rgb] [--threads 2]

Scene: a 10 m cube of density 1, sigma_t 1/m (optical depth 10 across), albedo 0.99, g 0.3,
nearest filter, over a ground, under a sun and a sky; 64×48, 64 spp, max_depth −1. Prints
the first call (JIT compilation, unless drjit's kernel cache on disk already holds the
kernels) and the second call (same scene rebuilt: kernels come from the in-memory cache).
"""
import argparse
import sys
import time
import pathlib

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import harness  # noqa: E402


def cloud_scene(width=64, height=48):
    return {
        "camera": {"position": [0.0, 6.0, -25.0], "look_at": [0.0, 5.0, 0.0], "up": [0, 1, 0], "fov": 40.0,
                   "width": width, "height": height},
        "sun": {"direction": [0.4, 0.8, -0.3], "irradiance": [3.0, 2.9, 2.7]},
        "sky": [0.2, 0.3, 0.6],
        "ground": {"y": 0.0, "albedo": [0.3, 0.3, 0.3]},
        "media": [{"density": np.ones((20, 20, 20), np.float32), "origin": [-5.0, 0.5, -5.0], "voxel": 0.5,
                   "sigma_t": 1.0, "albedo": 0.99, "g": 0.3, "filter": "nearest"}],
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--variant", default=None)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--spp", type=int, default=64)
    args = ap.parse_args()
    desc = cloud_scene()
    for call in ("first", "second"):
        t = time.perf_counter()
        img = harness.render(desc, spp=args.spp, max_depth=-1, seed=0 if call == "first" else 1,
                             variant=args.variant, threads=args.threads)
        dt = time.perf_counter() - t
        print(f"{call} call: {dt:.2f} s ({harness.default_variant() if args.variant is None else args.variant}, "
              f"{img.shape[1]}x{img.shape[0]}, {args.spp} spp, mean {img.mean(axis=(0, 1)).round(4).tolist()})")


if __name__ == "__main__":
    main()
