"""The physical sky, the camera's exposure and tone, and the air, end to end: bad keys exit 2
naming the file, the key and what is allowed; the sun below the horizon; the sun reddening
toward sunset; exposure touching the PNG only; and the aerial perspective of the default
scene measured against the same scene without its [atmosphere]."""
import json
import math
import re
import textwrap
import tomllib

import numpy as np
import pytest

from conftest import ROOT, run


def oiio():
    return pytest.importorskip("OpenImageIO")


def read_image(path):
    """PNG (uint8 values) or EXR (linear float radiance) → numpy array (height, width, channels)."""
    io = oiio()
    buf = io.ImageBuf(str(path))
    assert not buf.has_error, buf.geterror()
    if str(path).endswith(".png"):
        return buf.get_pixels(io.UINT8).astype(np.float64)
    return buf.get_pixels(io.FLOAT).astype(np.float64)


def srgb_to_linear(v):
    c = np.asarray(v, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def sun_log(stderr):
    """The render's log line about the sun: (elevation, azimuth, whole line)."""
    m = re.search(r"^.*the sun at elevation (-?[\d.]+)°, azimuth (-?[\d.]+)°.*$", stderr, re.MULTILINE)
    assert m, f"no sun line in the log:\n{stderr}"
    return float(m.group(1)), float(m.group(2)), m.group(0)


GROUND = """
[[material]]
name = "grey"
color = [0.5, 0.5, 0.5]
kd = 1.0

[[object]]
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "grey"
"""

# a camera above the grey plane looking slightly down: sky in the top half, ground below
CAMERA = """
[camera]
position = [0.0, 5.0, -6.0]
look_at  = [0.0, 4.0, 10.0]
width = 48
height = 27
"""

PHYSICAL = """
[sky]
model = "physical"
sun_direction = [0.3, 1.0, -0.2]
"""

PLACE = """
[sky]
model = "physical"
latitude = 45.0
longitude = 7.0
date = 2026-06-21
time = 12:00:00
"""

SUN = '\n[[light]]\nkind = "sun"\ndirection = [0.3, 1.0, -0.2]\n'


def physical_with(*lines, base=PHYSICAL):
    return base + "".join(line + "\n" for line in lines)


# (what, scene text, what the message must contain: the key path and the range or the remedy)
BAD = [
    ("turbidity above the range", CAMERA + physical_with("turbidity = 11.0") + GROUND, ["sky.turbidity", "[1, 10]", "11"]),
    ("turbidity not a number", CAMERA + physical_with('turbidity = "x"') + GROUND, ["sky.turbidity", "number"]),
    ("latitude above 90", CAMERA + PLACE.replace("latitude = 45.0", "latitude = 95.0") + GROUND,
     ["sky.latitude", "[-90, 90]", "95"]),
    ("month 13", CAMERA + PLACE.replace("date = 2026-06-21", 'date = "2026-13-01"') + GROUND, ["sky.date", "[1, 12]", "13"]),
    ("30 February", CAMERA + PLACE.replace("date = 2026-06-21", 'date = "2026-02-30"') + GROUND, ["sky.date", "[1, 28]", "30"]),
    ("hour 25", CAMERA + PLACE.replace("time = 12:00:00", 'time = "25:00"') + GROUND, ["sky.time", "23:59", "25"]),
    ("utc offset above 14", CAMERA + physical_with("utc_offset = 15", base=PLACE) + GROUND, ["sky.utc_offset", "[-14, 14]"]),
    ("place without its time", CAMERA + PLACE.replace("time = 12:00:00\n", "") + GROUND,
     ["sky.time", "latitude, longitude, date and time"]),
    ("sun given twice in the sky", CAMERA + physical_with("sun_direction = [0.0, 1.0, 0.0]", base=PLACE) + GROUND,
     ["sky.sun_direction", "not both"]),
    ("sun given by the sky and the light", CAMERA + PHYSICAL + SUN + GROUND, ["light[0].direction", "remove one"]),
    ("physical with zenith", CAMERA + physical_with("zenith = [0.1, 0.2, 0.5]") + GROUND, ["sky.zenith", '"gradient"']),
    ("physical with two sun lights", CAMERA + '[sky]\nmodel = "physical"\n' + SUN + SUN.replace("0.3", "-0.3") + GROUND,
     ["light[1].kind", "one sun"]),
    ("physical with a sun's irradiance", CAMERA + '[sky]\nmodel = "physical"\n' + SUN + "irradiance = [3.0, 3.0, 3.0]\n" + GROUND,
     ["light[0].irradiance", "sun_scale"]),
    ("physical without a sun", CAMERA + '[sky]\nmodel = "physical"\n' + GROUND, ["sky.model", "sun_direction", "latitude"]),
    ("ground albedo above 1", CAMERA + physical_with("ground_albedo = [0.2, 1.2, 0.2]") + GROUND,
     ["sky.ground_albedo[1]", "[0, 1]"]),
    ("physical keys on a gradient sky", CAMERA + '[sky]\nmodel = "gradient"\nturbidity = 3.0\n' + GROUND, ["sky.turbidity", "unknown key"]),
    ("exposure above the range", CAMERA + "exposure = 40.0\n" + PHYSICAL + GROUND, ["camera.exposure", "[-30, 30]", '"auto"', "40"]),
    # the value may be a number or "auto": the message should say both
    ("exposure an unknown word", CAMERA + 'exposure = "bright"\n' + PHYSICAL + GROUND,
     ["camera.exposure", '"auto"', "[-30, 30]", "bright"]),
    ("unknown tone curve", CAMERA + 'tone = "filmic"\n' + PHYSICAL + GROUND, ["camera.tone", '"none"', '"aces"', "filmic"]),
    ("negative air density", CAMERA + PHYSICAL + "[atmosphere]\ndensity = -1.0\n" + GROUND, ["atmosphere.density", "[0, 100]", "-1"]),
    ("haze above the range", CAMERA + PHYSICAL + "[atmosphere]\nhaze = 101.0\n" + GROUND, ["atmosphere.haze", "[0, 100]"]),
    ("unknown atmosphere key", CAMERA + PHYSICAL + "[atmosphere]\nfog = 1.0\n" + GROUND, ["atmosphere.fog", "unknown key"]),
]


@pytest.mark.parametrize("what,text,needles", BAD, ids=[b[0] for b in BAD])
def test_bad_sky_camera_or_air_exits_2_and_writes_nothing(tmp_path, what, text, needles):
    scene = tmp_path / "s.toml"
    scene.write_text(textwrap.dedent(text))
    image = tmp_path / "out.png"
    proc = run("render", scene, "-o", image, "--report", tmp_path / "r.json", "--aov", "depth")
    assert proc.returncode == 2, f"{what}: exit {proc.returncode}\n{proc.stderr}"
    assert str(scene) in proc.stderr, f"{what}: the message does not name the file:\n{proc.stderr}"
    for needle in needles:
        assert needle in proc.stderr, f"{what}: the message does not say {needle!r}:\n{proc.stderr}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"], "nothing written"


# ---------------------------------------------------------------------------------------------
# the sun below the horizon

NIGHT = CAMERA + """
[sky]
model = "physical"
latitude = 36.3
longitude = -84.2
date = 2026-09-20
time = 02:00:00
utc_offset = -4
""" + GROUND


def test_sun_below_the_horizon_renders_a_dim_twilight_sky(tmp_path):
    scene = tmp_path / "night.toml"
    scene.write_text(NIGHT)
    proc = run("render", scene, "-o", tmp_path / "n.exr", "--spp", "2", check=True)
    elevation, azimuth, line = sun_log(proc.stderr)
    assert str(scene) in line
    assert "below the horizon" in line
    # 2 a.m. EDT, half an hour after solar midnight: the sun about lat + dec − 90 ≈ −53° low, due north-ish
    assert -55.0 < elevation < -49.0 and (azimuth < 40.0 or azimuth > 320.0), line
    exr = read_image(tmp_path / "n.exr")
    assert np.isfinite(exr).all(), "no NaN or inf"
    assert exr.min() >= 0.0
    assert exr.max() < 1e-4, f"dim: no sun, a sky e^(elevation/2°) dark (max {exr.max():.3g})"
    assert exr.mean() > 0.0 and (exr[:5] > 0).all(), "not black: the twilight sky is there"
    # with the exposure fixed at 0 the display image is dark (ACES, the physical sky's default)
    scene.write_text(NIGHT.replace("height = 27", "height = 27\nexposure = 0"))
    proc = run("render", scene, "-o", tmp_path / "n.png", "--spp", "2", "--report", tmp_path / "r.json", check=True)
    assert "below the horizon" in proc.stderr
    assert json.loads((tmp_path / "r.json").read_text())["exposure_ev"] == 0.0
    assert read_image(tmp_path / "n.png").max() <= 1.0
    # auto exposure stays within the range a scene may set (±30 EV): the night stays dark
    scene.write_text(NIGHT)
    run("render", scene, "-o", tmp_path / "a.png", "--spp", "2", "--report", tmp_path / "a.json", check=True)
    assert json.loads((tmp_path / "a.json").read_text())["exposure_ev"] == 30.0
    assert read_image(tmp_path / "a.png").mean() < 0.02
    # an EXR has no display exposure
    run("render", scene, "-o", tmp_path / "e.exr", "--spp", "1", "--report", tmp_path / "e.json", check=True)
    assert json.loads((tmp_path / "e.json").read_text())["exposure_ev"] is None


# ---------------------------------------------------------------------------------------------
# the sun reddens toward sunset

def looking_down(elevation_deg, extra=""):
    e = math.radians(elevation_deg)
    return f"""
[camera]
position = [0.0, 10.0, 0.0]
look_at  = [0.0, 0.0, 0.01]
width = 48
height = 27

[sky]
model = "physical"
sun_direction = [0.0, {math.sin(e):.6f}, {-math.cos(e):.6f}]
{extra}
""" + GROUND


def ground_red_over_blue(tmp_path, elevation, extra="", tag="all"):
    scene = tmp_path / f"{tag}{elevation}.toml"
    scene.write_text(looking_down(elevation, extra))
    proc = run("render", scene, "-o", tmp_path / f"{tag}{elevation}.exr", "--spp", "2", check=True)
    assert abs(sun_log(proc.stderr)[0] - elevation) < 0.01
    px = read_image(tmp_path / f"{tag}{elevation}.exr")[:, :, :3].reshape(-1, 3)
    assert np.isfinite(px).all() and (px > 0).all()
    m = px.mean(axis=0)
    return m[0] / m[2], m


def test_the_sun_reddens_toward_sunset(tmp_path):
    """Grey Lambertian ground seen from above. The sun's own light (sky_scale = 0) reddens
    strongly as it sets (measured R/B 1.55, 2.39, 16.6 at 60°, 20°, 5°). The ground lit by sun
    and sky together is redder at 20° and 5° than at 60° (1.13, 1.25, 1.21), but not
    monotonically: at 5° the blue sky gives about 4× the sun's light on a horizontal plane,
    as it does outdoors, so sun + sky R/B peaks near 10°."""
    elevations = (60, 20, 5)
    sun = [ground_red_over_blue(tmp_path, e, "sky_scale = 0.0", "sun")[0] for e in elevations]
    assert sun[0] > 1.0, f"even a high sun is a little warm in Mitsuba's RGB: {sun}"
    assert sun[1] > 1.2 * sun[0] and sun[2] > 2.0 * sun[1], f"the sun reddens toward sunset: R/B {sun}"
    both = [ground_red_over_blue(tmp_path, e)[0] for e in elevations]
    assert both[1] > 1.04 * both[0] and both[2] > 1.04 * both[0], f"the lit ground warms toward sunset: R/B {both}"
    means = [ground_red_over_blue(tmp_path, e)[1].mean() for e in elevations]
    assert means[0] > means[1] > means[2], f"and darkens: {means}"


# ---------------------------------------------------------------------------------------------
# exposure and tone

EXPOSED = CAMERA + """
[sky]
model = "physical"
sun_direction = [0.5, 0.7, 0.4]
""" + GROUND


def render_exposed(tmp_path, name, exposure, ext, tone='"none"'):
    text = EXPOSED
    camera = "height = 27"
    if exposure is not None:
        camera += f"\nexposure = {exposure}"
    if tone is not None:
        camera += f"\ntone = {tone}"
    scene = tmp_path / f"{name}.toml"
    scene.write_text(text.replace("height = 27", camera))
    image, report = tmp_path / f"{name}.{ext}", tmp_path / f"{name}.json"
    run("render", scene, "-o", image, "--spp", "2", "--report", report, check=True)
    return read_image(image), json.loads(report.read_text())


def test_exposure_scales_the_png_and_leaves_the_exr_alone(tmp_path):
    png0, rep0 = render_exposed(tmp_path, "ev0", "0.0", "png")
    png1, rep1 = render_exposed(tmp_path, "ev1", "1.0", "png")
    assert rep0["exposure_ev"] == 0.0 and rep1["exposure_ev"] == 1.0
    lin0, lin1 = srgb_to_linear(png0[:, :, :3]), srgb_to_linear(png1[:, :, :3])
    ok = (png0[:, :, :3] >= 24) & (png1[:, :, :3] <= 250)  # away from the 8-bit steps and the clip at 1
    assert ok.mean() > 0.5, "most of the image is usable"
    ratio = lin1[ok] / lin0[ok]
    assert abs(np.median(ratio) - 2.0) < 0.02, f"one EV is ×2 in linear terms: median {np.median(ratio):.4f}"
    assert np.abs(ratio - 2.0).max() < 0.2, "every unclipped pixel within the 8-bit quantisation"

    exr0, _ = render_exposed(tmp_path, "ev0", "0.0", "exr")
    exr1, _ = render_exposed(tmp_path, "ev1", "1.0", "exr")
    exr_aces, _ = render_exposed(tmp_path, "aces", "-3.0", "exr", tone='"aces"')
    assert exr0.tobytes() == exr1.tobytes() == exr_aces.tobytes(), "EXR holds the radiance: no exposure, no tone"
    # the PNG at EV 0 and tone "none" is the EXR's radiance, sRGB-encoded
    assert np.abs(srgb_to_linear(png0[:, :, :3]) - np.clip(exr0[:, :, :3], 0, 1)).max() < 0.01


def test_auto_exposure_maps_the_log_average_to_middle_grey(tmp_path):
    png, rep = render_exposed(tmp_path, "auto", None, "png", tone=None)  # the physical sky's defaults: auto, ACES
    ev = rep["exposure_ev"]
    assert math.isfinite(ev) and -30.0 <= ev <= 30.0
    explicit, _ = render_exposed(tmp_path, "auto_str", '"auto"', "png", tone=None)
    assert explicit.tobytes() == png.tobytes(), '"auto" is the default'
    # docs: the log-average luminance, the brightest 1 % left out, maps to 0.18
    exr, _ = render_exposed(tmp_path, "auto", None, "exr", tone=None)
    rgb = exr[:, :, :3].reshape(-1, 3)
    lum = np.sort(rgb @ np.array([0.2126, 0.7152, 0.0722]))
    keep = len(lum) - len(lum) * 10 // 1000
    kept = np.minimum(lum, lum[keep - 1])[:keep]
    log_average = np.exp(np.log(1e-6 + kept).mean()) - 1e-6
    assert abs(ev - math.log2(0.18 / log_average)) < 0.01, f"exposure_ev {ev} against {math.log2(0.18 / log_average)}"
    # and the ACES curve keeps the image off the clip: the sky is bright, not white
    assert png.max() < 255 or (png >= 255).mean() < 0.02
    assert 60 < png.mean() < 200


# ---------------------------------------------------------------------------------------------
# aerial perspective: the haze of the default scene measured

def camera_ray_y(camera, width, height):
    """The y component of each pixel's (centre) camera ray: the pinhole of render/camera.cpp,
    fov vertical."""
    p, look, up = (np.array(camera.get(k, d), dtype=np.float64)
                   for k, d in (("position", None), ("look_at", None), ("up", [0.0, 1.0, 0.0])))
    w = (look - p) / np.linalg.norm(look - p)
    u = np.cross(w, up)
    u /= np.linalg.norm(u)
    v = np.cross(u, w)
    half_h = math.tan(math.radians(camera.get("fov", 45.0)) / 2.0)
    half_w = half_h * width / height
    sx = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * half_w
    sy = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * half_h
    d = w[None, None, :] + sx[None, :, None] * u + sy[:, None, None] * v
    return d[..., 1] / np.linalg.norm(d, axis=-1)


def without_atmosphere(text):
    """The scene text with its [atmosphere] table removed and relative height maps made
    absolute (the copy lives elsewhere)."""
    out, skip = [], False
    for line in text.splitlines():
        header = re.match(r"\s*\[\[?([^\]]+)\]\]?", line)
        if header:
            skip = header.group(1).strip() == "atmosphere"
        if not skip:
            out.append(line)
    assert len(out) < len(text.splitlines()), "the scene had an [atmosphere]"
    scenes = ROOT / "scenes"
    return re.sub(r'(heightmap\s*=\s*)"([^"]+)"', lambda m: f'{m.group(1)}"{(scenes / m.group(2)).resolve().as_posix()}"',
                  "\n".join(out) + "\n")


@pytest.fixture(scope="module")
def haze_renders(tmp_path_factory):
    """The default scene with and without its air: 160 × 90, raycast, 2 spp, with depth and
    transmittance AOVs."""
    out = tmp_path_factory.mktemp("haze")
    original = ROOT / "scenes" / "default.toml"
    text = original.read_text()
    assert "[atmosphere]" in text
    (out / "no_air.toml").write_text(without_atmosphere(text))
    images = {}
    for name, scene in (("air", original), ("no_air", out / "no_air.toml")):
        proc = run("render", scene, "-o", out / f"{name}.exr", "--width", "160", "--height", "90", "--spp", "2",
                   "--integrator", "raycast", "--aov", "depth,transmittance", check=True)
        assert sun_log(proc.stderr)[0] > 0.0, "a day scene"
        images[name] = {k: read_image(out / f"{name}{suffix}.exr") for k, suffix in
                        (("rgb", ""), ("depth", "_depth"), ("trans", "_transmittance"))}
    camera = tomllib.loads(text)["camera"]
    return images, camera_ray_y(camera, 160, 90)


def haze_bands(images, ray_y, name, sky_from=None):
    """Clear terrain pixels (hit, below the horizon, no cloud in front: transmittance 1 without
    the air) in 5 distance bands of equal pixel count; the sky colour just above the horizon."""
    img = images[name]
    rgb, depth = img["rgb"][:, :, :3], img["depth"][:, :, 0]
    clear = images["no_air"]["trans"][:, :, 0] > 0.99
    sky_px = (depth == 0) & clear & (ray_y > 0.0) & (ray_y < 0.03)
    terrain = (depth > 0) & clear & (ray_y < 0.0)
    assert sky_px.sum() > 100 and terrain.sum() > 2000
    sky = images[sky_from or name]["rgb"][:, :, :3][sky_px].mean(axis=0)
    d = depth[terrain]
    edges = np.quantile(d, np.linspace(0.0, 1.0, 6))
    bands = [terrain & (depth >= lo) & (depth <= hi) for lo, hi in zip(edges[:-1], edges[1:])]
    return sky, bands, edges


def test_default_scene_haze_grows_with_distance(haze_renders, capsys):
    """Aerial perspective, L = L₀·T + L_sky·(1 − T): each clear terrain pixel of the render
    with air is a blend of the same pixel without air and the horizon sky, and the blend's
    weight grows with distance and matches 1 − the camera ray's transmittance.

    The single-image formulation (each band's mean colour approaches the horizon sky's from
    near to far) is printed, not asserted: the terrain itself changes colour with distance
    (forest and lake near, cloud shadows at 7–10 km, rock and snow ridges beyond 10 km), which
    breaks the monotony with air and without alike (see the numbers)."""
    images, ray_y = haze_renders
    sky, bands, edges = haze_bands(images, ray_y, "air")
    air, no_air = images["air"]["rgb"][:, :, :3], images["no_air"]["rgb"][:, :, :3]
    assert np.isfinite(air).all() and np.isfinite(no_air).all()
    assert (images["air"]["depth"] == images["no_air"]["depth"]).all(), "the same geometry"

    weights, one_minus_t = [], []
    with capsys.disabled():
        print(f"\nhorizon sky with air {sky.round(4)}")
    for i, band in enumerate(bands):
        l1, l0 = air[band], no_air[band]
        x = sky[None, :] - l0
        w = float((x * (l1 - l0)).sum() / (x * x).sum())  # least squares: l1 − l0 ≈ w (sky − l0)
        weights.append(w)
        one_minus_t.append(1.0 - float(images["air"]["trans"][:, :, 0][band].mean()))
        with capsys.disabled():
            print(f"band {i} {edges[i] / 1000:5.1f}–{edges[i + 1] / 1000:5.1f} km: blend weight {w:.3f}, "
                  f"1 − T {one_minus_t[-1]:.3f}")
    assert all(b > a for a, b in zip(weights, weights[1:])), f"haze grows with distance: {weights}"
    assert weights[0] > 0.03 and weights[-1] > weights[0] + 0.08, weights
    assert np.allclose(weights, one_minus_t, atol=0.03), f"the image's haze is the air's opacity: {weights} vs {one_minus_t}"
    # without the air the camera rays to clear terrain are not attenuated at all
    no_air_t = [float(images["no_air"]["trans"][:, :, 0][b].mean()) for b in bands]
    assert min(no_air_t) > 0.999, no_air_t

    # the single-image measure: distance of each band's mean colour to the horizon sky, relative
    rel = {}
    for name in ("air", "no_air"):
        sky_n, bands_n, _ = haze_bands(images, ray_y, name)
        rgb = images[name]["rgb"][:, :, :3]
        rel[name] = [float(np.linalg.norm(rgb[b].mean(axis=0) - sky_n) / np.linalg.norm(sky_n)) for b in bands_n]
        with capsys.disabled():
            print(f"{name}: horizon sky {sky_n.round(4)}, |band − sky| / |sky| near → far "
                  + " ".join(f"{r:.3f}" for r in rel[name]))
    # the weaker trend it does show: the far band comes nearer the sky with the air than without
    assert rel["air"][-1] / rel["air"][0] < rel["no_air"][-1] / rel["no_air"][0] - 0.05, rel
