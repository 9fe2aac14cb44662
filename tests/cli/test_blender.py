"""Blender as a real client (slow: about 5 s, Blender from Debian's packages): our .vdb imports
as a volume with its three grids and Cycles renders the `density` grid; our terrain .ply
imports with every vertex and face."""
import json
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT, run
from test_render import read_png

BLENDER = shutil.which("blender")
pytestmark = [pytest.mark.slow, pytest.mark.skipif(BLENDER is None, reason="blender is not installed (scripts/bootstrap.sh --with-blender)")]


def test_blender_imports_our_volume_and_mesh(tmp_path):
    run("build", ROOT / "scenes" / "cumulus_study.toml", "--out", tmp_path, check=True)
    run("build", ROOT / "scenes" / "procedural.toml", "--out", tmp_path, check=True)
    png, facts = tmp_path / "blender.png", tmp_path / "facts.json"
    script = pathlib.Path(__file__).resolve().parents[1] / "blender" / "import_and_render.py"
    proc = subprocess.run([BLENDER, "-b", "--factory-startup", "--python", str(script), "--",
                           str(tmp_path / "puff.vdb"), str(tmp_path / "ridges.ply"), str(png), str(facts)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and facts.exists(), proc.stdout[-2000:] + proc.stderr[-2000:]
    f = json.loads(facts.read_text())
    assert f["grids"] == ["density", "material", "type"]
    # procedural.toml: a 10 km square meshed every 50 m
    assert f["ply_vertices"] == 201 * 201 and f["ply_faces"] == 2 * 200 * 200
    # the volume lands where our transform puts it: the puff's box is [-1000, 600, -1000] … [1000, 1800, 1000]
    # (Blender's bounds are padded to whole voxels; allow one 8-voxel leaf of 8 m voxels)
    lo, hi = f["volume_bounds"]
    assert -1064 <= lo[0] < hi[0] <= 1064 and 536 <= lo[1] < hi[1] <= 1864 and -1064 <= lo[2] < hi[2] <= 1064
    assert lo[1] > 650, "the flat base at 700 m: nothing below it"
    # Cycles saw the cloud: the middle of the frame is far from the dark background
    px = read_png(png).astype(float)
    h, w, _ = px.shape
    centre = px[h // 3:2 * h // 3, w // 3:2 * w // 3].mean()
    corners = np.concatenate([px[:8, :8], px[:8, -8:]]).mean()
    assert centre > corners + 30, f"centre {centre:.1f} vs background {corners:.1f}"


def test_blender_imports_a_weather_frame_and_its_rain(tmp_path):
    from test_simulate import read_ply_points, scene_file, thin_orographic
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml",
                       lambda d: (thin_orographic(d), d["simulation"].update(duration=3600.0, output_interval=1800.0)))
    out = tmp_path / "out"
    run("simulate", scene, "--out", out, check=True)
    _, drops = read_ply_points(out / "rain_0002.ply")
    assert len(drops) > 100
    facts = tmp_path / "facts.json"
    script = pathlib.Path(__file__).resolve().parents[1] / "blender" / "import_weather.py"
    proc = subprocess.run([BLENDER, "-b", "--factory-startup", "--python", str(script), "--", str(out / "frame_0002.vdb"),
                           str(out / "rain_0002.ply"), str(facts)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and facts.exists(), proc.stdout[-2000:] + proc.stderr[-2000:]
    f = json.loads(facts.read_text())
    assert sorted(f["grids"]) == ["density", "q_c", "q_r", "q_v", "temperature", "tracer_maritime", "velocity"]
    assert f["grids"]["velocity"] == "VECTOR_FLOAT" and f["grids"]["density"] == "FLOAT"
    assert f["points"] == len(drops) and f["edges"] == 0 and f["faces"] == 0
    # Blender keeps the file's coordinates: the drops' heights as we wrote them
    assert f["y_range"][0] == pytest.approx(float(drops[:, 1].min()), abs=1e-2)
    assert f["y_range"][1] == pytest.approx(float(drops[:, 1].max()), abs=1e-2)
