#!/usr/bin/env python3
"""FastNoiseLite (PyPI pyfastnoiselite) over the same 64³ grid as bench/noise_bench.cpp:
Perlin 3D and 6-octave fBm, samples per second on one thread (its gen_from_coords loop is
C++ inside; numpy only hands it the coordinates). Prints one line per figure."""
import time

import numpy as np
from pyfastnoiselite.pyfastnoiselite import FastNoiseLite, FractalType, NoiseType

n = 64
i, j, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
# FastNoiseLite multiplies coordinates by its frequency: give it 1 and the same points
coords = np.stack([0.137 * i + 0.01, 0.137 * j + 0.02, 0.137 * k + 0.03]).reshape(3, -1).astype(np.float32)


def rate(noise, repeats=5):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        noise.gen_from_coords(coords)
        best = min(best, time.perf_counter() - t0)
    return coords.shape[1] / best


perlin = FastNoiseLite(seed=1)
perlin.noise_type = NoiseType.NoiseType_Perlin
perlin.frequency = 1.0
print(f"FastNoiseLite Perlin3D   threads:1  {rate(perlin) / 1e6:8.2f} M samples/s")
fbm = FastNoiseLite(seed=1)
fbm.noise_type = NoiseType.NoiseType_Perlin
fbm.frequency = 1.0
fbm.fractal_type = FractalType.FractalType_FBm
fbm.fractal_octaves = 6
print(f"FastNoiseLite fBm6       threads:1  {rate(fbm, 3) / 1e6:8.2f} M samples/s")

# FastNoise2's GenUniformGrid3D work (bench/noise_bench.cpp's BM_Grid*): a 256³ uniform grid
# at frequency 0.03, one z-slab of coordinates per call (FastNoiseLite has no grid call)
g = 256
jj, ii = np.meshgrid(np.arange(g, dtype=np.float32), np.arange(g, dtype=np.float32), indexing="ij")


def grid_rate(noise):
    t0 = time.perf_counter()
    for k in range(g):
        noise.gen_from_coords(np.stack([ii.ravel(), jj.ravel(), np.full(g * g, k, np.float32)]))
    return g ** 3 / (time.perf_counter() - t0)


for name, n in (("Perlin3D", perlin), ("fBm6", fbm)):
    n.frequency = 0.03
    print(f"FastNoiseLite grid256 {name:<8} threads:1  {grid_rate(n) / 1e6:8.2f} M samples/s")
