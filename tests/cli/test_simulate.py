"""`worldgen simulate` end to end (SPEC.md §7a): the orographic example rains more on the
windward slope than in the lee, rain lands on the terrain and the map sums to the water taken
out of the air, masses that never meet or mix unsaturated make no cloud while saturated ones
that meet do, the same files come out of 1 and 2 threads and of a run stopped and resumed,
and bad keys exit 2 naming them."""
import json
import math
import os
import pathlib
import re
import select
import signal
import struct
import subprocess
import time
import tomllib

import numpy as np
import pyopenvdb as vdb
import pytest
import toml
from osgeo import gdal

from conftest import ROOT, WORLDGEN, run

gdal.UseExceptions()


def scene_file(tmp_path, src, edit=None, name="scene.toml"):
    """A copy of a scene (file or TOML text) with edits applied, file paths made absolute."""
    if isinstance(src, pathlib.Path):
        doc, base = tomllib.loads(src.read_text()), src.parent
    else:
        doc, base = tomllib.loads(src), tmp_path
    for v in doc.get("volume", []):
        if "heightmap" in v:
            v["heightmap"] = str((base / v["heightmap"]).resolve())
    if edit:
        edit(doc)
    path = tmp_path / name
    path.write_text(toml.dumps(doc))
    return path


def thin_orographic(doc):
    """The orographic example on a 2 km slice (4 cells) instead of 4 km: the same flow, half the cost."""
    doc["simulation"]["min"][2], doc["simulation"]["max"][2] = -1000.0, 1000.0


def read_exr(path):
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(str(path))
    assert buf.spec().get_string_attribute("worldgen:units") == "mm"
    return buf.get_pixels(oiio.FLOAT)[:, :, 0].astype(np.float64)


def dense(path, name, shape):
    grid = vdb.read(str(path), name)
    a = np.zeros(shape, dtype=np.float32)
    grid.copyToArray(a, ijk=(0, 0, 0))
    return a


def read_ply_points(path):
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode()
    n = int(next(line.split()[2] for line in header.splitlines() if line.startswith("element vertex")))
    props = [line.split()[2] for line in header.splitlines() if line.startswith("property float")]
    assert "element face" not in header
    return props, np.frombuffer(data[end:], dtype="<f4").reshape(n, len(props))


@pytest.fixture(scope="module")
def orographic(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("orographic")
    scene = scene_file(tmp, ROOT / "scenes" / "orographic.toml", thin_orographic)
    out = tmp / "out"
    proc = run("simulate", scene, "--out", out, "--report", tmp / "report.json", check=True)
    return out, tomllib.loads(scene.read_text()), json.loads((tmp / "report.json").read_text()), proc


def ridge_height(x):
    """data/ridge.png through scenes/orographic.toml: 1500 cos²(π x / 60 km) for |x| < 30 km."""
    return np.where(np.abs(x) < 30000.0, 1500.0 * np.cos(np.pi * x / 60000.0) ** 2, 0.0)


def test_orographic_rain_falls_on_the_windward_slope(orographic):
    out, doc, report, _ = orographic
    mm = read_exr(out / "precipitation.exr")      # rows along z, columns along x
    assert mm.shape == (4, 240)
    cell = doc["simulation"]["cell_size"]
    x = doc["simulation"]["min"][0] + (np.arange(240) + 0.5) * cell
    per_x = mm.mean(axis=0)
    windward = per_x[(x > -30000) & (x < 0)].mean()
    lee = per_x[(x > 0) & (x < 30000)].mean()
    upwind_plain = per_x[x < -32000].mean()
    print(f"[orographic] 2 h: windward slope {windward:.2f} mm, lee slope {lee:.2f} mm, upwind plain {upwind_plain:.3f} mm")
    assert windward > 2.0 * lee, f"windward {windward:.2f} mm vs lee {lee:.2f} mm: no rain shadow"
    assert windward > 1.0, "the windward slope gets a real shower"
    assert upwind_plain < 0.05 * windward, "the plain before the ridge stays nearly dry"
    assert report["max_water_drift"] <= 1e-12


def test_water_is_conserved_and_the_map_sums_to_the_water_removed(orographic):
    out, doc, _, _ = orographic
    cell = doc["simulation"]["cell_size"]
    logs = sorted(out.glob("frame_*.json"))
    assert len(logs) == 25  # frame 0 and one every 5 minutes for 2 hours
    for f in logs:
        w = json.loads(f.read_text())["water"]
        aloft = w["vapour_kg"] + w["cloud_kg"] + w["rain_aloft_kg"]
        residual = abs(aloft + w["collected_kg"] - w["net_inflow_kg"] - w["start_kg"]) / w["start_kg"]
        assert residual <= 1e-12 and w["relative_drift"] <= 1e-12, f.name
    last = json.loads(logs[-1].read_text())
    collected = last["water"]["collected_kg"]
    assert collected > 0
    # the cells' moist processes sub-step at most physics_time_step (2.5 s by default)
    assert last["physics_substeps"] == math.ceil(last["dt"] / 2.5 - 1e-9)
    # the map is in mm: 1 kg on a cell² column is 1 / cell² mm; float32 pixels
    assert read_exr(out / "precipitation.exr").sum() * cell * cell == pytest.approx(collected, rel=1e-5)
    # and it grew by each frame's precipitated kg
    assert sum(json.loads(f.read_text())["frame_kg"]["precipitated"] for f in logs) == pytest.approx(collected, rel=1e-9)


def test_rain_lands_on_the_terrain_never_inside_it(orographic):
    out, doc, _, _ = orographic
    mm = read_exr(out / "precipitation.exr")
    assert (mm >= 0).all()
    props, drops = read_ply_points(out / "rain_0024.ply")
    assert props == ["x", "y", "z", "vx", "vy", "vz", "diameter"]
    assert len(drops) > 1000
    xyz = drops[:, :3]
    diameter = drops[:, 6]
    lo, hi = np.array(doc["simulation"]["min"]), np.array(doc["simulation"]["max"])
    assert (xyz >= lo - 1e-3).all() and (xyz <= hi + 1e-3).all()
    # the heightmap is sampled at 250 m texels and interpolated bilinearly: within 2 m of the cos²
    assert (xyz[:, 1] >= ridge_height(xyz[:, 0].astype(np.float64)) - 2.0).all(), "a drop below the ground"
    # Marshall–Palmer sizes: exponential in each cell with mean 1/λ = R^0.21 / 4.1 mm, which is
    # 0.094 … 0.64 mm for rain rates of 0.01 … 100 mm/h; over many cells a mixture of
    # exponentials, whose standard deviation is at least its mean (1 − 3/√N for sampling)
    assert (diameter > 0).all()
    mean = float(diameter.mean())
    assert 0.01 ** 0.21 / 4.1 < mean < 100 ** 0.21 / 4.1, f"mean diameter {mean} mm"
    assert diameter.std() / mean > 1.0 - 3.0 / np.sqrt(len(diameter)), "exponential sizes: std ≥ mean"


def test_frames_hold_the_promised_grids(orographic):
    out, doc, _, _ = orographic
    grid = vdb.readAllGridMetadata(str(out / "frame_0024.vdb"))
    names = sorted(g.name for g in grid)
    assert names == ["density", "q_c", "q_r", "q_v", "temperature", "tracer_maritime", "velocity"]
    meta = {g.name: g for g in grid}
    assert "cell-centred" in meta["velocity"]["worldgen:staggering"]
    shape = (240, 20, 4)
    qc = dense(out / "frame_0024.vdb", "q_c", shape)
    density = dense(out / "frame_0024.vdb", "density", shape)
    T = dense(out / "frame_0024.vdb", "temperature", shape)
    assert qc.max() > 1e-4
    # density = 3 × cloud water in g/m³ (ρ₀ between 0.4 and 1.25 kg/m³ in this domain)
    ratio = density[qc > 1e-5] / (3000.0 * qc[qc > 1e-5])
    assert (ratio > 0.4).all() and (ratio < 1.25).all()
    # the air cools with height: the domain's floor is about 290 K, 10 km up about 230 K
    fluid = T > 0
    col = T[200, :, 0]
    assert col[0] == pytest.approx(290.15, abs=3.0) and col[-1] == pytest.approx(290.15 - 6.5 * 9.75, abs=6.0)
    assert fluid.sum() < T.size, "the ridge's cells are solid (no air)"


def test_frame_logs_state_the_energy_the_wind_and_the_courant_number(orographic):
    out, doc, _, _ = orographic
    sim = doc["simulation"]
    cell, shape = sim["cell_size"], (240, 20, 4)
    logs = [json.loads(f.read_text()) for f in sorted(out.glob("frame_*.json"))]
    last = logs[-1]
    # energy_J is Σ (c_p T + L_v q_v + g y) ρ₀ V over the air's cells, y above the floor: made
    # here from the frame's own temperature and vapour and ρ₀ of SPEC §7a's base state, built
    # by quadrature from its equations: the background's θ̄(y) = T (p₀ / p)^κ, T = T_s − Γ y,
    # p = p_s (T / T_s)^(g / (R_d Γ)); then dπ/dy = −g / (c_p θ̄) from π_s = (p_s / p₀)^κ,
    # p = p₀ π^(1/κ), ρ₀ = p / (R_d θ̄ π). (κ = 0.2875 is not R_d / c_p = 0.2861: the closed form
    # p / (R_d T) alone is 0.2 % off.) The model integrates π over its 500 m rows, 4e-5 from
    # the quadrature; leaving out the latent term moves the sum by 2.4 %, the height term by 14 %.
    T = dense(out / "frame_0024.vdb", "temperature", shape).astype(np.float64)
    qv = dense(out / "frame_0024.vdb", "q_v", shape).astype(np.float64)
    Rd, cp, Lv, g, kappa, p0 = 287.0, 1003.0, 2.5e6, 9.81, 0.2875, 100000.0
    Ts, lapse, ps = sim["temperature"], sim["lapse_rate"] * 1e-3, sim.get("surface_pressure", 100000.0)

    def theta_bar(y):
        Tb = Ts - lapse * y
        return Tb * (ps * (Tb / Ts) ** (g / (Rd * lapse)) / p0) ** -kappa

    fine = np.linspace(0.0, shape[1] * cell, 200001)
    inv = 1.0 / theta_bar(fine)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(fine))])
    y = (np.arange(shape[1]) + 0.5) * cell
    pi = (ps / p0) ** kappa - g / cp * np.interp(y, fine, integral)
    rho = p0 * pi ** (1.0 / kappa) / (Rd * theta_bar(y) * pi)
    fluid = T > 0
    e = ((cp * T + Lv * qv + g * y[None, :, None]) * rho[None, :, None] * cell ** 3)[fluid].sum()
    assert e == pytest.approx(last["energy_J"], rel=1e-4), (e, last["energy_J"])
    # max_wind is the fastest face of the frame's steps: at least the 12 m/s blowing in, and at
    # least every component of the frame's cell-centred wind (each a mean of two faces)
    vel = vdb.read(str(out / "frame_0024.vdb"), "velocity")
    v = np.zeros(shape + (3,), np.float32)
    vel.copyToArray(v, ijk=(0, 0, 0))
    assert np.abs(v).max() <= last["max_wind"] * (1 + 1e-6)
    for f in range(1, len(logs) - 1):
        a, b = logs[f], logs[f + 1]
        assert 12.0 <= a["max_wind"] < 60.0, a
        # the Courant number is the most any cell sends out in a step over its mass, on the
        # wind each step starts with (the last step's of the frame before): through its fastest
        # face at least, through three faces at most (what goes out came in); ρ₀ of a cell and
        # its faces differ by under 5 % at 500 m cells
        fastest = a["max_wind"] * min(a["dt"], b["dt"]) / cell
        assert max(a["courant"], b["courant"]) >= 0.95 * fastest
        assert b["courant"] <= 3.0 * 1.05 * max(a["max_wind"], b["max_wind"]) * b["dt"] / cell
        it = b["solver_iterations"]
        assert 1 <= it["mean"] <= it["max"] and it["unconverged_steps"] == 0, b


def test_precipitation_png_is_16_bit(orographic):
    out, _, _, _ = orographic
    data = (out / "precipitation.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">IIB", data[16:25]) == (240, 4, 16)


TWO_MASSES = """
[world]
seed = 3
[simulation]
min = [0.0, 0.0, 0.0]
max = [16000.0, 2000.0, 1000.0]
cell_size = 250.0
duration = 1200.0
output_interval = 300.0
lateral = "periodic"
temperature = {bg_t}
lapse_rate = 6.5
relative_humidity = {bg_rh}
[[volume]]
name = "west"
kind = "air_mass"
min = [{west_min}, 0.0, 0.0]
max = [{west_max}, 2000.0, 1000.0]
temperature = {west_t}
relative_humidity = {west_rh}
[[volume]]
name = "east"
kind = "air_mass"
min = [{east_min}, 0.0, 0.0]
max = [{east_max}, 2000.0, 1000.0]
temperature = {east_t}
relative_humidity = {east_rh}
"""


def two_masses(tmp_path, name, **kw):
    scene = scene_file(tmp_path, TWO_MASSES.format(**kw), name=name + ".toml")
    out = tmp_path / name
    run("simulate", scene, "--out", out, check=True)
    shape = (64, 8, 4)
    return {g: dense(out / "frame_0004.vdb", g, shape) for g in ("q_c", "tracer_west", "tracer_east")}


def test_masses_that_never_meet_make_no_cloud(tmp_path):
    # a moist, cool mass and a dry, warmer one with the same virtual temperature (so that neither
    # runs under the other), 6 km of still air between them of that virtual temperature too:
    # T_v = T (1 + 0.61 q_v) = 284.35 K for 283.15 K at 90 %, 283.90 K at 30 %, 283.53 K at 60 %.
    # Masses of one virtual temperature could not make cloud had they met (the moist one would
    # mix with drier air), so this is the scene file's side: they stay apart and nothing
    # condenses. The contrast, the same two masses making cloud when side by side and none when
    # apart, is the model's test TwoMassesMakeCloudOnlyWhereTheyMeet (no gravity there, so that
    # nothing is lifted).
    f = two_masses(tmp_path, "apart", bg_t=283.53, bg_rh=0.6, west_min=1000.0, west_max=5000.0, west_t=283.15, west_rh=0.9,
                   east_min=11000.0, east_max=15000.0, east_t=283.90, east_rh=0.3)
    assert f["q_c"].max() == 0.0
    assert (f["tracer_west"] * f["tracer_east"]).max() < 1e-4, "they never share a cell"
    assert f["tracer_west"][:24].max() > 0.99 and f["tracer_east"][40:].max() > 0.99


@pytest.mark.parametrize("rh", [0.35, 0.97])
def test_a_mixture_that_stays_unsaturated_makes_no_cloud(tmp_path, rh):
    # a warm and a cool mass side by side: the cool one runs under the warm one and they mix
    # along the front. At 35 % humidity every mixture and every lifted parcel (at most 2 km, the
    # domain's depth, against a lifting condensation level near 2.8 km) stays unsaturated; the
    # same flow at 97 % condenses (the control: the check can fail).
    f = two_masses(tmp_path, f"rh{rh}", bg_t=284.15, bg_rh=rh, west_min=0.0, west_max=8000.0, west_t=286.15, west_rh=rh,
                   east_min=8000.0, east_max=16000.0, east_t=282.15, east_rh=rh)
    mixed = (f["tracer_west"] > 0.1) & (f["tracer_east"] > 0.1)
    assert mixed.sum() > 50, "the masses did meet and mix"
    if rh < 0.5:
        assert f["q_c"].max() == 0.0
    else:
        assert (f["q_c"] > 1e-5).sum() > 20 and f["q_c"][mixed].max() > 1e-4


SMALL = dict(edit=lambda d: (thin_orographic(d), d["simulation"].update(duration=900.0)))


@pytest.mark.parametrize("physics_step,substeps", [(0.0, 1), (4.0, 3)])
def test_physics_time_step_sets_the_moist_sub_steps(tmp_path, physics_step, substeps):
    """A 10 s step: physics_time_step 0 is one step of the moist processes, 4 s makes three."""
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml",
                       lambda d: (thin_orographic(d), d["simulation"].update(duration=300.0, time_step=10.0,
                                                                              physics_time_step=physics_step)))
    run("simulate", scene, "--out", tmp_path / "o", check=True)
    log = json.loads((tmp_path / "o" / "frame_0001.json").read_text())
    assert log["dt"] == 10.0 and log["physics_substeps"] == substeps


def test_same_files_with_one_and_two_threads(tmp_path):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", SMALL["edit"])
    for t in (1, 2):
        run("simulate", scene, "--out", tmp_path / f"t{t}", "--threads", t, check=True)
    names = sorted(p.name for p in (tmp_path / "t1").iterdir())
    assert "precipitation.exr" in names and "rain_0003.ply" in names and "simulation.state" in names
    for n in names:
        assert (tmp_path / "t1" / n).read_bytes() == (tmp_path / "t2" / n).read_bytes(), n


def test_a_stopped_run_resumes_to_the_same_bytes(tmp_path):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", SMALL["edit"])
    run("simulate", scene, "--out", tmp_path / "whole", check=True)
    # Ctrl-C after the first frame, then the same command again
    out = tmp_path / "stopped"
    proc = subprocess.Popen([str(WORLDGEN), "simulate", str(scene), "--out", str(out), "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (out / "frame_0001.json").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "resume" in err
    assert not (out / "frame_0003.vdb").exists()
    again = run("simulate", scene, "--out", out, check=True)
    assert "resuming after frame" in again.stderr
    for n in sorted(p.name for p in (tmp_path / "whole").iterdir()):
        assert (out / n).read_bytes() == (tmp_path / "whole" / n).read_bytes(), n


def test_a_state_of_another_scene_is_refused(tmp_path):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", lambda d: (SMALL["edit"](d), d["simulation"].update(duration=300.0)))
    out = tmp_path / "out"
    run("simulate", scene, "--out", out, check=True)
    changed = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml",
                         lambda d: (SMALL["edit"](d), d["simulation"].update(duration=300.0, relative_humidity=0.4)), name="changed.toml")
    proc = run("simulate", changed, "--out", out)
    assert proc.returncode == 2 and "simulation.state" in proc.stderr and "--restart" in proc.stderr
    assert run("simulate", changed, "--out", out, "--restart").returncode == 0


def test_render_writes_a_numbered_image_sequence(tmp_path):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml",
                       lambda d: (SMALL["edit"](d), d["simulation"].update(duration=600.0), d["render"].update(spp=1, max_depth=4)))
    run("simulate", scene, "--out", tmp_path / "out", "--render", "--width", 48, "--height", 27, check=True)
    for f in range(3):
        data = (tmp_path / "out" / f"frame_{f:04d}.png").read_bytes()
        assert struct.unpack(">II", data[16:24]) == (48, 27)


def test_render_shows_the_rain(tmp_path):
    """The display drops are spheres in --render: the same run without them (max_rain_drops = 0)
    renders frame 0 (no rain yet) the same, and the rainy last frame differently."""
    import OpenImageIO as oiio
    images = {}
    for drops in (0, 100000):
        scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml",
                           lambda d, drops=drops: (SMALL["edit"](d), d["simulation"].update(max_rain_drops=drops, drop_radius=120.0),
                                                   d["render"].update(spp=1, max_depth=4)), name=f"drops{drops}.toml")
        out = tmp_path / f"drops{drops}"
        run("simulate", scene, "--out", out, "--render", "--width", 96, "--height", 54, check=True)
        images[drops] = [oiio.ImageBuf(str(out / f"frame_{f:04d}.png")).get_pixels(oiio.FLOAT) for f in range(4)]
        if drops:
            _, xyz = read_ply_points(out / "rain_0003.ply")
            assert len(xyz) > 100, "it rains by the last frame"
            assert not (out / "rain_0000.ply").exists() or len(read_ply_points(out / "rain_0000.ply")[1]) == 0
    # the drops are for display: the frames' volumes are the same bytes
    assert (tmp_path / "drops0" / "frame_0003.vdb").read_bytes() == (tmp_path / "drops100000" / "frame_0003.vdb").read_bytes()
    assert np.array_equal(images[0][0], images[100000][0]), "no rain in frame 0"
    changed = np.abs(images[0][3] - images[100000][3]).max(axis=2) > 1e-3
    print(f"[rain render] frame 3: {changed.sum()} of {changed.size} pixels differ with the drops drawn")
    assert changed.sum() >= 5, f"{changed.sum()} pixels show rain"


def test_front_over_the_dem_writes_a_georeferenced_map(tmp_path):
    # the domain starts one 1 km cell east of the terrain's west edge
    scene = scene_file(tmp_path, ROOT / "scenes" / "front.toml",
                       lambda d: (d["simulation"].update(duration=600.0, cell_size=1000.0), d["simulation"]["min"].__setitem__(0, -14000.0),
                                  d["volume"][0].update(voxel_size=200.0)))
    out = tmp_path / "out"
    run("simulate", scene, "--out", out, check=True)
    ds = gdal.Open(str(out / "precipitation.tif"))
    dem = gdal.Open(str(ROOT / "data" / "jacksboro_fault_dem.tif"))
    gt, dt = ds.GetGeoTransform(), dem.GetGeoTransform()
    # 1 km cells over the DEM's 30.0 km (403 texels): a pixel is 403 / 29.98 texels wide
    assert gt[1] == pytest.approx(dt[1] * dem.RasterXSize / 29.98, rel=2e-3)
    assert gt[5] < 0 and gt[5] == pytest.approx(dt[5] * dem.RasterYSize / 31.9, rel=3e-3), "north up: row 0 at the north (−z)"
    # the map starts one pixel east of the DEM's west edge, at its north edge
    assert gt[0] == pytest.approx(dt[0] + gt[1], abs=1e-9) and gt[3] == pytest.approx(dt[3], abs=1e-9)
    assert (ds.RasterXSize, ds.RasterYSize) == (29, 32)
    assert "4326" in ds.GetProjection() or "WGS 84" in ds.GetProjection()
    assert ds.GetRasterBand(1).ReadAsArray().shape == (32, 29)


def test_an_air_mass_given_by_potential_temperature(tmp_path):
    # θ = 300 K at the floor, where p = p₀ (π = 1): T = 300 K there, falling 6.5 K/km
    text = """
[simulation]
min = [0.0, 0.0, 0.0]
max = [4000.0, 2000.0, 1000.0]
cell_size = 250.0
duration = 60.0
output_interval = 60.0
surface_pressure = 100000.0
temperature = 290.0
[[volume]]
name = "mass"
kind = "air_mass"
min = [0.0, 0.0, 0.0]
max = [4000.0, 2000.0, 1000.0]
potential_temperature = 300.0
lapse_rate = 6.5
relative_humidity = 0.2
"""
    scene = scene_file(tmp_path, text)
    run("simulate", scene, "--out", tmp_path / "out", check=True)
    T = dense(tmp_path / "out" / "frame_0000.vdb", "temperature", (16, 8, 4))
    for j in (0, 3, 7):
        y = (j + 0.5) * 250.0
        assert T[5, j, 2] == pytest.approx(300.0 - 6.5e-3 * y, abs=0.02), f"row {j}"


BAD = [
    ("no simulation table", lambda d: d.pop("simulation"), "volume[1].kind"),
    ("zero cell size", lambda d: d["simulation"].update(cell_size=0.0), "simulation.cell_size"),
    ("cells too big for the domain", lambda d: d["simulation"].update(cell_size=5000.0), "simulation.cell_size"),
    ("Courant number above 2", lambda d: d["simulation"].update(cfl=3.0), "simulation.cfl"),
    ("negative physics step", lambda d: d["simulation"].update(physics_time_step=-1.0), "simulation.physics_time_step"),
    ("physics step too short", lambda d: d["simulation"].update(physics_time_step=1e-3), "simulation.physics_time_step"),
    ("negative pressure tolerance", lambda d: d["simulation"].update(pressure_tolerance=-1e-6), "simulation.pressure_tolerance"),
    ("unknown boundary", lambda d: d["simulation"].update(lateral="closed"), "simulation.lateral"),
    ("misspelled key", lambda d: d["simulation"].update(duraton=60.0), "simulation.duraton"),
    ("time step above the interval", lambda d: d["simulation"].update(time_step=600.0), "simulation.time_step"),
    ("humidity above 1", lambda d: d["volume"][1].update(relative_humidity=1.5), "volume[1].relative_humidity"),
    ("both temperatures", lambda d: d["volume"][1].update(potential_temperature=300.0), "volume[1].potential_temperature"),
    ("air mass with a voxel size", lambda d: d["volume"][1].update(voxel_size=10.0), "volume[1].voxel_size"),
    ("air mass outside the domain", lambda d: d["volume"][1].update(min=[70000.0, 0.0, -1000.0], max=[80000.0, 100.0, 1000.0]),
     "volume[1].min"),
    ("wind too strong", lambda d: d["volume"][1].update(wind=[400.0, 0.0, 0.0]), "volume[1].wind"),
    ("air mass colder than 100 K at its top", lambda d: d["volume"][1].update(max=[60000.0, 10000.0, 30000.0], lapse_rate=20.0),
     "volume[1].lapse_rate"),
    ("bad constant", lambda d: d["simulation"].update(constants={"cp": -1.0}), "simulation.constants.cp"),
    ("memory budget", lambda d: (d["world"].update(memory_budget_mib=1), d["simulation"].update(cell_size=100.0)), "simulation.cell_size"),
]


@pytest.mark.parametrize("what,edit,key", BAD, ids=[b[0] for b in BAD])
def test_bad_simulation_input_exits_2_naming_the_key(tmp_path, what, edit, key):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", edit)
    out = tmp_path / "out"
    proc = run("simulate", scene, "--out", out)
    assert proc.returncode == 2, proc.stderr
    assert key in proc.stderr and str(scene) in proc.stderr, proc.stderr
    assert not out.exists() or not any(out.glob("frame_*")), "nothing written"


def test_bad_options_exit_2(tmp_path):
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", thin_orographic)
    proc = run("simulate", scene, "--out", tmp_path / "o", "--frames", 2, "--duration", 60)
    assert proc.returncode == 2 and "excludes" in proc.stderr
    proc = run("simulate", ROOT / "scenes" / "cumulus_study.toml", "--out", tmp_path / "o")
    assert proc.returncode == 2 and "simulation" in proc.stderr


def coarse_orographic(d, duration=300.0):
    d["simulation"].update(cell_size=1000.0, duration=duration)


@pytest.mark.parametrize("option,frames", [(("--frames", 2), 2), (("--duration", 900), 3), (("--duration", 650), 3)])
def test_frames_and_duration_set_how_far_the_run_goes(tmp_path, option, frames):
    """--frames N reaches frame N; --duration S the frames that cover S seconds (a frame every
    output_interval, 300 s here); either overrides simulation.duration (300 s: one frame)."""
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", coarse_orographic)
    out = tmp_path / "o"
    run("simulate", scene, "--out", out, *option, check=True)
    assert sorted(p.name for p in out.glob("frame_*.json")) == [f"frame_{f:04d}.json" for f in range(frames + 1)]
    assert json.loads((out / f"frame_{frames:04d}.json").read_text())["time"] == pytest.approx(300.0 * frames)


def test_progress_is_a_bar_on_a_terminal_and_lines_in_a_log(tmp_path):
    import pty
    scene = scene_file(tmp_path, ROOT / "scenes" / "orographic.toml", lambda d: coarse_orographic(d, 1200.0))
    # to a pipe: a line a quarter
    lines = run("simulate", scene, "--out", tmp_path / "log", check=True).stderr.splitlines()
    quarters = [line for line in lines if line.startswith("simulate ")]
    assert quarters == [f"simulate {q}%" for q in (0, 25, 50, 75, 100)], lines
    assert sum(line.startswith("frame ") for line in lines) == 4, "the frames' lines between them"
    # to a terminal: one line redrawn with carriage returns, ending full
    master, slave = pty.openpty()
    proc = subprocess.Popen([str(WORLDGEN), "simulate", str(scene), "--out", str(tmp_path / "tty")], stdout=subprocess.DEVNULL,
                            stderr=slave)
    os.close(slave)
    chunks, deadline = [], time.time() + 300
    while time.time() < deadline:
        if not select.select([master], [], [], 1.0)[0]:
            if proc.poll() is not None:
                break
            continue
        try:
            data = os.read(master, 4096)
        except OSError:  # the terminal closed
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=60) == 0
    text = b"".join(chunks).decode()
    # the terminal turns each newline into \r\n: a redraw is a \r that no \n follows
    assert len(re.findall(r"\r(?!\n)simulate", text)) >= 3, text[-400:]
    assert "[" + "#" * 30 + "] 100%" in text, text[-400:]
    assert "simulate 25%" not in text


def test_up_axis_z_turns_frames_and_rain(tmp_path):
    """export.up_axis = "z": the frame's grids and rain in Blender's frame, (x, y, z) → (x, −z, y),
    values and transform alike; the --render frames (rendered from a y-up copy) unchanged."""
    outs = {}
    for up in ("y", "z"):
        (tmp_path / up).mkdir()
        scene = scene_file(tmp_path / up, ROOT / "scenes" / "orographic.toml",
                           lambda d, up=up: (d["simulation"].update(cell_size=1000.0, duration=2400.0, output_interval=2400.0),
                                             d.update(export={"up_axis": up})))
        out = tmp_path / up / "out"
        run("simulate", scene, "--out", out, "--render", "--width", "24", "--height", "14", "--spp", "1", check=True)
        outs[up] = out
    gy = vdb.read(str(outs["y"] / "frame_0001.vdb"), "velocity")
    gz = vdb.read(str(outs["z"] / "frame_0001.vdb"), "velocity")
    for ijk in [(0, 0, 0), (30, 4, 2), (119, 9, 3)]:
        a, b = np.array(gy.transform.indexToWorld(ijk)), np.array(gz.transform.indexToWorld(ijk))
        assert np.allclose(b, [a[0], -a[2], a[1]]), (ijk, a, b)
    box = gy.evalActiveVoxelBoundingBox()
    shape = tuple(int(box[1][a] - box[0][a] + 1) for a in range(3))
    vy = np.zeros(shape + (3,), np.float32)
    vz = np.zeros(shape + (3,), np.float32)
    gy.copyToArray(vy, ijk=box[0])
    gz.copyToArray(vz, ijk=box[0])
    assert np.abs(vy).max() > 1.0
    assert np.array_equal(vz, np.stack([vy[..., 0], -vy[..., 2], vy[..., 1]], axis=-1))
    _, dy = read_ply_points(outs["y"] / "rain_0001.ply")
    _, dz = read_ply_points(outs["z"] / "rain_0001.ply")
    assert len(dy) > 100, "rain after 40 minutes"
    assert np.array_equal(dz[:, :3], np.stack([dy[:, 0], -dy[:, 2], dy[:, 1]], axis=-1))
    assert np.array_equal(dz[:, 3:6], np.stack([dy[:, 3], -dy[:, 5], dy[:, 4]], axis=-1)), "velocities turned too"
    assert (outs["y"] / "frame_0001.png").read_bytes() == (outs["z"] / "frame_0001.png").read_bytes()
    assert not list(outs["z"].glob(".render_*")), "the render's y-up copy is removed"
