"""A numpy round trip: fractal noise evaluated over a numpy grid, the same noise baked into a
cloud deck by the library, the deck written as a .vdb and read back with OpenVDB's own Python
module; the voxels agree with the in-memory crop exactly. Run:
.venv/bin/python examples/numpy_roundtrip.py [--out out/examples/roundtrip]"""
import argparse
import pathlib

import numpy as np

import worldgen

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "examples" / "roundtrip")
    a = ap.parse_args()

    # 1. noise over numpy: one call per array, float32
    fbm = worldgen.noise.FractalParams()
    fbm.octaves, fbm.H, fbm.frequency = 5, 0.5, 1.0 / 400.0
    xs = np.arange(64, dtype=np.float32) * 25.0
    x, z = np.meshgrid(xs, xs, indexing="xy")
    v = worldgen.noise.fractal3(fbm, x, np.full_like(x, 500.0), z, seed=9)
    print(f"fBm over a 64 × 64 grid: mean {v.mean():+.3f}, std {v.std():.3f}")

    # 2. the library bakes a deck of that fBm; write it, read it back both ways
    doc = {"world": {"seed": 9},
           "volume": [{"name": "deck", "kind": "cloud_layer", "min": [0.0, 300.0, 0.0], "max": [1600.0, 700.0, 1600.0],
                       "voxel_size": 25.0, "lower": 100.0, "upper": 100.0, "coverage": 0.1, "density": 1.0,
                       "fbm": {"octaves": 5, "H": 0.5, "frequency": 1.0 / 400.0}}]}
    scene = worldgen.Scene.from_dict(doc)
    report = worldgen.build(scene, a.out)
    crop = worldgen.bake(scene).dense("deck")
    print(f"baked {report['volumes'][0]['active_voxels']} voxels; crop {crop['density'].shape} over {crop['bounds']}")
    try:
        import pyopenvdb as vdb
    except ImportError:
        print("pyopenvdb not installed: the file comparison is skipped")
        return
    grid = vdb.read(str(a.out / "deck.vdb"), "density")
    nz, ny, nx = crop["density"].shape
    arr = np.zeros((nx, ny, nz), dtype=np.float32)
    grid.copyToArray(arr, ijk=(0, 0, 0))
    same = np.array_equal(arr.transpose(2, 1, 0), crop["density"])
    print(f"OpenVDB reads the file: {'identical' if same else 'DIFFERENT'} voxels ({np.count_nonzero(arr)} non-zero)")
    if not same:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
