"""Bad input: every kind of mistake exits 2 with a message naming the file and the key, and
leaves no output behind."""
import textwrap

import pytest

from conftest import ROOT, run

GOOD_VOLUME = """
[[volume]]
name = "fog"
kind = "constant"
min = [0, 0, 0]
max = [10, 10, 10]
voxel_size = 1.0
"""

# (what, scene text, key path named in the message)
CASES = [
    ("unknown table", "[wrold]\nseed = 1\n" + GOOD_VOLUME, "wrold"),
    ("misspelled key", GOOD_VOLUME.replace("voxel_size", "voxel_sise"), "volume[0].voxel_sise"),
    ("wrong type", GOOD_VOLUME.replace("1.0", '"1.0"'), "volume[0].voxel_size"),
    ("zero voxel size", GOOD_VOLUME.replace("1.0", "0.0"), "volume[0].voxel_size"),
    ("inverted box", GOOD_VOLUME.replace("max = [10, 10, 10]", "max = [10, -1, 10]"), "volume[0].max[1]"),
    ("unknown kind", GOOD_VOLUME.replace('"constant"', '"smoke"'), "volume[0].kind"),
    ("octaves out of range", GOOD_VOLUME.replace('"constant"', '"cloud_layer"') + "[volume.fbm]\noctaves = 40\n", "volume[0].fbm.octaves"),
    ("limiting factor above 1", GOOD_VOLUME.replace('"constant"', '"cloud_layer"') + "[volume.fbm]\noctaves = 2\nweights = [0.5, 1.2]\n", "volume[0].fbm.weights[1]"),
    ("missing height map", GOOD_VOLUME.replace('"constant"', '"terrain"') + 'heightmap = "nowhere.tif"\n', "volume[0].heightmap"),
    ("unknown material", GOOD_VOLUME + 'material = "lava"\n', "volume[0].material"),
    ("duplicate volume", GOOD_VOLUME + GOOD_VOLUME, "volume[1].name"),
    ("negative seed", "[world]\nseed = -3\n" + GOOD_VOLUME, "world.seed"),
    ("zero fov", "[camera]\nfov = 0.0\n" + GOOD_VOLUME, "camera.fov"),
    ("negative spp", "[render]\nspp = -4\n" + GOOD_VOLUME, "render.spp"),
    ("cumulus B above 1", GOOD_VOLUME.replace('"constant"', '"cumulus"') + "B = 1.5\n", "volume[0].B"),
    ("zones thicker than the layer", GOOD_VOLUME.replace('"constant"', '"cloud_layer"') + "lower = 6.0\nupper = 6.0\n", "volume[0].upper"),
    ("object without material", GOOD_VOLUME + "[[object]]\nshape = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1.0\n", "object[0].material"),
    ("unreadable mesh", GOOD_VOLUME + "[[object]]\nshape = \"mesh\"\nfile = \"gone.ply\"\nmaterial = \"cloud\"\n", "object[0].file"),
    ("memory budget", "[world]\nmemory_budget_mib = 1\n" + GOOD_VOLUME.replace("max = [10, 10, 10]", "max = [400, 400, 400]").replace('"constant"', '"cloud_layer"'), "world.memory_budget_mib"),
    ("voxels too many to classify", GOOD_VOLUME.replace("voxel_size = 1.0", "voxel_size = 0.001"), "volume[0].voxel_size"),
    ("bad height map file", GOOD_VOLUME.replace('"constant"', '"terrain"') + 'heightmap = "broken.png"\n', "volume[0].heightmap"),
]


@pytest.mark.parametrize("what,text,key", CASES, ids=[c[0] for c in CASES])
def test_bad_scene_exits_2_naming_the_key_and_writes_nothing(tmp_path, what, text, key):
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    scene = tmp_path / "bad.toml"
    scene.write_text(textwrap.dedent(text))
    out = tmp_path / "out"
    report = tmp_path / "report.json"
    proc = run("build", scene, "--out", out, "--report", report)
    assert proc.returncode == 2, f"{what}: exit {proc.returncode}\n{proc.stderr}"
    assert key in proc.stderr, f"{what}: message does not name {key}:\n{proc.stderr}"
    assert str(scene) in proc.stderr, f"{what}: message does not name the file:\n{proc.stderr}"
    assert not out.exists(), f"{what}: left output behind"
    assert not report.exists()


def test_toml_syntax_error_gives_line(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[world]\nseed = \n")
    proc = run("build", scene, "--out", tmp_path / "out")
    assert proc.returncode == 2 and "bad.toml:2:" in proc.stderr


def test_bad_command_lines_exit_2(tmp_path):
    assert run("build").returncode == 2
    assert run("build", ROOT / "scenes" / "default.toml").returncode == 2  # no --out
    assert run("build", tmp_path / "missing.toml", "--out", tmp_path / "o").returncode == 2
    assert run("frobnicate").returncode == 2
    assert run("info", tmp_path / "missing.vdb").returncode == 2
    junk = tmp_path / "junk.vdb"
    junk.write_text("junk")
    proc = run("info", junk)
    assert proc.returncode == 2 and "junk.vdb" in proc.stderr


def test_every_verb_has_help():
    for verb in ("build", "render", "info"):
        proc = run(verb, "--help")
        assert proc.returncode == 0 and "Usage" in proc.stdout


def test_existing_output_is_kept_when_a_later_build_fails(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    scene = tmp_path / "bad.toml"
    scene.write_text(GOOD_VOLUME.replace("voxel_size = 1.0", "voxel_size = 1.0\ncolour = 3"))
    assert run("build", scene, "--out", out).returncode == 2
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
