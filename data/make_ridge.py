"""Writes data/ridge.png: a 16-bit height map of one long ridge across x (a cos² profile,
crest at the centre, feet at a quarter and three quarters of the width), constant along z.
Run once; scenes/orographic.toml reads it (0 → the box's floor, 65535 → height_scale)."""
import pathlib
import struct
import zlib

import numpy as np

W, H = 480, 4
x = (np.arange(W) + 0.5) / W - 0.5                 # −½ … ½ across the map
h = np.where(np.abs(x) < 0.25, np.cos(np.pi * x / 0.5) ** 2, 0.0)  # cos² bump, half-width ¼
img = np.repeat(np.round(h * 65535).astype(np.uint16)[None, :], H, axis=0)
out = pathlib.Path(__file__).resolve().parent / "ridge.png"


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


raw = b"".join(b"\x00" + row.astype(">u2").tobytes() for row in img)  # filter 0, big-endian samples
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 16, 0, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
out.write_bytes(png)
print(out, img.shape, img.max())
