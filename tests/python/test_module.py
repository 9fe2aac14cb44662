"""The Python module `worldgen` against independent sources: the library's own noise printed
by a C++ tool (bit for bit), SPEC §2's and §7a's published values, OpenVDB's Python module
reading the files we write, the command line's messages, and the render written to a file."""
import copy
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import threading
import time
import tomllib

import numpy as np
import pytest

import worldgen

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", BUILD / "apps" / "cli" / "worldgen")).resolve()
NOISE_VALUES = BUILD / "tests" / "wg_noise_values"

SMALL = {
    "world": {"seed": 7, "memory_budget_mib": 1024},
    "camera": {"position": [0.0, 300.0, -1400.0], "look_at": [0.0, 250.0, 0.0], "fov": 45.0, "width": 48, "height": 32},
    "render": {"spp": 2},
    "sky": {"model": "gradient", "zenith": [0.3, 0.45, 0.8], "horizon": [0.8, 0.85, 0.9]},
    "light": [{"kind": "sun", "direction": [0.3, 0.8, -0.4], "irradiance": [3.0, 3.0, 3.0]}],
    "material": [{"name": "cloud", "sigma_s": 0.05, "sigma_a": 0.0005, "phase_g": 0.8}],
    "volume": [{
        "name": "puff", "kind": "cumulus", "min": [-400.0, 100.0, -400.0], "max": [400.0, 500.0, 400.0], "voxel_size": 20.0,
        "clouds": 1, "blob_count": 12, "radius": [60.0, 140.0], "base_height": 150.0, "noise_amplitude": 10.0,
        "turbulence_amplitude": 8.0, "noise_frequency": 0.02, "material": "cloud",
    }],
}


def test_import_and_stubs():
    assert worldgen.__version__
    stubs = pathlib.Path(worldgen.__file__).parent / "_worldgen"
    assert "def render" in (stubs / "__init__.pyi").read_text()
    assert "def perlin3" in (stubs / "noise.pyi").read_text()
    assert "class CumulusParams" in (stubs / "model.pyi").read_text()
    assert worldgen.noise.perlin3.__doc__ and "Perlin" in worldgen.noise.perlin3.__doc__


# --- noise: bit for bit with the library, SPEC's vector ---------------------------------------

def library_noise(points, seed):
    text = "\n".join(f"{x!r} {y!r} {z!r}" for x, y, z in points)
    out = subprocess.run([str(NOISE_VALUES), str(seed)], input=text, capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in out.splitlines()]
    return [[float.fromhex(v) for v in r] for r in rows]


@pytest.mark.parametrize("n", [1, 7, 16, 37, 1000])  # tails shorter than a vector, one AVX-512 vector, many
@pytest.mark.parametrize("seed", [0, 12345])
def test_noise_equals_the_library_bit_for_bit(n, seed):
    rng = np.random.default_rng(n + seed)
    pts = rng.uniform(-300.0, 300.0, size=(n, 3)).astype(np.float32).astype(np.float64)
    ref = np.array(library_noise(pts, seed))
    x, y, z = (np.ascontiguousarray(pts[:, a]) for a in range(3))
    p32 = worldgen.noise.perlin3(x.astype(np.float32), y.astype(np.float32), z.astype(np.float32), seed=seed)
    p64 = worldgen.noise.perlin3(x, y, z, seed=seed)
    f32 = worldgen.noise.fractal3(worldgen.noise.FractalParams(), x.astype(np.float32), y.astype(np.float32), z.astype(np.float32),
                                  seed=seed)
    assert p32.dtype == np.float32 and p64.dtype == np.float64
    assert np.array_equal(p32.astype(np.float64), ref[:, 0])
    assert np.array_equal(p64, ref[:, 1])
    assert np.array_equal(f32.astype(np.float64), ref[:, 2])


def test_noise_spec_vector_and_shapes():
    # SPEC §2: noise(3.14, 42, 7) = 0.136919958784 with Perlin's table, double precision
    v = worldgen.noise.perlin3(np.array([3.14]), np.array([42.0]), np.array([7.0]))
    assert v[0] == pytest.approx(0.136919958784, abs=1e-12)
    # lattice points are exactly 0; any shape goes through and comes back
    g = np.arange(24, dtype=np.float32).reshape(2, 3, 4)
    out = worldgen.noise.perlin3(g, g, g)
    assert out.shape == (2, 3, 4) and not out.any()
    with pytest.raises(ValueError, match="one shape"):
        worldgen.noise.perlin3(np.zeros(3, np.float32), np.zeros(4, np.float32), np.zeros(3, np.float32))


def test_noise_releases_the_interpreter():
    """Another Python thread runs while a large array is evaluated."""
    x = np.random.default_rng(1).uniform(0, 100, 8_000_000).astype(np.float32)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.02)
    t0 = time.perf_counter()
    deep = worldgen.noise.FractalParams()
    deep.octaves = 16  # a second or so: long against the ticker's millisecond
    worldgen.noise.fractal3(deep, x, x, x)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = [s for s in ticks if t0 < s < t1]
    assert t1 - t0 > 0.05, "the work is long enough to tell"
    assert len(during) >= 5, f"{len(during)} ticks in {t1 - t0:.2f} s: the call held the interpreter"


def test_params_classes_carry_the_documented_defaults():
    # SCENE-FORMAT.md / docs/scene-format.md defaults
    f = worldgen.noise.FractalParams()
    assert (f.function, f.octaves, f.lacunarity, f.H, f.offset, f.gain, f.frequency) == ("fbm", 6, 2.0, 1.0, 0.7, 2.0, 1.0)
    c = worldgen.model.CumulusParams()
    assert (c.blob_count, c.radius_min, c.radius_max, c.B, c.k, c.turbulence_octaves) == (40, 20.0, 60.0, 0.8, 1.0, 4)
    f.octaves = 40
    with pytest.raises(worldgen.InputError, match="octaves") as e:
        f.validate()
    assert e.value.key == "octaves"


def test_cloud_layer_zones_from_the_closed_form():
    p = worldgen.model.CloudLayerParams()
    p.box = ((-100.0, 1000.0, -100.0), (100.0, 2000.0, 100.0))
    p.y0, p.y1, p.lower, p.upper, p.n_lower, p.n_upper = 1000.0, 2000.0, 200.0, 300.0, 2.0, 1.0
    layer = worldgen.model.CloudLayer(p)
    # SPEC §4: in the lower zone (s/ΔZ_l)^n with s the height above y0; 1 in the core
    assert layer.zone_factor(1100.0) == pytest.approx((100.0 / 200.0) ** 2.0, rel=1e-12)
    assert layer.zone_factor(1500.0) == pytest.approx(1.0)
    assert layer.zone_factor(1850.0) == pytest.approx((150.0 / 300.0) ** 1.0, rel=1e-12)
    d = layer.density(np.zeros(5), np.linspace(900.0, 2100.0, 5), np.zeros(5))
    assert d.dtype == np.float32 and d[0] == 0.0 and d[-1] == 0.0


# --- scenes: the command line's validation and messages ---------------------------------------

BAD_EDITS = [
    ("world.seed", lambda d: d["world"].update(seed=-1)),
    ("volume[0].voxel_size", lambda d: d["volume"][0].update(voxel_size=0.0)),
    ("camera.fov", lambda d: d["camera"].update(fov=500.0)),
    ("volume[0].blob_cont", lambda d: d["volume"][0].update(blob_cont=3)),
    ("material[0].sigma_s", lambda d: d["material"][0].update(sigma_s="thick")),
]


@pytest.mark.parametrize("key,edit", BAD_EDITS, ids=[b[0] for b in BAD_EDITS])
def test_bad_scene_dict_raises_the_command_lines_message(tmp_path, key, edit):
    doc = json.loads(json.dumps(SMALL))
    edit(doc)
    path = tmp_path / "bad.toml"
    worldgen.Scene.from_dict(SMALL)  # the unedited scene is fine
    with pytest.raises(worldgen.InputError) as e:
        worldgen.Scene.from_dict(doc, file=str(path))
    assert e.value.file == str(path) and e.value.key == key
    # the command line on the same document as a file
    lines = to_toml(doc)
    assert tomllib.loads(lines) == doc
    path.write_text(lines)
    proc = subprocess.run([str(WORLDGEN), "build", str(path), "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1] == f"worldgen: error: {e.value}"
    assert not (tmp_path / "out").exists()


def to_toml(doc):
    """A minimal TOML writer for the test's documents (tables, arrays of tables, scalars, arrays)."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        return "[" + ", ".join(val(x) for x in v) + "]"
    out = []
    for name, t in doc.items():
        for table in (t if isinstance(t, list) else [t]):
            out.append(f"[[{name}]]" if isinstance(t, list) else f"[{name}]")
            out += [f"{k} = {val(v)}" for k, v in table.items()]
    return "\n".join(out) + "\n"


def test_scene_from_file_text_and_dict_agree():
    a = worldgen.Scene.load(ROOT / "scenes" / "cumulus_study.toml")
    b = worldgen.Scene.from_toml((ROOT / "scenes" / "cumulus_study.toml").read_text(), file=str(ROOT / "scenes" / "cumulus_study.toml"))
    c = worldgen.Scene.from_dict(tomllib.loads(a.text), file=str(ROOT / "scenes" / "cumulus_study.toml"))
    assert a.volumes == b.volumes == c.volumes == ["puff"]
    assert a.materials == c.materials
    with pytest.raises(worldgen.InputError, match="TOML syntax error"):
        worldgen.Scene.from_toml("[world\nseed = 1")
    with pytest.raises(worldgen.InputError, match="cannot open"):
        worldgen.Scene.load("/nonexistent/scene.toml")


def test_exception_text_is_bounded_and_printable():
    # a 100 kB key with terminal escapes and bytes that are not UTF-8 (core/message.h)
    text = "[world]\n" + "\x1b[2J" * 5 + "k" * 100_000 + " = 1\n"
    with pytest.raises(worldgen.InputError) as e:
        worldgen.Scene.from_toml(text, file="long.toml")
    message = str(e.value)
    assert len(message.encode()) <= 1000 + 64 and "\x1b" not in message and "long.toml" in message
    assert e.value.message == message


# --- build, bake, dense crops against OpenVDB's reader ------------------------------------------

@pytest.fixture(scope="module")
def small_build(tmp_path_factory):
    out = tmp_path_factory.mktemp("small") / "out"
    scene = worldgen.Scene.from_dict(SMALL, file=str(out.parent / "small.toml"))
    stages = []
    report = worldgen.build(scene, out, progress=lambda stage, f: stages.append((stage, f)))
    return scene, out, report, stages


def test_build_writes_the_volumes_and_reports(small_build):
    scene, out, report, stages = small_build
    assert (out / "puff.vdb").exists()
    assert report["volumes"][0]["name"] == "puff" and report["volumes"][0]["active_voxels"] > 1000
    assert stages and all(0.0 <= f <= 1.0 for _, f in stages)


def test_dense_crop_equals_what_openvdb_reads(small_build):
    vdb = pytest.importorskip("pyopenvdb")
    scene, out, _, _ = small_build
    world = worldgen.bake(scene)
    crop = world.dense("puff")
    dens = crop["density"]
    nz, ny, nx = dens.shape
    assert (nx, ny, nz) == (40, 20, 40)
    assert crop["bounds"] == ((-400.0, 100.0, -400.0), (400.0, 500.0, 400.0))
    grid = vdb.read(str(out / "puff.vdb"), "density")
    ref = np.zeros((nx, ny, nz), dtype=np.float32)
    grid.copyToArray(ref, ijk=(0, 0, 0))  # ref[i, j, k] = voxel (i, j, k)
    assert dens.max() > 0.1
    assert np.array_equal(dens, ref.transpose(2, 1, 0))
    # (pyopenvdb reads no int32 grids: type and material are checked where density is non-zero)
    assert ((crop["type"] == 4) == (dens > 0)).all(), "cloud (type 4) exactly where there is density"
    # a sub-box: the same voxels, its world bounds from the lattice
    sub = world.dense("puff", lo=(10, 5, 12), hi=(30, 15, 20))
    assert np.array_equal(sub["density"], dens[12:20, 5:15, 10:30])
    assert sub["bounds"] == ((-200.0, 200.0, -160.0), (200.0, 400.0, 0.0))
    with pytest.raises(KeyError, match="no volume"):
        world.dense("nothing")


def test_bricked_build_reads_back_as_one_volume(tmp_path):
    """build(bricks=True) writes DIR/<name>/ bricks; read_dense of its bricks.toml is the
    in-memory bake's dense crop exactly (density, type, material), over the whole lattice and
    over a crop that straddles bricks; read_dense of an in-memory build's .vdb is too."""
    doc = copy.deepcopy(SMALL)
    doc["material"].append({"name": "ground", "color": [0.3, 0.3, 0.2]})
    doc["volume"] = [
        {"name": "ground", "kind": "terrain", "min": [0.0, 0.0, 0.0], "max": [3000.0, 500.0, 2600.0], "voxel_size": 10.0,
         "texel_size": 150.0, "base_height": 200.0, "material": "ground", "detail": {"amplitude": 90.0}},
        {"name": "deck", "kind": "cloud_layer", "min": [-100.0, 150.0, -100.0], "max": [3100.0, 420.0, 2700.0], "voxel_size": 13.0,
         "material": "cloud"},
    ]
    scene = worldgen.Scene.from_dict(doc, file=str(tmp_path / "bricks.toml"))
    report = worldgen.build(scene, tmp_path / "bricks", bricks=True)
    worldgen.build(scene, tmp_path / "whole", bricks=False)
    assert [v["bricks"] for v in report["volumes"]] == [4, 4]
    deck = tomllib.loads((tmp_path / "bricks" / "deck" / "bricks.toml").read_text())
    assert deck["brick_blocks"] == 16
    world = worldgen.bake(scene)
    for name in ("ground", "deck"):
        ref = world.dense(name)
        got = worldgen.read_dense(tmp_path / "bricks" / name / "bricks.toml")
        assert got["bounds"] == ref["bounds"] and got["voxel_size"] == ref["voxel_size"]
        for grid in ("density", "type", "material"):
            assert np.array_equal(got[grid], ref[grid]), f"{name} {grid}"
        assert got["density"].max() > 0.4
        # a crop across a brick boundary (256 voxels for the ground, 128 for the deck: its bricks
        # halve to fit half the budget beside the ground's parts)
        (x0, z0, x1, z1) = (240, 200, 280, 258) if name == "ground" else (100, 100, 140, 200)
        sub = worldgen.read_dense(tmp_path / "bricks" / name / "bricks.toml", lo=(x0, 3, z0), hi=(x1, 20, z1))
        for grid in ("density", "type", "material"):
            assert np.array_equal(sub[grid], ref[grid][z0:z1, 3:20, x0:x1]), f"{name} {grid} crop"
        assert sub["density"].max() > 0.0
        one = worldgen.read_dense(tmp_path / "whole" / f"{name}.vdb", lo=(0, 0, 0), hi=tuple(reversed(ref["density"].shape)))
        for grid in ("density", "type", "material"):
            assert np.array_equal(one[grid], ref[grid]), f"{name}.vdb {grid}"
    (tmp_path / "junk.vdb").write_bytes(b"not a vdb")
    with pytest.raises(worldgen.InputError, match="junk.vdb"):
        worldgen.read_dense(tmp_path / "junk.vdb")


# --- render: numpy equals the file, progress, cancellation ------------------------------------

def test_render_to_numpy_equals_the_exr_file(tmp_path):
    oiio = pytest.importorskip("OpenImageIO")
    scene = worldgen.Scene.from_dict(SMALL, file=str(tmp_path / "small.toml"))
    calls = []
    img = worldgen.render(scene, progress=lambda s, f: calls.append(threading.get_ident()))
    assert img.shape == (32, 48, 3) and img.dtype == np.float32
    report = worldgen.render(scene, tmp_path / "small.exr")
    assert report["spp"] == 2
    ref = oiio.ImageBuf(str(tmp_path / "small.exr")).get_pixels(oiio.FLOAT)
    assert np.array_equal(img, ref)
    assert img.max() > 0.05, "the cloud and the sky are lit"
    assert set(calls) <= {threading.get_ident()}, "callbacks run on the calling thread"


def test_render_cancelled_by_the_callback(tmp_path):
    scene = worldgen.Scene.from_dict(SMALL, file=str(tmp_path / "small.toml"))
    seen = []

    first = []

    def after_first_pass(stage, fraction):
        # a 96 × 64 pass takes milliseconds: a second into the sampling, passes are done
        seen.append((stage, fraction))
        if stage.startswith("render") and not first:
            first.append(time.perf_counter())
        return bool(first) and time.perf_counter() - first[0] > 1.0

    t0 = time.perf_counter()
    img = worldgen.render(scene, width=96, height=64, spp=65536, progress=after_first_pass)
    assert time.perf_counter() - t0 < 60, seen
    assert img.shape == (64, 96, 3) and np.isfinite(img).all() and img.max() > 0
    with pytest.raises(worldgen.Cancelled):
        worldgen.render(scene, width=96, height=64, spp=65536, progress=lambda s, f: True)  # during the bake


def test_ctrl_c_stops_a_render(tmp_path):
    code = textwrap.dedent(f"""
        import os, signal, sys, threading, time, worldgen
        sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})
        from test_module import SMALL
        scene = worldgen.Scene.from_dict(SMALL, file={str(tmp_path / 's.toml')!r})
        # Python installs its Ctrl-C handler only where SIGINT was not ignored at its start, and
        # a background job of a non-interactive shell starts with it ignored: install it here
        signal.signal(signal.SIGINT, signal.default_int_handler)
        threading.Timer(1.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        t0 = time.perf_counter()
        try:
            worldgen.render(scene, width=128, height=96, spp=65536)
        except KeyboardInterrupt:
            print("interrupted after", round(time.perf_counter() - t0, 1))
            sys.exit(3)
        sys.exit(0)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert float(proc.stdout.split()[-1]) < 30


# --- weather: SPEC §7a's values, stepping frame by frame -------------------------------------

def test_thermodynamics_at_specs_points():
    T, qv, qc = worldgen.thermo.saturation_adjustment(293.15, 0.020, 0.0, 100000.0)
    assert T == pytest.approx(296.906, abs=1e-3)
    assert qv == pytest.approx(0.018493, abs=1e-6) and qc == pytest.approx(0.001507, abs=1e-6)
    assert qv + qc == pytest.approx(0.020, abs=1e-15), "water conserved"
    # the paper's mechanism: saturated parcels at 0 °C and 20 °C mixed in equal parts condense
    qs0, qs20 = (worldgen.thermo.saturation_mixing_ratio(T, 100000.0) for T in (273.15, 293.15))
    T, qv, qc = worldgen.thermo.saturation_adjustment(283.15, 0.5 * (qs0 + qs20), 0.0, 100000.0)
    assert qc == pytest.approx(0.000659, abs=2e-6) and T == pytest.approx(284.792, abs=2e-3)


def test_simulation_stepped_frame_by_frame_equals_one_run(tmp_path):
    text = (ROOT / "scenes" / "orographic.toml").read_text().replace("../data/ridge.png", str(ROOT / "data" / "ridge.png"))
    doc = tomllib.loads(text)
    doc["simulation"].update(cell_size=1000.0, duration=600.0, output_interval=300.0)
    scene = worldgen.Scene.from_dict(doc, file=str(tmp_path / "oro.toml"))
    for frames in (1, 2):
        rep = worldgen.simulate(scene, tmp_path / "stepped", frames=frames)
        assert rep["last_frame"] == frames
    worldgen.simulate(scene, tmp_path / "once", frames=2)
    for name in ("frame_0002.vdb", "frame_0002.json", "precipitation.exr"):
        assert (tmp_path / "stepped" / name).read_bytes() == (tmp_path / "once" / name).read_bytes(), name


def test_build_options_up_axis_and_nanovdb(tmp_path):
    vdb = pytest.importorskip("pyopenvdb")
    scene = worldgen.Scene.from_dict(SMALL, file=str(tmp_path / "small.toml"))
    worldgen.build(scene, tmp_path / "y")
    worldgen.build(scene, tmp_path / "z", up_axis="z", nanovdb=True)
    wy = np.array(vdb.read(str(tmp_path / "y" / "puff.vdb"), "density").transform.indexToWorld((3, 4, 5)))
    wz = np.array(vdb.read(str(tmp_path / "z" / "puff.vdb"), "density").transform.indexToWorld((3, 4, 5)))
    assert np.allclose(wz, [wy[0], -wy[2], wy[1]]), "z up: (x, y, z) → (x, −z, y)"
    assert (tmp_path / "z" / "puff.nvdb").exists() and not (tmp_path / "y" / "puff.nvdb").exists()
    with pytest.raises(worldgen.InputError, match="up_axis"):
        worldgen.build(scene, tmp_path / "x", up_axis="x")


def test_grid_noise_equals_pointwise_noise():
    """One call per grid (the lattice-coherent rows) against perlin3 in double at the same points."""
    origin, step, shape = (-3.5, 0.25, 7.0), (0.03, 0.5, 0.2), (37, 4, 3)
    g = worldgen.noise.perlin3_grid(origin, step, shape, seed=5)
    assert g.shape == (3, 4, 37) and g.dtype == np.float32
    i = np.arange(37, dtype=np.float32)
    for k in range(3):
        for j in range(4):
            x = (np.float32(origin[0]) + i * np.float32(step[0])).astype(np.float64)
            y = np.full(37, np.float32(origin[1]) + np.float32(j) * np.float32(step[1]), dtype=np.float64)
            z = np.full(37, np.float32(origin[2]) + np.float32(k) * np.float32(step[2]), dtype=np.float64)
            assert np.abs(g[k, j] - worldgen.noise.perlin3(x, y, z, seed=5)).max() < 2e-6
    fbm = worldgen.noise.FractalParams()
    fbm.frequency = 0.03
    fg = worldgen.noise.fractal3_grid(fbm, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (20, 2, 2), seed=5)
    xs, ys, zs = (a.astype(np.float32).ravel() for a in np.meshgrid(np.arange(20.0), np.arange(2.0), np.arange(2.0), indexing="xy"))
    ref = worldgen.noise.fractal3(fbm, xs, ys, zs, seed=5).reshape(2, 20, 2).transpose(2, 0, 1)
    assert np.abs(fg - ref).max() < 2e-5
    assert worldgen.noise.simd_target() in ("AVX3", "AVX3_DL", "AVX2", "SSE4")


@pytest.mark.parametrize("simd", ["avx2", "avx512"])
def test_noise_bit_for_bit_on_each_simd_path(simd):
    """The library tool and the module, both forced onto one SIMD path by WG_SIMD, agree bit
    for bit; the path is the one asked (AVX-512 only where the CPU has it)."""
    code = textwrap.dedent(f"""
        import sys, numpy as np, worldgen
        sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})
        from test_module import library_noise
        rng = np.random.default_rng(4)
        pts = rng.uniform(-50, 50, size=(37, 3)).astype(np.float32).astype(np.float64)
        ref = np.array(library_noise(pts, 9))
        x, y, z = (np.ascontiguousarray(pts[:, a]).astype(np.float32) for a in range(3))
        assert np.array_equal(worldgen.noise.perlin3(x, y, z, seed=9).astype(np.float64), ref[:, 0])
        f = worldgen.noise.fractal3(worldgen.noise.FractalParams(), x, y, z, seed=9)
        assert np.array_equal(f.astype(np.float64), ref[:, 2])
        print(worldgen.noise.simd_target())
    """)
    env = dict(os.environ, WG_SIMD=simd)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    has512 = "avx512f" in pathlib.Path("/proc/cpuinfo").read_text()
    assert proc.stdout.split()[-1] == ("AVX3" if simd == "avx512" and has512 else "AVX2" if simd == "avx2" else proc.stdout.split()[-1])
