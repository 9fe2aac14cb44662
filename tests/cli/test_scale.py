"""Worlds larger than memory: the default scene at a quarter of its voxel sizes (≈ 4.6 G active
voxels, an estimated 13 GiB baked whole) builds brick by brick within an 8000 MiB budget, the
process's peak resident memory below it."""
import subprocess
import sys
import tomllib

import pytest

from conftest import ROOT, WORLDGEN

sys.path.insert(0, str(ROOT / "bench"))
from scale_build import scene_copy  # noqa: E402  (the default scene refined, as the benchmark builds it)

BUDGET_MIB = 8000


def quarter_scene(tmp_path):
    return scene_copy(tmp_path, 4, BUDGET_MIB)


@pytest.mark.slow
def test_quarter_voxel_default_scene_builds_within_the_budget(tmp_path):
    scene = quarter_scene(tmp_path)
    dry = subprocess.run([str(WORLDGEN), "build", str(scene), "--out", str(tmp_path / "x"), "--dry-run"], capture_output=True,
                         text=True, check=True)
    assert "above it: `build` bakes brick by brick" in dry.stdout, dry.stdout
    out = tmp_path / "out"
    try:
        # the build is the only child of this wrapper: its peak resident memory is the build's
        wrapper = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
                   "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); sys.exit(r.returncode)")
        proc = subprocess.run([sys.executable, "-c", wrapper, str(WORLDGEN), "build", str(scene), "--out", str(out)],
                              capture_output=True, text=True, timeout=3600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        peak_mib = int(proc.stderr.split()[-1]) / 1024  # ru_maxrss: KiB on Linux
        print(f"[ quarter ] peak RSS {peak_mib:.0f} MiB of a {BUDGET_MIB} MiB budget")
        assert peak_mib < BUDGET_MIB
        total = 0
        for name in ("valley", "deck", "cumulus"):
            m = tomllib.loads((out / name / "bricks.toml").read_text())
            assert sum(b["active_voxels"] for b in m["brick"]) == m["active_voxels"]
            for b in m["brick"]:
                assert (out / name / b["file"]).stat().st_size == b["file_bytes"]
            total += m["active_voxels"]
        # 64 × the shipped scene's voxels in volume, 16 × at the terrain's surface
        assert 4.0e9 < total < 5.0e9, total
    finally:
        subprocess.run(["rm", "-rf", str(out)], check=False)
