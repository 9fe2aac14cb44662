#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine (as root): install what is missing, build, bake
# the built-in default scene into out/default/ (one .vdb per volume, the valley's mesh, a
# JSON report), render a preview with the paper's hybrid ray tracer to out/default.png (about
# 30 s on 2 cores), then refine the physically based render (multiple scattering) for a minute
# into out/default-volpath.png (written every 5 s while it refines).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
bash scripts/build.sh
bash scripts/install-python.sh
mkdir -p out
./build/apps/cli/worldgen build scenes/default.toml --out out/default --report out/default-report.json
for f in out/default/*.vdb; do ./build/apps/cli/worldgen info "$f"; done
./build/apps/cli/worldgen render scenes/default.toml -o out/default.png --report out/default-render.json
./build/apps/cli/worldgen render scenes/default.toml -o out/default-volpath.png --integrator volpath --time 60 \
  --report out/default-volpath.json
