#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine (as root): install what is missing, build, bake
# the built-in default scene into out/default/ (one .vdb per volume, the valley's mesh, a
# JSON report) and render it to out/default.png with the paper's hybrid ray tracer.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
bash scripts/build.sh
mkdir -p out
./build/apps/cli/worldgen build scenes/default.toml --out out/default --report out/default-report.json
for f in out/default/*.vdb; do ./build/apps/cli/worldgen info "$f"; done
./build/apps/cli/worldgen render scenes/default.toml -o out/default.png --report out/default-render.json
