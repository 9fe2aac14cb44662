#!/usr/bin/env bash
# The default scene at 640 × 360: raycast at 4 spp on 1 and 2 threads (seconds, rays per
# second, the share of the render threads' time spent marching volumes vs in Embree), and
# volpath at 16 and 64 spp on 2 threads (seconds; noise as the relative RMSE between two
# seeds, divided by √2, over the image); and raycast without the air, for what it costs.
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
print(f"raycast, threads {t}: {r['seconds']:.2f} s total ({r['bake_seconds']:.2f} bake, {r['light_cache_seconds']:.2f} light cache, "
      f"{r['render_seconds'] - r['light_cache_seconds']:.2f} render), {r['rays']} rays, "
      f"{r['rays'] / r['render_seconds'] / 1e3:.0f} k rays/s; of ray-casting time {100 * r['volume_march_seconds'] / march:.1f} % "
      f"volume marching, {100 * r['geometry_seconds'] / march:.1f} % Embree")
PY
done
# what the air costs raycast: the same render without the [atmosphere] table
sed -e "s|\.\./data/|$PWD/data/|" -e 's/^\[atmosphere\]/[atmosphere_off]/' -e '/^\[atmosphere_off\]/,/^$/d' scenes/default.toml > "$out/noair.toml"
./build/apps/cli/worldgen render "$out/noair.toml" -o "$out/n.png" --width 640 --height 360 --spp 4 --threads 2 \
  --report "$out/n.json" >/dev/null 2>&1
python3 - "$out/n.json" "$out/r2.json" <<'PY'
import json, sys
n, a = (json.load(open(p)) for p in sys.argv[1:3])
print(f"raycast, 2 threads, without the air: {n['seconds']:.2f} s total ({n['render_seconds'] - n['light_cache_seconds']:.2f} render), "
      f"with it {a['seconds']:.2f} s ({a['render_seconds'] - a['light_cache_seconds']:.2f} render): the air's single scattering "
      f"costs {a['render_seconds'] - a['light_cache_seconds'] - (n['render_seconds'] - n['light_cache_seconds']):.2f} s")
PY
for spp in 16 64; do
  for seed in 1 2; do
    ./build/apps/cli/worldgen render scenes/default.toml -o "$out/v$seed.exr" --integrator volpath --spp "$spp" --seed "$seed" \
      --threads 2 --report "$out/v$seed.json" >/dev/null 2>&1
  done
  .venv/bin/python - "$out" "$spp" <<'PY'
import json, sys, numpy as np, OpenImageIO as oiio
d, spp = sys.argv[1], sys.argv[2]
a, b = (np.asarray(oiio.ImageBuf(f"{d}/v{s}.exr").get_pixels(oiio.FLOAT), np.float64)[..., :3] for s in (1, 2))
r = json.load(open(f"{d}/v1.json"))
noise = np.sqrt(((a - b) ** 2).mean() / 2) / ((a + b) / 2).mean()
print(f"volpath, 2 threads, {spp} spp: {r['render_seconds']:.1f} s render ({r['seconds']:.1f} s with the bake), "
      f"{r['rays_per_second'] / 1e6:.2f} M rays/s, relative RMSE noise {noise:.3f}")
PY
done
