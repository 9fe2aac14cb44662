"""A render loop: a camera orbiting a cloud, each frame rendered to numpy with a progress bar
and Ctrl-C stopping cleanly, tone-mapped and written as numbered PNGs. Run:
.venv/bin/python examples/render_loop.py [--frames 8] [--size 128] [--out out/examples/orbit]"""
import argparse
import math
import pathlib
import sys

import numpy as np

import worldgen

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "examples" / "orbit")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    import OpenImageIO as oiio

    doc = {
        "camera": {"look_at": [0.0, 600.0, 0.0], "fov": 45.0, "width": a.size, "height": a.size * 9 // 16},
        "render": {"spp": a.spp},
        "sky": {"model": "physical"},
        "light": [{"kind": "sun", "direction": [0.4, 0.5, -0.6]}],
        "material": [{"name": "cloud", "sigma_s": 0.05, "sigma_a": 0.0005, "phase_g": 0.85},
                     {"name": "ground", "color": [0.15, 0.17, 0.1]}],
        "object": [{"shape": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0], "material": "ground"}],
        "volume": [{"name": "puff", "kind": "cumulus", "min": [-700.0, 300.0, -700.0], "max": [700.0, 1000.0, 700.0],
                    "voxel_size": 20.0, "blob_count": 25, "radius": [80.0, 200.0], "base_height": 350.0, "material": "cloud"}],
    }
    try:
        for f in range(a.frames):
            angle = 2.0 * math.pi * f / a.frames
            doc["camera"]["position"] = [2500.0 * math.sin(angle), 700.0, -2500.0 * math.cos(angle)]
            scene = worldgen.Scene.from_dict(doc)

            def bar(stage, fraction, f=f):
                print(f"\rframe {f + 1}/{a.frames} {stage:<16} {'#' * int(fraction * 20):<20}", end="", flush=True)

            img = worldgen.render(scene, progress=bar)
            # exposure and gamma for display (the EXR path keeps radiance)
            srgb = np.clip(img / max(np.percentile(img, 99), 1e-6), 0.0, 1.0) ** (1 / 2.2)
            path = a.out / f"frame_{f:04d}.png"
            buf = oiio.ImageBuf(oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.UINT8))
            buf.set_pixels(oiio.ROI(), (srgb * 255 + 0.5).astype(np.uint8))
            buf.write(str(path))
        print(f"\nwrote {a.frames} frames to {a.out}")
    except KeyboardInterrupt:
        print("\nstopped; the frames written so far stay")
        sys.exit(130)


if __name__ == "__main__":
    main()
