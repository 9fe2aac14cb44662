#!/usr/bin/env python3
"""Layering check (DESIGN.md): every non-test source under src/worldgen/<module>/ may include
only <worldgen/...> headers of the modules below it. Exits 1 naming each include against the
arrows; run by CTest."""
import pathlib
import re
import sys

ALLOWED = {
    "core": {"core"},
    "noise": {"core", "noise"},
    "model": {"core", "noise", "model"},
    "volume": {"core", "noise", "model", "volume"},
    "geometry": {"core", "geometry"},
    "io": {"core", "noise", "model", "volume", "io"},
    "render": {"core", "noise", "model", "volume", "geometry", "render"},
    "sim": {"core", "noise", "model", "volume", "sim"},
    "scene": {"core", "noise", "model", "volume", "geometry", "io", "render", "sim", "scene"},
}
# OpenVDB headers stay in these translation units (and tests): they cost seconds each to compile
OPENVDB_OK = {"volume/bake.cpp", "volume/vdb_field.cpp", "volume/vdb_isolated.cpp", "volume/render_volume.cpp", "volume/grids_impl.h", "io/vdb_io.cpp"}

root = pathlib.Path(__file__).resolve().parents[1] / "src" / "worldgen"
bad = []
for f in sorted(root.rglob("*")):
    if f.suffix not in (".h", ".cpp") or f.name.endswith("_test.cpp") or f.name.startswith("test_"):
        continue
    module = f.relative_to(root).parts[0]
    rel = str(f.relative_to(root))
    for n, line in enumerate(f.read_text().splitlines(), 1):
        m = re.match(r'\s*#\s*include\s*<worldgen/(\w+)/', line)
        if m and m.group(1) not in ALLOWED[module]:
            bad.append(f"{rel}:{n}: {module}/ must not include {m.group(1)}/ ({line.strip()})")
        if re.match(r'\s*#\s*include\s*<(openvdb|nanovdb)/', line) and rel not in OPENVDB_OK:
            bad.append(f"{rel}:{n}: OpenVDB/NanoVDB headers belong behind volume/'s interface ({line.strip()})")
for b in bad:
    print(b)
print(f"{len(bad)} layering violations" if bad else "layering: ok")
sys.exit(1 if bad else 0)
