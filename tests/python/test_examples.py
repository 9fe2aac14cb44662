"""Every script in examples/ runs (small sizes) and writes what it says."""
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

CASES = [
    ("terrain_from_dem.py", ["--voxel", "240"], ["terrain_relief.png"]),
    ("cloud_study.py", ["--size", "32", "--spp", "1"], ["cloud_k0.5.exr", "cloud_k1.exr", "cloud_k2.exr"]),
    ("render_loop.py", ["--frames", "2", "--size", "48", "--spp", "1"], ["frame_0000.png", "frame_0001.png"]),
    ("numpy_roundtrip.py", [], ["deck.vdb"]),
]


@pytest.mark.parametrize("script,args,outputs", CASES, ids=[c[0] for c in CASES])
def test_example_runs(tmp_path, script, args, outputs):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / script), *args, "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for o in outputs:
        assert (tmp_path / o).stat().st_size > 0, o
    if script == "numpy_roundtrip.py":
        assert "identical voxels" in proc.stdout or "skipped" in proc.stdout
    if script == "terrain_from_dem.py":
        import OpenImageIO as oiio
        relief = oiio.ImageBuf(str(tmp_path / "terrain_relief.png")).get_pixels(oiio.FLOAT)
        assert relief.std() > 0.02, "a relief, not a flat grey"
