"""`worldgen render` end to end: images and AOVs written, the report and the last line,
determinism with 1 and 2 threads, meshes as objects, and bad input exiting 2 with nothing
written."""
import json
import re
import struct
import textwrap
import zlib

import numpy as np
import pytest

from conftest import ROOT, run


def read_png(path):
    """8-bit RGB or RGBA PNG → numpy array (height, width, 3), alpha dropped."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h, ch = 8, b"", 0, 0, 3
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and color in (2, 6)
            ch = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    n = ch * w
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + n)
    out = np.zeros((h, n), dtype=np.int32)
    prev = np.zeros(n, dtype=np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        cur = np.zeros(n, dtype=np.int32)
        for x in range(n):
            a = cur[x - ch] if x >= ch else 0
            b = prev[x]
            c = prev[x - ch] if x >= ch else 0
            if f == 0: v = line[x]
            elif f == 1: v = line[x] + a
            elif f == 2: v = line[x] + b
            elif f == 3: v = line[x] + (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                v = line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)
            cur[x] = v & 255
        out[y] = cur
        prev = cur
    return out.reshape(h, w, ch)[:, :, :3]


@pytest.fixture(scope="module")
def default_render(tmp_path_factory):
    out = tmp_path_factory.mktemp("render")
    image = out / "valley.png"
    proc = run("render", ROOT / "scenes" / "default.toml", "-o", image, "--width", "96", "--height", "54", "--spp", "1",
               "--report", out / "report.json", "--aov", "depth,transmittance", check=True)
    return out, image, proc


def test_default_render_writes_image_aovs_and_report(default_render):
    out, image, proc = default_render
    assert sorted(p.name for p in out.iterdir()) == ["report.json", "valley.png", "valley_depth.exr", "valley_transmittance.exr"]
    last = proc.stdout.strip().splitlines()[-1]
    assert "valley.png" in last and " s" in last and "rays traced" in last
    rep = json.loads((out / "report.json").read_text())
    assert rep["width"] == 96 and rep["height"] == 54 and rep["spp"] == 1 and rep["integrator"] == "raycast"
    assert rep["camera_rays"] == 96 * 54 and rep["rays"] > rep["camera_rays"]
    assert rep["seconds"] > 0 and rep["shadow_rays"] > 0


def test_default_render_looks_like_a_valley_under_a_sky(default_render):
    _, image, _ = default_render
    px = read_png(image).astype(float)
    sky, ground = px[:8].reshape(-1, 3), px[-20:].reshape(-1, 3)
    assert (sky[:, 2] > sky[:, 0]).mean() > 0.95, "the top rows are blue sky"
    assert sky.mean() > 120
    assert (ground[:, 1] > ground[:, 2]).mean() > 0.3, "green ground in the foreground"
    assert px.std() > 20


def test_same_image_with_one_and_two_threads(tmp_path):
    scene = ROOT / "scenes" / "cumulus_study.toml"
    for t in (1, 2):
        run("render", scene, "-o", tmp_path / f"t{t}.png", "--width", "64", "--height", "36", "--spp", "2", "--threads", t, check=True)
    assert (tmp_path / "t1.png").read_bytes() == (tmp_path / "t2.png").read_bytes()


SCENE = """
[camera]
position = [0.0, 2.0, -6.0]
look_at  = [0.0, 0.5, 0.0]
width = 32
height = 24
[[light]]
kind = "sun"
direction = [0.3, 1.0, -0.2]
irradiance = [3.0, 3.0, 3.0]
[[material]]
name = "grey"
color = [0.5, 0.5, 0.5]
[[object]]
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "grey"
"""

TETRA_PLY = """ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 4
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
0 0 1
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
"""


def test_mesh_objects_render(tmp_path):
    (tmp_path / "tetra.ply").write_text(TETRA_PLY)
    (tmp_path / "s.toml").write_text(SCENE + '[[object]]\nshape = "mesh"\nfile = "tetra.ply"\nmaterial = "grey"\n')
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.exr")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "s.exr").read_bytes()[:4] == b"\x76\x2f\x31\x01"


BAD = [
    ("missing material", SCENE + '[[object]]\nshape = "sphere"\ncenter = [0, 1, 0]\nradius = 1.0\nmaterial = "gold"\n', [], "object[1].material"),
    ("zero fov", SCENE.replace("width = 32", "fov = 0.0\nwidth = 32"), [], "camera.fov"),
    ("unreadable mesh", SCENE + '[[object]]\nshape = "mesh"\nfile = "junk.ply"\nmaterial = "grey"\n', [], "object[1].file"),
    ("negative spp", SCENE, ["--spp", "-1"], "--spp"),
    ("zero width", SCENE, ["--width", "0"], "--width"),
    ("unknown aov", SCENE, ["--aov", "normals"], "--aov"),
    ("unknown integrator", SCENE, ["--integrator", "pathtracer"], "--integrator"),
    ("film above the budget", "[world]\nmemory_budget_mib = 16\n" + SCENE, ["--width", "4000", "--height", "4000"], "camera.width"),
    ("negative max_depth", SCENE + "[render]\nmax_depth = -2\n", [], "render.max_depth"),
    ("negative time", SCENE, ["--time", "-3"], "--time"),
    ("time not a number", SCENE, ["--time", "soon"], "--time"),
    ("spp above the range", SCENE, ["--spp", "70000"], "--spp"),
    ("unknown render filter", SCENE + '[render]\nfilter = "cubic"\n', [], "render.filter"),
    ("energy above one", SCENE.replace('color = [0.5, 0.5, 0.5]', 'color = [0.5, 0.5, 0.5]\nks = 0.3'), [], "kd + ks + kr + kt"),
    ("energy above one, mirror", SCENE.replace('color = [0.5, 0.5, 0.5]', 'color = [0.5, 0.5, 0.5]\nkd = 0.5\nkr = 0.4\nkt = 0.2'), [], "material[0]"),
    ("sigma not rgb", SCENE.replace('color = [0.5, 0.5, 0.5]', 'color = [0.5, 0.5, 0.5]\nsigma_s = [0.1, 0.2]'), [], "material[0].sigma_s"),
    ("negative sigma channel", SCENE.replace('color = [0.5, 0.5, 0.5]', 'color = [0.5, 0.5, 0.5]\nsigma_a = [0.1, -0.2, 0.0]'), [], "material[0].sigma_a[1]"),
]


@pytest.mark.parametrize("what,text,args,key", BAD, ids=[b[0] for b in BAD])
def test_bad_render_input_exits_2_and_writes_nothing(tmp_path, what, text, args, key):
    (tmp_path / "junk.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n")
    (tmp_path / "s.toml").write_text(textwrap.dedent(text))
    image = tmp_path / "out.png"
    proc = run("render", tmp_path / "s.toml", "-o", image, *args)
    assert proc.returncode == 2, f"{what}: exit {proc.returncode}\n{proc.stderr}"
    assert key in proc.stderr, f"{what}: {proc.stderr}"
    assert not image.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.ply", "s.toml"], "nothing partial"


def test_bad_image_extension(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "out.jpg")
    assert proc.returncode == 2 and "out.jpg" in proc.stderr


def test_terrain_mesh_object_renders_the_terrain_as_geometry(tmp_path):
    scene = (ROOT / "scenes" / "procedural.toml").read_text()
    scene += '\n[[object]]\nshape = "terrain_mesh"\nterrain = "ridges"\nmaterial = "ground"\n'
    (tmp_path / "s.toml").write_text(scene)
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png", "--width", "48", "--height", "27", "--spp", "1",
               "--report", tmp_path / "r.json", check=True)
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["geometry_seconds"] > 0
    assert read_png(tmp_path / "s.png").std() > 5
    (tmp_path / "bad.toml").write_text(scene.replace('terrain = "ridges"', 'terrain = "sky"'))
    proc = run("render", tmp_path / "bad.toml", "-o", tmp_path / "b.png")
    assert proc.returncode == 2 and "object[0].terrain" in proc.stderr


def image_error(a, b):
    d = np.abs(a.astype(float) - b.astype(float))
    return d.mean(), np.percentile(d, 99)


def test_default_render_matches_its_reference(default_render):
    """Regression: the 96 × 54, 1 spp default render against tests/cli/data (8-bit sRGB):
    mean absolute error ≤ 1 level and 99th percentile ≤ 6 levels. Re-make the reference
    (and say why in the commit) when a change is meant to alter the image."""
    _, image, _ = default_render
    mean, p99 = image_error(read_png(image), read_png(ROOT / "tests" / "cli" / "data" / "default_96x54.png"))
    assert mean <= 1.0 and p99 <= 6.0, f"mean {mean:.2f}, 99th percentile {p99:.1f} levels"


def test_cumulus_render_matches_its_reference(tmp_path):
    run("render", ROOT / "scenes" / "cumulus_study.toml", "-o", tmp_path / "c.png", "--width", "64", "--height", "36",
        "--spp", "2", check=True)
    mean, p99 = image_error(read_png(tmp_path / "c.png"), read_png(ROOT / "tests" / "cli" / "data" / "cumulus_64x36.png"))
    assert mean <= 1.0 and p99 <= 6.0, f"mean {mean:.2f}, 99th percentile {p99:.1f} levels"


def test_volpath_same_image_with_one_and_two_threads(tmp_path):
    """Per-(pixel, sample) random streams: the image's bytes do not depend on the thread count."""
    import OpenImageIO as oiio
    scene = ROOT / "scenes" / "cumulus_study.toml"
    for t in (1, 2):
        for ext in ("png", "exr"):
            run("render", scene, "-o", tmp_path / f"t{t}.{ext}", "--integrator", "volpath", "--width", "48", "--height", "27",
                "--spp", "4", "--threads", t, check=True)
    assert (tmp_path / "t1.png").read_bytes() == (tmp_path / "t2.png").read_bytes()
    # EXR headers carry the time of writing: compare the linear pixels bit for bit
    a, b = (oiio.ImageBuf(str(tmp_path / f"t{t}.exr")).get_pixels(oiio.FLOAT).tobytes() for t in (1, 2))
    assert a == b
    run("render", scene, "-o", tmp_path / "s.exr", "--integrator", "volpath", "--width", "48", "--height", "27",
        "--spp", "4", "--seed", "9", check=True)
    assert oiio.ImageBuf(str(tmp_path / "s.exr")).get_pixels(oiio.FLOAT).tobytes() != a, "the seed drives the sampler"


def test_time_limit_renders_progressively_and_reports_the_samples_reached(tmp_path):
    image, report = tmp_path / "t.png", tmp_path / "r.json"
    proc = run("render", ROOT / "scenes" / "cumulus_study.toml", "-o", image, "--integrator", "volpath", "--width", "64",
               "--height", "36", "--time", "2", "--report", report, check=True)
    rep = json.loads(report.read_text())
    assert rep["time_limit"] == 2.0 and rep["spp"] >= 1 and rep["passes"] >= 1
    assert rep["render_seconds"] - rep["light_cache_seconds"] < 2.0 + 1.5, "stops near the limit"
    last = proc.stdout.strip().splitlines()[-1]
    assert f"{rep['spp']} spp" in last and "rays/s" in last and " s" in last
    assert image.exists()
    # with --spp as well, whichever comes first: 3 samples come long before 60 s
    run("render", ROOT / "scenes" / "cumulus_study.toml", "-o", image, "--width", "32", "--height", "18", "--time", "60",
        "--spp", "3", "--report", report, check=True)
    assert json.loads(report.read_text())["spp"] == 3


def test_interrupted_render_writes_the_image_so_far(tmp_path):
    """Ctrl-C (SIGINT) after the first passes: the image of the completed passes is written
    atomically, the last line says so, the exit status is 1."""
    import signal
    import subprocess
    import time
    from conftest import WORLDGEN
    image = tmp_path / "i.exr"
    proc = subprocess.Popen([str(WORLDGEN), "render", str(ROOT / "scenes" / "cumulus_study.toml"), "-o", str(image),
                             "--integrator", "volpath", "--width", "96", "--height", "54", "--spp", "65536",
                             "--report", str(tmp_path / "r.json")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)  # the bake and a few passes
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert image.exists() and image.read_bytes()[:4] == b"\x76\x2f\x31\x01"
    last = out.strip().splitlines()[-1]
    assert last.startswith("interrupted: wrote") and "of 65536" in last
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["interrupted"] is True and 1 <= rep["spp"] < 65536
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".") or "tmp" in p.name], "no temporary left behind"


def test_volumes_above_the_budget_for_render_are_refused_naming_what_fits(tmp_path):
    """A cumulus whose bake fits a 25 MiB budget (estimate 21.5 MiB) but whose baked grids and
    NanoVDB copies together (about 38 MiB) do not: exit 2 before converting, each volume's
    share and the coarsening that fits named; at that coarsening the volumes fit (what is
    refused then, in 25 MiB, is the light cache beside them)."""
    cloud = textwrap.dedent("""\
        [world]
        memory_budget_mib = 25
        [camera]
        position = [0, 300, -900]
        look_at = [0, 300, 0]
        width = 32
        height = 18
        [[light]]
        kind = "sun"
        direction = [0.3, 1, 0.2]
        [[material]]
        name = "cloud"
        sigma_s = 0.05
        [[volume]]
        name = "puff"
        kind = "cumulus"
        min = [-400, 100, -400]
        max = [400, 700, 400]
        voxel_size = 3.0
        blob_count = 8
        radius = [80, 160]
        material = "cloud"
        """)
    (tmp_path / "s.toml").write_text(cloud)
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png")
    assert proc.returncode == 2, proc.stderr
    assert "world.memory_budget_mib (25 MiB): `render` holds every volume in memory" in proc.stderr, proc.stderr
    m = re.search(r"coarsen every voxel_size by ([0-9.]+)×", proc.stderr)
    assert m and "puff:" in proc.stderr and "as NanoVDB" in proc.stderr, proc.stderr
    assert not (tmp_path / "s.png").exists()
    (tmp_path / "c.toml").write_text(cloud.replace("voxel_size = 3.0", f"voxel_size = {3.0 * float(m.group(1))}"))
    coarse = run("render", tmp_path / "c.toml", "-o", tmp_path / "c.png")
    assert "holds every volume in memory" not in coarse.stderr and "light cache" in coarse.stderr, coarse.stderr
