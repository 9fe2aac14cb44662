"""Remakes the README's weather contact sheets: runs `worldgen simulate --render` on
scenes/front.toml and scenes/orographic.toml into out/readme-<scene>/, then writes
docs/images/<scene>_sheet.png (four frames side by side) and docs/images/<scene>_rain.png
(the precipitation map, mm, white at 0 to blue at its largest value, on a square-root scale).
About 15 minutes on 2 cores; name scenes as arguments to remake only those, and pass
--compose-only to remake the images from the frames already in out/. Needs scripts/build.sh done."""
import os
import pathlib
import subprocess

import numpy as np
import OpenImageIO as oiio

ROOT = pathlib.Path(__file__).resolve().parents[1]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))
RUNS = {"front": 4, "orographic": 8}  # render every n-th frame: 0, n, 2n, 3n


def write_png(path, rgb):
    buf = oiio.ImageBuf(oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, rgb.shape[1], 0, rgb.shape[0], 0, 1, 0, 3), np.ascontiguousarray(rgb, dtype=np.uint8))
    buf.write(str(path))


def frame(path):
    """A rendered frame at three quarters of its size (box-filtered: less noise, a lighter file)."""
    small = oiio.ImageBufAlgo.resize(oiio.ImageBuf(str(path)), roi=oiio.ROI(0, 240, 0, 135, 0, 1, 0, 3))
    return small.get_pixels(oiio.UINT8)[:, :, :3]


def main():
    import sys
    images = ROOT / "docs" / "images"
    compose_only = "--compose-only" in sys.argv
    names = [a for a in sys.argv[1:] if not a.startswith("--")]
    for name, every in RUNS.items():
        if names and name not in names:
            continue
        out = ROOT / "out" / f"readme-{name}"
        if not compose_only:
            subprocess.run([str(WORLDGEN), "simulate", str(ROOT / "scenes" / f"{name}.toml"), "--out", str(out), "--restart", "--render",
                            "--render-every", str(every), "--width", "320", "--height", "180", "--spp", "64"], check=True)
        frames = [frame(out / f"frame_{i * every:04d}.png") for i in range(4)]
        write_png(images / f"{name}_sheet.png", np.concatenate(frames, axis=1))
        mm = oiio.ImageBuf(str(out / "precipitation.exr")).get_pixels(oiio.FLOAT)[:, :, 0]
        t = np.clip(mm / max(mm.max(), 1e-9), 0, 1) ** 0.5
        white, blue = np.array([255, 255, 255.0]), np.array([20, 60, 160.0])
        rgb = white * (1 - t[..., None]) + blue * t[..., None]
        scale = max(1, 240 // mm.shape[1]) if mm.shape[0] > 8 else 1
        rgb = np.repeat(np.repeat(rgb, max(scale, 4 if mm.shape[0] > 8 else 1), axis=0), max(scale, 4 if mm.shape[0] > 8 else 1), axis=1)
        if mm.shape[0] <= 8:  # a slice: one row of columns, stretched to a strip
            rgb = np.repeat(rgb.mean(axis=0, keepdims=True), 24, axis=0)
            rgb = np.repeat(rgb, 2, axis=1)
        write_png(images / f"{name}_rain.png", rgb)
        print(f"{name}: precipitation max {mm.max():.2f} mm, mean {mm.mean():.3f} mm")


if __name__ == "__main__":
    main()
