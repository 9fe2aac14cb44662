"""A terrain from a DEM: the default scene's valley at a coarse voxel size, baked in memory,
its surface height per column read back from the voxels, and a shaded relief written as a
PNG. Run: .venv/bin/python examples/terrain_from_dem.py [--voxel 120] [--out out/examples]"""
import argparse
import pathlib
import tomllib

import numpy as np

import worldgen

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--voxel", type=float, default=120.0, help="voxel size, m (the shipped scene uses 20)")
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "examples")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)

    doc = tomllib.loads((ROOT / "scenes" / "default.toml").read_text())
    valley = next(v for v in doc["volume"] if v["name"] == "valley")
    valley["voxel_size"] = a.voxel
    valley["heightmap"] = str(ROOT / "data" / "jacksboro_fault_dem.tif")
    doc["volume"] = [valley]  # the terrain alone
    scene = worldgen.Scene.from_dict(doc, file=str(ROOT / "scenes" / "default.toml"))

    world = worldgen.bake(scene, progress=lambda stage, f: print(f"\r{stage} {f:4.0%}", end="", flush=True))
    print()
    crop = world.dense("valley")
    (lo, hi), voxel = crop["bounds"], crop["voxel_size"]
    solid = crop["type"] != 0  # (z, y, x): any element but air
    # the surface: the top of the highest occupied voxel in each column
    top = np.where(solid.any(axis=1), solid.shape[1] - np.argmax(solid[:, ::-1, :], axis=1), 0)
    height = lo[1] + top * voxel
    print(f"valley: {crop['density'].shape[2]} × {crop['density'].shape[0]} columns of {voxel:g} m, "
          f"surface {height.min():.0f} … {height.max():.0f} m, {world.active_voxels('valley')} active voxels")

    # a shaded relief (light from the north-west), 8-bit, through OpenImageIO
    gz, gx = np.gradient(height, voxel)
    n = np.stack([-gx, np.ones_like(gx), -gz])
    n /= np.linalg.norm(n, axis=0)
    light = np.array([-0.5, 0.7, 0.5]) / np.linalg.norm([-0.5, 0.7, 0.5])
    shade = np.clip(np.tensordot(light, n, axes=1), 0.0, 1.0)[::-1]  # north (max z) at the top
    import OpenImageIO as oiio
    path = a.out / "terrain_relief.png"
    buf = oiio.ImageBuf(oiio.ImageSpec(shade.shape[1], shade.shape[0], 1, oiio.UINT8))
    buf.set_pixels(oiio.ROI(), (shade * 255 + 0.5).astype(np.uint8))
    buf.write(str(path))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
