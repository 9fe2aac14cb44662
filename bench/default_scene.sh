#!/usr/bin/env bash
# The default scene's build: wall time and peak resident memory, median of three runs.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for run in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$out/time.$run" ./build/apps/cli/worldgen build scenes/default.toml --out "$out/o$run" >/dev/null 2>&1
done
sort -n "$out"/time.* | sed -n 2p | awk '{printf "default scene build: %.2f s wall (median of 3), %.0f MiB peak RSS\n", $1, $2 / 1024}'
