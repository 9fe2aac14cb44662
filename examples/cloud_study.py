"""A cloud study: one cumulus, its contour sharpness k swept, each evaluated over a numpy grid
(density statistics) and rendered small through the path tracer. Run:
.venv/bin/python examples/cloud_study.py [--size 96] [--spp 8] [--out out/examples]"""
import argparse
import pathlib

import numpy as np

import worldgen

ROOT = pathlib.Path(__file__).resolve().parents[1]


def scene(k, size, spp):
    return {
        "world": {"seed": 3},
        "camera": {"position": [0.0, 500.0, -2600.0], "look_at": [0.0, 550.0, 0.0], "fov": 40.0, "width": size, "height": size * 3 // 4},
        "render": {"integrator": "volpath", "spp": spp, "max_depth": -1},
        "sky": {"model": "physical", "turbidity": 2.5},
        "light": [{"kind": "sun", "direction": [0.3, 0.6, -0.7]}],
        "material": [{"name": "cloud", "sigma_s": 0.05, "sigma_a": 0.0005, "phase_g": 0.85}],
        "volume": [{"name": "puff", "kind": "cumulus", "min": [-800.0, 200.0, -800.0], "max": [800.0, 1100.0, 800.0],
                    "voxel_size": 16.0, "blob_count": 30, "radius": [80.0, 220.0], "base_height": 260.0,
                    "noise_amplitude": 25.0, "turbulence_amplitude": 20.0, "noise_frequency": 0.01, "k": k,
                    "material": "cloud"}],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--spp", type=int, default=8)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "examples")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    import OpenImageIO as oiio

    # the same blobs whatever k: the model's parameters from Python, its field over a grid
    p = worldgen.model.CumulusParams()
    p.box = ((-800.0, 200.0, -800.0), (800.0, 1100.0, 800.0))
    p.blob_count, p.radius_min, p.radius_max, p.seed = 30, 80.0, 220.0, 3
    x, y, z = np.meshgrid(np.linspace(-800, 800, 48), np.linspace(200, 1100, 27), np.linspace(-800, 800, 48), indexing="ij")
    for k in (0.5, 1.0, 2.0):
        p.k = k
        d = worldgen.model.Cumulus(p).density(x.ravel(), y.ravel(), z.ravel())
        print(f"k = {k}: {np.count_nonzero(d) / d.size:5.1%} of the box cloudy, mean density {d[d > 0].mean():.3f}")
        img = worldgen.render(worldgen.Scene.from_dict(scene(k, a.size, a.spp)))
        out = a.out / f"cloud_k{k:g}.exr"
        buf = oiio.ImageBuf(oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.FLOAT))
        buf.set_pixels(oiio.ROI(), img)
        buf.write(str(out))
        print(f"  wrote {out} (mean radiance {img.mean():.3f})")


if __name__ == "__main__":
    main()
