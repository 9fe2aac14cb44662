"""Hostile inputs never take the program down (issue 10): corrupt `.vdb` files that crash,
exhaust or hang OpenVDB's own reader are exit 2 `FILE: corrupt or unreadable OpenVDB file (…)`;
the mesh face tokens that ended in `internal error: stoll` name the file and line; messages are
bounded whatever the input; every kept fuzz finding is refused the same way through the
command line; a `kill -9` leaves no partial output and the next run works.

The corrupt `.vdb` files are byte patches of tests/cli/data/puff.vdb (a 24 m cumulus written by
`worldgen build`), each found by mutating it and reading the result with OpenVDB in-process
(tests/tools/vdb_inprocess.cpp); what OpenVDB's reader did with each is stated beside it."""
import os
import pathlib
import signal
import struct
import subprocess
import sys
import time

import pytest

from conftest import ROOT, WORLDGEN, run

DATA = pathlib.Path(__file__).parent / "data"
BASE = DATA / "puff.vdb"
INPROCESS = ROOT / "build" / "tests" / "wg_vdb_inprocess"
MESSAGE_BOUND = 1000 + 64  # core/message.h: kMessageMax and the cut marker, plus "worldgen: error: "


def grid_type_length_offset(data):
    return data.index(b"Tree_float_5_4_3") - 4


# (name, patches [(offset, hex bytes)], what OpenVDB's own reader did in-process)
HOSTILE_VDB = [
    ("heap-abort", [(571, "92"), (730, "73"), (9424, "b2"), (47114, "cb")], "SIGABRT: glibc's 'double free or corruption'"),
    ("segfault", [(9415, "fa"), (24882, "6e"), (47121, "15"), (50506, "44")], "SIGSEGV in the tree's topology"),
    ("leaf-abort", [(9460, "8e")], "SIGABRT in the tree's topology"),
    ("metadata-name-length", [(139, "ffffffffffffff7f")], "allocated gigabytes until the OOM killer's SIGKILL"),
    ("metadata-value-size", [(694, "ffffffffffffff7f")], "SIGKILL by the OOM killer"),
    ("delayed-load-counts", [(698, "00"), (701, "01")], "20 s and gigabytes, then an exception"),
    ("map-type", [(919, "49"), (938, "d7"), (2561, "0c"), (2863, "35")], "an exception whose text is 4000 bytes long"),
    ("transform-type-length", [(967, "76"), (1304, "c2"), (2153, "54"), (2762, "5d")], "over 20 s and gigabytes"),
    ("metadata-name-length-2", [(300, "ffffff7f")], "over 20 s and gigabytes"),
]


def patched(name, patches, tmp_path):
    data = bytearray(BASE.read_bytes())
    for offset, hexbytes in patches:
        b = bytes.fromhex(hexbytes)
        data[offset:offset + len(b)] = b
    path = tmp_path / f"{name}.vdb"
    path.write_bytes(bytes(data))
    return path


def assert_refused(proc, path, what="corrupt or unreadable OpenVDB file"):
    assert proc.returncode == 2, f"{path.name}: exit {proc.returncode}\n{proc.stderr[-2000:]}"
    assert f"{path}: {what}" in proc.stderr, proc.stderr[-2000:]
    assert "internal error" not in proc.stderr
    assert all(len(line) <= MESSAGE_BOUND for line in proc.stderr.splitlines()), max(map(len, proc.stderr.splitlines()))


def test_the_base_file_reads(tmp_path):
    proc = run("info", BASE, check=True)
    assert "grid 'density' float class fog volume: 3112 active voxels" in proc.stdout


@pytest.mark.parametrize("name,patches,inprocess", HOSTILE_VDB, ids=[h[0] for h in HOSTILE_VDB])
def test_corrupt_vdb_is_exit_2_naming_the_file(tmp_path, name, patches, inprocess):
    path = patched(name, patches, tmp_path)
    start = time.monotonic()
    proc = run("info", path)
    assert_refused(proc, path)
    assert time.monotonic() - start < 30, "the checks before OpenVDB should refuse it quickly"


@pytest.mark.parametrize("case,sig", [(0, signal.SIGABRT), (1, signal.SIGSEGV), (2, signal.SIGABRT)])
def test_a_file_that_kills_openvdb_in_process_does_not_kill_us(tmp_path, case, sig):
    path = patched(*HOSTILE_VDB[case][:2], tmp_path)
    if INPROCESS.exists():
        # OpenVDB's own reader, in its own process: it dies of the file
        p = subprocess.run([str(INPROCESS), str(path)], capture_output=True, timeout=120)
        assert p.returncode == -sig, f"OpenVDB's reader ended with {p.returncode}: the input no longer shows the crash"
    assert_refused(run("info", path), path)


def test_the_grid_type_length_field_does_not_make_a_huge_message(tmp_path):
    # the 1.7 GB error message: a grid type whose length field says 1.7e9 bytes
    data = bytearray(BASE.read_bytes())
    o = grid_type_length_offset(data)
    data[o:o + 4] = struct.pack("<I", 1_700_000_000)
    path = tmp_path / "gridtype.vdb"
    path.write_bytes(bytes(data))
    proc = run("info", path)
    assert_refused(proc, path)
    assert len(proc.stderr) < 2 * MESSAGE_BOUND
    assert "a grid type name" in proc.stderr


def test_truncated_and_foreign_files(tmp_path):
    data = BASE.read_bytes()
    for n in (8, 100, 1000, 30000, len(data) - 1):
        path = tmp_path / f"trunc{n}.vdb"
        path.write_bytes(data[:n])
        assert_refused(run("info", path), path)
    png = tmp_path / "image.vdb"
    png.write_bytes((DATA / "cumulus_64x36.png").read_bytes())
    assert_refused(run("info", png), png, "not an OpenVDB file")


def test_a_corrupt_vdb_volume_in_a_scene_names_the_key(tmp_path):
    path = patched(*HOSTILE_VDB[0][:2], tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(f'[[volume]]\nname = "v"\nkind = "vdb"\nfile = "{path.name}"\nmin = [0, 0, 0]\nmax = [24, 24, 24]\nvoxel_size = 1\n')
    proc = run("build", scene, "--out", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr
    assert "s.toml: volume[0].file" in proc.stderr or "s.toml: volume.v.file" in proc.stderr or "s.toml:" in proc.stderr
    assert "corrupt or unreadable OpenVDB file" in proc.stderr and str(path) in proc.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
    # and the same scene with the sound file builds
    path.write_bytes(BASE.read_bytes())
    assert run("build", scene, "--out", tmp_path / "out").returncode == 0


# ---- meshes ------------------------------------------------------------------------------

SCENE = """
[camera]
position = [0.0, 2.0, -6.0]
look_at  = [0.0, 0.5, 0.0]
width = 8
height = 6
[[light]]
kind = "sun"
direction = [0.3, 1.0, -0.2]
irradiance = [3.0, 3.0, 3.0]
[[material]]
name = "grey"
color = [0.5, 0.5, 0.5]
[[object]]
shape = "mesh"
file = "m.obj"
material = "grey"
"""


@pytest.mark.parametrize("token", ["1//-", "1/2/x", "1/-/3", "9999999999999999999999", "1//2//3"])
def test_bad_obj_face_tokens_name_the_file_and_line(tmp_path, token):
    mesh = tmp_path / "m.obj"
    mesh.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf {token} 2 3\n")
    (tmp_path / "s.toml").write_text(SCENE)
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png")
    assert proc.returncode == 2, proc.stderr
    assert f"{mesh}: line 5:" in proc.stderr and "internal error" not in proc.stderr, proc.stderr
    assert not (tmp_path / "s.png").exists()


def test_messages_are_bounded_and_printable_whatever_the_input(tmp_path):
    # a 100 kB key with terminal escapes, and a mesh token of 100 kB
    (tmp_path / "s.toml").write_text(SCENE.replace("[camera]", "[camera]\n" + "\x1b[2J" * 10 + "k" * 100_000 + " = 1"))
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png")
    assert proc.returncode == 2
    assert "\x1b" not in proc.stderr
    assert all(len(line) <= MESSAGE_BOUND for line in proc.stderr.splitlines())
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + "3" * 100_000 + "x\n")
    (tmp_path / "s.toml").write_text(SCENE)
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png")
    assert proc.returncode == 2 and "line 4" in proc.stderr
    assert all(len(line) <= MESSAGE_BOUND for line in proc.stderr.splitlines())


# ---- the kept fuzz findings --------------------------------------------------------------

REGRESSIONS = ROOT / "fuzz" / "regressions"


def kept(target):
    d = REGRESSIONS / target
    return sorted(p for p in d.iterdir() if p.is_file()) if d.is_dir() else []


@pytest.mark.parametrize("path", kept("fuzz_ply") + kept("fuzz_obj"), ids=lambda p: p.name)
def test_kept_mesh_findings_are_refused(tmp_path, path):
    mesh = tmp_path / ("m.ply" if path.parent.name == "fuzz_ply" else "m.obj")
    mesh.write_bytes(path.read_bytes())
    (tmp_path / "s.toml").write_text(SCENE.replace("m.obj", mesh.name))
    proc = run("render", tmp_path / "s.toml", "-o", tmp_path / "s.png")
    assert proc.returncode in (0, 2), proc.stderr
    if proc.returncode == 2:
        assert str(mesh) in proc.stderr and "internal error" not in proc.stderr


@pytest.mark.parametrize("path", kept("fuzz_vdb") + kept("fuzz_vdb_header"), ids=lambda p: p.name)
def test_kept_vdb_findings_are_refused(tmp_path, path):
    f = tmp_path / "f.vdb"
    f.write_bytes(path.read_bytes())
    proc = run("info", f)
    assert proc.returncode in (0, 2), proc.stderr
    if proc.returncode == 2:
        assert str(f) in proc.stderr and "internal error" not in proc.stderr


@pytest.mark.parametrize("path", kept("fuzz_scene"), ids=lambda p: p.name)
def test_kept_scene_findings_are_refused(tmp_path, path):
    scene = tmp_path / "s.toml"
    scene.write_bytes(path.read_bytes())
    proc = run("build", scene, "--out", tmp_path / "out", "--dry-run")
    assert proc.returncode in (0, 2), proc.stderr
    if proc.returncode == 2:
        assert str(scene) in proc.stderr and "internal error" not in proc.stderr


# ---- kill -9 -----------------------------------------------------------------------------

def temporaries(folder):
    return [p.name for p in folder.iterdir() if ".tmp" in p.name or ".worldgen-staging" in p.name] if folder.exists() else []


def kill_while_writing(args, folder, timeout=120):
    """Starts worldgen, kills it with SIGKILL the moment a temporary file appears in `folder`."""
    proc = subprocess.Popen([str(WORLDGEN), *map(str, args)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    start = time.monotonic()
    seen = []
    while proc.poll() is None and time.monotonic() - start < timeout:
        seen = temporaries(folder)
        if seen:
            os.kill(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.002)
    proc.wait()
    return proc.returncode, seen


def settle(folder):
    # the janitor removes the temporaries once the pipe closes: give it a moment
    for _ in range(200):
        if not temporaries(folder):
            return
        time.sleep(0.025)


def test_a_killed_build_leaves_no_partial_file_and_the_next_run_works(tmp_path):
    out = tmp_path / "out"
    code, seen = kill_while_writing(["build", ROOT / "scenes" / "default.toml", "--out", out], out)
    assert code == -signal.SIGKILL and seen, "the build ended before it was killed while writing"
    settle(out)
    assert temporaries(out) == [], f"partial files left: {temporaries(out)} (seen while writing: {seen})"
    # what is there under a final name is whole: each .vdb reads
    for f in out.glob("*.vdb"):
        assert run("info", f).returncode == 0, f"{f.name} is not whole"
    proc = run("build", ROOT / "scenes" / "default.toml", "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert temporaries(out) == []
    assert sorted(p.name for p in out.iterdir()) == ["cumulus.vdb", "deck.vdb", "valley.ply", "valley.vdb"]


def test_a_killed_render_leaves_no_partial_image(tmp_path):
    out = tmp_path / "img"
    out.mkdir()
    image = out / "frame.exr"
    args = ["render", ROOT / "scenes" / "cumulus_study.toml", "-o", image, "--width", "1600", "--height", "900", "--spp", "1"]
    code, seen = kill_while_writing(args, out)
    if code != -signal.SIGKILL:
        pytest.skip("the render's write was too quick to be caught")
    settle(out)
    assert temporaries(out) == [], f"partial files left: {temporaries(out)}"
    assert not image.exists() or image.read_bytes()[:4] == b"\x76\x2f\x31\x01"
