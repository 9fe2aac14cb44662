#!/usr/bin/env bash
# The default scene at 640 × 360, 4 spp, raycast, on 1 and 2 threads: seconds, rays per
# second, and the share of the render threads' time spent marching volumes vs in Embree.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for t in 1 2; do
  ./build/apps/cli/worldgen render scenes/default.toml -o "$out/d.png" --width 640 --height 360 --spp 4 \
    --threads "$t" --report "$out/r$t.json" >/dev/null 2>&1
  python3 - "$out/r$t.json" "$t" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
t = int(sys.argv[2])
march = r["volume_march_seconds"] + r["geometry_seconds"]
print(f"threads {t}: {r['seconds']:.2f} s total ({r['bake_seconds']:.2f} bake, {r['light_cache_seconds']:.2f} light cache, "
      f"{r['render_seconds'] - r['light_cache_seconds']:.2f} render), {r['rays']} rays, "
      f"{r['rays'] / r['render_seconds'] / 1e3:.0f} k rays/s; of ray-casting time {100 * r['volume_march_seconds'] / march:.1f} % "
      f"volume marching, {100 * r['geometry_seconds'] / march:.1f} % Embree")
PY
done
