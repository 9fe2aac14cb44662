#!/usr/bin/env bash
# Every benchmark figure of the issue notes, in one run on this machine: noise beside libnoise
# and FastNoiseLite, bake throughput per volume kind, the default scene's build time and peak
# memory. Needs scripts/build.sh done and `.venv/bin/pip install pyfastnoiselite`.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "== noise (Google Benchmark; items_per_second = samples/s)"
./build/bench/wg_bench_noise --benchmark_min_time=0.5 2>/dev/null | grep BM_
echo "== FastNoiseLite, same grid"
.venv/bin/python bench/noise_peers.py
echo "== bake (items_per_second = lattice voxels/s)"
./build/bench/wg_bench_bake --benchmark_min_time=0.5 2>/dev/null | grep BM_
echo "== default scene: worldgen build (wall seconds, peak resident memory)"
bash bench/default_scene.sh
echo "== the default scene refined: in memory, in bricks (x4: 4.6 G active voxels, ~4 min), on a Dask LocalCluster"
python3 bench/scale_build.py --refine 1 2 --bricks never
python3 bench/scale_build.py --refine 1 2 --bricks always
python3 bench/scale_build.py --refine 4 --budget-mib 8000
.venv/bin/python bench/dask_build.py
echo "== tiled renders on a Dask LocalCluster against one process (the default scene, 640 x 360)"
.venv/bin/python bench/dask_render.py --spp 16
.venv/bin/python bench/dask_render.py --spp 64
echo "== weather model step (items_per_second = cell updates/s; s_per_sim_minute at a 5 s step)"
./build/bench/wg_bench_sim --benchmark_min_time=2 2>/dev/null | grep BM_
echo "== worldgen simulate: the front scene at 500 m and at 250 m cells (the valley target)"
.venv/bin/python bench/simulate_front.py
echo "== default scene render"; bash bench/render_default.sh
echo "== volpath against Mitsuba 3 on the benchmark cumulus (time to equal error; ~15 min)"
.venv/bin/python bench/volpath_vs_mitsuba.py
