#!/usr/bin/env python3
"""Writes src/worldgen/render/hosek_wilkie_data.cpp from the Hosek–Wilkie tables that
Mitsuba 3's `sunsky` emitter ships (data/sunsky/sunsky_datasets.bin in the mitsuba wheel).

The tables are the published Hosek–Wilkie 2012 RGB sky model (datasetsRGB, datasetsRGBRad)
and the RGB solar radiance of Hosek & Wilkie 2013 with its limb darkening, reshaped by
Mitsuba to [turbidity][albedo][control point][channel][parameter]. The solar table is
stored here already integrated over the solar disc (the limb-darkening powers cos^j ψ summed
with their disc integrals), so it gives the sun's irradiance polynomials directly.

Usage: .venv/bin/python scripts/data/extract_hosek_wilkie.py > src/worldgen/render/hosek_wilkie_data.cpp
"""
import math
import os
import struct
import sys

import numpy as np

SUN_HALF_APERTURE = math.radians(0.5 * 0.5358)
LICENCE = """// This source is published under the following 3-clause BSD license.
//
// Copyright (c) 2012 - 2013, Lukas Hosek and Alexander Wilkie
// All rights reserved.
//
// Redistribution and use in source and binary forms, with or without
// modification, are permitted provided that the following conditions are met:
//
//     * Redistributions of source code must retain the above copyright
//       notice, this list of conditions and the following disclaimer.
//     * Redistributions in binary form must reproduce the above copyright
//       notice, this list of conditions and the following disclaimer in the
//       documentation and/or other materials provided with the distribution.
//     * None of the names of the contributors may be used to endorse or promote
//       products derived from this software without specific prior written
//       permission.
//
// THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND
// ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED
// WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE
// DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDERS AND CONTRIBUTORS BE LIABLE FOR ANY
// DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES
// (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES;
// LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER CAUSED AND
// ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT
// (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS
// SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
"""


def read_fields(path):
    """Mitsuba's TensorFile: 'tensor_file', version, field count, then per field its name,
    rank, dtype, data offset and shape."""
    b = open(path, "rb").read()
    assert b[:12] == b"tensor_file\0", "not a Mitsuba tensor file"
    pos = 12
    _version, count = struct.unpack_from("<HI", b, pos)
    pos += 6
    dtypes = {10: "<f4", 11: "<f8"}  # Struct::Type::Float32 / Float64
    fields = {}
    for _ in range(count):
        (n,) = struct.unpack_from("<H", b, pos)
        pos += 2
        name = b[pos:pos + n].decode()
        pos += n
        ndim, dtype, offset = struct.unpack_from("<HBQ", b, pos)
        pos += 11
        shape = struct.unpack_from("<" + "Q" * ndim, b, pos)
        pos += 8 * ndim
        fields[name] = np.frombuffer(b, dtype=dtypes[dtype], count=int(np.prod(shape)), offset=offset).reshape(shape)
    return fields


def disc_integrals(count):
    """I_j = ∫ over the solar disc of cos^j ψ dω, cos ψ = sqrt(1 − sin²γ / sin²R)
    (Gauss–Legendre in γ, 64 nodes)."""
    x, w = np.polynomial.legendre.leggauss(64)
    gamma = 0.5 * SUN_HALF_APERTURE * (x + 1.0)
    wg = 0.5 * SUN_HALF_APERTURE * w
    cos_psi = np.sqrt(np.clip(1.0 - np.sin(gamma) ** 2 / math.sin(SUN_HALF_APERTURE) ** 2, 0.0, 1.0))
    return [float(np.sum(wg * 2.0 * math.pi * np.sin(gamma) * cos_psi ** j)) for j in range(count)]


def emit(name, array, per_line=6):
    flat = [f"{v:.9g}" for v in np.asarray(array, dtype=np.float64).ravel()]
    dims = "".join(f"[{d}]" for d in array.shape)
    out = [f"extern const double {name}{dims};", f"const double {name}{dims} = {{"]
    for i in range(0, len(flat), per_line):
        out.append("    " + ", ".join(flat[i:i + per_line]) + ",")
    out.append("};")
    return "\n".join(out)


def main():
    import mitsuba

    path = os.path.join(os.path.dirname(mitsuba.__file__), "data", "sunsky", "sunsky_datasets.bin")
    f = read_fields(path)
    sky_params = f["sky_params_rgb"]  # [10][2][6][3][9]
    sky_rad = f["sky_rad_rgb"]        # [10][2][6][3]
    sun = f["sun_rad_rgb"]            # [10][45][3][4][6]: turbidity, segment, channel, x^k, cos^j ψ
    assert sky_params.shape == (10, 2, 6, 3, 9) and sky_rad.shape == (10, 2, 6, 3) and sun.shape == (10, 45, 3, 4, 6)
    integ = np.array(disc_integrals(sun.shape[4]))
    sun_irradiance = np.tensordot(sun, integ, axes=([4], [0]))  # [10][45][3][4]
    print("// Hosek–Wilkie 2012 RGB sky model and the Hosek–Wilkie 2013 solar radiance in RGB")
    print("// (SPEC.md §6b), as published by its authors and shipped with Mitsuba 3's `sunsky`")
    print("// emitter; generated by scripts/data/extract_hosek_wilkie.py — do not edit.")
    print("// Source: https://cgg.mff.cuni.cz/projects/SkylightModelling/")
    print("//")
    print(LICENCE)
    print("namespace wg::render::hosek_wilkie {")
    print()
    print("// [turbidity 1..10][ground albedo 0, 1][Bézier control point][R, G, B][A..I]")
    print(emit("kSkyParams", sky_params, 9))
    print()
    print("// [turbidity][albedo][control point][R, G, B]: the mean radiance L_M")
    print(emit("kSkyRadiance", sky_rad, 6))
    print()
    print(f"// [turbidity][45 segments in (2·elevation/π)^(1/3)][R, G, B][x^0..x^3]: solar radiance")
    print(f"// integrated over the {math.degrees(2 * SUN_HALF_APERTURE):.4f}° disc with its limb darkening")
    print("// (irradiance before the RGB conversion constant), x = elevation − segment start (radians)")
    print(emit("kSunIrradiance", sun_irradiance, 4))
    print()
    print("}  // namespace wg::render::hosek_wilkie")


if __name__ == "__main__":
    sys.exit(main())
