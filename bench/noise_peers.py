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
