"""World Generator's analytic air (SPEC §6b) against Mitsuba 3 rendering the same air as a
layered heterogeneous grid.

Our side: `[atmosphere]` (sea level 250 m above the ground, the ceiling at 1.5 km) over a
Lambertian ground plane, a low sun, a black sky; the camera above the ceiling or inside the
air, looking down so that every camera ray meets the ground through the air. Mitsuba's side
(harness.py): a `heterogeneous` medium whose sigma_t is a 1 × N × 1 grid of layers (nearest
filter), each layer holding the layer average of the exponential profile, so that the optical
depth across every whole layer is exact and only the partial layers at a path's ends differ
(at most one layer, 3 m, of a 1.5 km column). Its `directional` sun carries what reaches the
ceiling: our sun's irradiance E is the irradiance at sea level in the open, so Mitsuba gets
E / T with T the sun's transmittance from min(sea_level, top) up to the ceiling
(render_job.cpp's convention, computed here in closed form, per channel).

Our air is horizontally unbounded; Mitsuba's box is ±BOX_HALF in x and z. With one texel in
x and z the width costs Mitsuba nothing (no memory, no extra tracking steps: a path's
tentative collisions depend only on the distance it travels inside the air), so the box is
made so wide (±200 km; the ground rectangle is ±1000 km) that a path from the imaged region
would cross a horizontal optical depth above 25 (red Rayleigh or Mie, along the ceiling,
where the air is thinnest) to reach a side: paths leaving it contribute nothing measurable.

Mitsuba's `blendphase` has one weight for all channels while Rayleigh's share of the
scattering differs from red to blue, so the air is compared in two parts: Rayleigh alone
(haze = 0: `rayleigh` phase, albedo 1, sigma_t per channel) and Mie alone (density = 0: grey,
HG g = 0.8, albedo 3.996 / 4.44). Mitsuba renders Rayleigh one channel at a time, each with
that channel's grey sigma_t (its volpath tracks a 3-channel grid by one channel per path, with
fireflies at full depth: see test_layered_grid_transmittance_matches_the_closed_form), and the
Rayleigh comparison is made channel by channel. The multipliers are exaggerated (Rayleigh
× 30, Mie × 100) so that a 1.5 km column is thick: camera-ray transmittance 0.04–0.53.

The agreement test is test_against_mitsuba.py's (8 × 8-pixel blocks of a 64 × 48 image, two
half-sample renders each side for the variances): per block |Δ| ≤ 4σ + rel·m_mitsuba, and the
mean of ours / mitsuba over the blocks the air dominates (our camera-ray transmittance below
DENSE_T: here every block) within mean_tol plus three standard errors; rel = 1 % and mean_tol
= 1.5 % for both integrators (raycast's single scattering of the air is stratified Monte Carlo
with exact shadow transmittances: it needs no looser allowance). Planted errors (the air's
density × 0.9, the haze × 0.9) must fail it in every channel compared. A closed-form check of
the layered grid (per-channel transmittance seen through it) comes first, as test_harness.py
does for the harness's other conventions.
"""
from __future__ import annotations

import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import harness
from test_against_mitsuba import compare as compare_blocks, read_exr, report

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen")).resolve()
THREADS = int(os.environ.get("MITSUBA_THREADS", "2"))
pytestmark = pytest.mark.slow  # about a minute on 2 cores

# the air of SPEC §6b at sea level (1/m) and its scale heights (m)
RAYLEIGH = np.array([5.802e-6, 13.558e-6, 33.1e-6])
MIE_S, MIE_T, MIE_G = 3.996e-6, 4.44e-6, 0.8
H_R, H_M = 8000.0, 1200.0

GROUND_Y = 0.0
SEA_LEVEL = 250.0       # the ground lies below sea level: the sun's irradiance E is not what it gets
TOP = 1500.0
LAYERS = 512            # layers between the ground and the ceiling, 2.9 m each
BOX_HALF = 2.0e5        # m: Mitsuba's air box spans ±this in x and z
SUN_DIR = [-0.8, 0.35, -0.6]  # low (19°): the air's light dominates and depends on it strongly
SUN_E = [3.0, 3.0, 3.0]       # W/m² at sea level in the open
GROUND_ALBEDO = 0.3
# above the ceiling (the camera rays enter the air) and inside the air (they start in it:
# Mitsuba's sensor gets the medium); every camera ray meets the ground within 20 km
CAMERAS = {
    "above": {"position": [3000.0, 2600.0, 3000.0], "look_at": [0.0, 0.0, 0.0], "up": [0, 1, 0],
              "fov": 40.0, "width": 64, "height": 48},
    "inside": {"position": [2000.0, 1300.0, 2000.0], "look_at": [0.0, 0.0, 0.0], "up": [0, 1, 0],
               "fov": 40.0, "width": 64, "height": 48},
}
SPP_FULL, SPP_SINGLE, SPP_RAYCAST = 512, 1024, 16  # per side (two renders of half each)
DENSE_T = 0.7           # blocks whose camera-ray transmittance (channel mean) is below this

# the two parts of the air: our multipliers
PARTS = {"rayleigh": {"density": 30.0, "haze": 0.0}, "mie": {"density": 0.0, "haze": 100.0}}


def column(y0: float, y1: float, H: float) -> float:
    """∫ exp(−(y − SEA_LEVEL)/H) dy over [y0, y1]."""
    return H * (math.exp(-(y0 - SEA_LEVEL) / H) - math.exp(-(y1 - SEA_LEVEL) / H))


def sea_level_transmittance(part: str, direction) -> np.ndarray:
    """Per channel: the transmittance from min(sea_level, top) up to the ceiling along the unit
    `direction` (render_job.cpp's rule for a sun's irradiance)."""
    d = np.asarray(direction, np.float64) / np.linalg.norm(direction)
    a = PARTS[part]
    y0 = min(SEA_LEVEL, TOP)
    tau = (RAYLEIGH * a["density"] * column(y0, TOP, H_R) + MIE_T * a["haze"] * column(y0, TOP, H_M)) / d[1]
    return np.exp(-tau)


def air_medium(part: str, channel: int | None = None) -> dict:
    """Mitsuba's medium for one part of the air: layer-averaged densities, nearest filter, one
    extra layer below the ground (the box's floor must not coincide with the ground). Rayleigh:
    sigma_t per channel (a 3-channel grid), or with `channel` that channel's grey sigma_t."""
    h = (TOP - GROUND_Y) / LAYERS
    edges = GROUND_Y + h * np.arange(-1, LAYERS + 1)  # layer j covers [edges[j], edges[j+1]]
    H = H_R if part == "rayleigh" else H_M
    avg = np.array([column(a, b, H) / h for a, b in zip(edges[:-1], edges[1:])], np.float32)
    m = {"density": avg.reshape(1, -1, 1), "origin": [-BOX_HALF, float(edges[0]), -BOX_HALF],
         "voxel": [2 * BOX_HALF, h, 2 * BOX_HALF], "filter": "nearest"}
    a = PARTS[part]
    if part == "rayleigh":
        sigma_t = RAYLEIGH * a["density"]
        m.update(sigma_t=sigma_t.tolist() if channel is None else float(sigma_t[channel]), albedo=1.0, phase="rayleigh")
    else:
        m.update(sigma_t=MIE_T * a["haze"], albedo=MIE_S / MIE_T, phase="hg", g=MIE_G)
    return m


def mitsuba_desc(part: str, camera: str, channel: int | None = None) -> dict:
    irradiance = np.asarray(SUN_E) / sea_level_transmittance(part, SUN_DIR)
    return {"camera": CAMERAS[camera], "sun": {"direction": SUN_DIR, "irradiance": irradiance.tolist()}, "sky": None,
            "ground": {"y": GROUND_Y, "albedo": [GROUND_ALBEDO] * 3}, "media": [air_medium(part, channel)]}


def scene_text(part: str, camera: str, max_depth: int, scale: float = 1.0) -> str:
    """Our scene; `scale` multiplies the part's multiplier (a planted error)."""
    a, cam = PARTS[part], CAMERAS[camera]
    return f"""
[world]
seed = 5
[camera]
position = {cam["position"]}
look_at = {cam["look_at"]}
fov = {cam["fov"]}
width = {cam["width"]}
height = {cam["height"]}
[render]
max_depth = {max_depth}
[sky]
zenith = [0.0, 0.0, 0.0]
horizon = [0.0, 0.0, 0.0]
[atmosphere]
density = {a["density"] * scale!r}
haze = {a["haze"] * scale!r}
sea_level = {SEA_LEVEL}
top = {TOP}
[[light]]
kind = "sun"
direction = {SUN_DIR}
irradiance = {SUN_E}
[[material]]
name = "ground"
color = {[GROUND_ALBEDO] * 3}
kd = 1.0
[[object]]
shape = "plane"
point = [0.0, {GROUND_Y}, 0.0]
normal = [0.0, 1.0, 0.0]
material = "ground"
"""


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("atmosphere")


def mitsuba_pair(part, camera, max_depth, spp):
    """Two renders at spp / 2 (seeds 1, 2). Rayleigh: channel c of each from a render with that
    channel's grey sigma_t (see test_layered_grid_... for why not the 3-channel grid)."""
    if part == "mie":
        desc = mitsuba_desc(part, camera)
        return [harness.render(desc, spp=spp // 2, max_depth=max_depth, seed=s, threads=THREADS) for s in (1, 2)]
    pair = []
    for s in (1, 2):
        image = np.zeros((CAMERAS[camera]["height"], CAMERAS[camera]["width"], 3), np.float32)
        for c in range(3):
            image[..., c] = harness.render(mitsuba_desc(part, camera, c), spp=spp // 2, max_depth=max_depth, seed=s, threads=THREADS)[..., c]
        pair.append(image)
    return pair


def ours_pair(work, part, camera, integrator, max_depth, spp, scale=1.0):
    """Two renders at spp / 2 (seeds 1, 2) and the camera-ray transmittance AOV."""
    tag = f"{part}_{camera}_{integrator}_{max_depth}_{scale}"
    scene = work / f"{tag}.toml"
    scene.write_text(scene_text(part, camera, max_depth, scale))
    images = []
    for seed in (1, 2):
        image = work / f"{tag}_{seed}.exr"
        args = [str(WORLDGEN), "render", str(scene), "-o", str(image), "--integrator", integrator,
                "--spp", str(max(spp // 2, 1)), "--seed", str(seed), "--threads", str(THREADS), "--aov", "transmittance"]
        proc = subprocess.run(args, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        images.append(read_exr(image)[..., :3])
    return images, read_exr(work / f"{tag}_1_transmittance.exr")[..., 0]


def compare(ours, theirs, trans, rel, mean_tol):
    """test_against_mitsuba's test with the air's dense blocks: transmittance below DENSE_T,
    most of the image."""
    return compare_blocks(ours, theirs, trans, rel, mean_tol, dense_below=DENSE_T, min_dense=24)


# what is compared: Rayleigh channel by channel (its σ differs 5.7× from red to blue and the
# low sun's light reaching the ceiling 30×: a channel mean would be mostly blue), the grey Mie
# by the channel mean as test_against_mitsuba.py does
CHANNELS = {"rayleigh": (("red", 0), ("green", 1), ("blue", 2)), "mie": (("channel mean", None),)}


def compare_channels(part, ours, theirs, trans, rel, mean_tol, label) -> list[bool]:
    """compare() for each of the part's channels (reported); whether each passes."""
    results = []
    for name, c in CHANNELS[part]:
        pick = (lambda x: x) if c is None else (lambda x, c=c: x[..., c:c + 1])
        results.append(report(f"{label}, {name}", compare([pick(x) for x in ours], [pick(x) for x in theirs], trans, rel, mean_tol)))
    return results


def check(work, part, camera, integrator, max_depth, spp, theirs, rel, mean_tol, planted=False):
    """Renders ours, compares, asserts a pass in every channel compared — and, if `planted`,
    that the air's multiplier × 0.9 fails in every one."""
    label = f"air ({part}, camera {camera}) {integrator}, max_depth {max_depth}"
    ours, trans = ours_pair(work, part, camera, integrator, max_depth, spp)
    assert all(compare_channels(part, ours, theirs, trans, rel, mean_tol, label))
    if planted:
        what = "density" if part == "rayleigh" else "haze"
        wrong, _ = ours_pair(work, part, camera, integrator, max_depth, spp, scale=0.9)
        passes = compare_channels(part, wrong, theirs, trans, rel, mean_tol, f"{label}, {what} × 0.9 (must fail)")
        assert not any(passes), f"a 10 % {what} error went unnoticed in {[n for (n, _), ok in zip(CHANNELS[part], passes) if ok]}"


@pytest.mark.parametrize("form", ["rgb_grid", "grey_per_channel"])
def test_layered_grid_transmittance_matches_the_closed_form(form):
    """The harness's layered air (voxel triple, layer averages; sigma_t per channel as one
    3-channel grid or as three grey renders): a camera under the air looking up through it at
    a unit sky sees exp(−τ) per channel, τ the exponential's column / d_y (max_depth 1:
    transmittance only). The 3-channel grid is right but Mitsuba's volpath tracks it by one
    channel per path with spectral weights, whose variance at full depth (fireflies: a block's
    relative σ up to 0.48 in blue at 128 spp, against 0.012 for grey tracking) is why the
    comparisons render Rayleigh channel by channel."""
    part = "rayleigh"
    cam = {"position": [0.0, -50.0, 0.0], "look_at": [600.0, 550.0, 0.0], "up": [0, 1, 0], "fov": 2.0, "width": 8, "height": 8}
    spp = 16384 if form == "rgb_grid" else 8192

    def image(seed):
        if form == "rgb_grid":
            desc = {"camera": cam, "sun": None, "sky": [1.0, 1.0, 1.0], "ground": None, "media": [air_medium(part)]}
            return harness.render(desc, spp=spp, max_depth=1, seed=seed, threads=THREADS).astype(np.float64)
        out = np.zeros((cam["height"], cam["width"], 3))
        for c in range(3):
            desc = {"camera": cam, "sun": None, "sky": [1.0, 1.0, 1.0], "ground": None, "media": [air_medium(part, c)]}
            out[..., c] = harness.render(desc, spp=spp, max_depth=1, seed=seed, threads=THREADS)[..., c]
        return out

    a, b = image(3), image(4)
    # the expected pixel means, from a 16 × 16 sub-grid of directions per pixel
    h = (TOP - GROUND_Y) / LAYERS
    sub = (np.arange(16) + 0.5) / 16
    px = (np.arange(cam["width"])[:, None] + sub[None, :]).reshape(-1)
    py = (np.arange(cam["height"])[:, None] + sub[None, :]).reshape(-1)
    d = harness.pixel_directions(cam, px[None, :], py[:, None])  # [py, px, 3]
    tau = RAYLEIGH[None, None, :] * PARTS[part]["density"] * column(GROUND_Y - h, TOP, H_R) / d[..., 1:2]
    want = np.exp(-tau).reshape(cam["height"], 16, cam["width"], 16, 3).mean(axis=(1, 3)).mean(axis=(0, 1))
    # the image mean per channel; its variance from the two halves, pixel by pixel
    got = ((a + b) / 2).mean(axis=(0, 1))
    sigma = np.sqrt((((a - b) ** 2) / 4).sum(axis=(0, 1))) / (a.shape[0] * a.shape[1])
    err, tol = np.abs(got - want), 4 * sigma + 5e-4 * want
    print(f"\nlayered air ({form}) seen from below: mitsuba {got}, closed form {want}, relative σ {sigma / want}, "
          f"|Δ| / (4σ + 0.05 %) {err / tol}")
    assert np.all(err <= tol), (got, want, tol)


@pytest.mark.parametrize("part", ["rayleigh", "mie"])
def test_volpath_full_depth_agrees_with_mitsuba(work, part):
    theirs = mitsuba_pair(part, "above", -1, SPP_FULL)
    check(work, part, "above", "volpath", -1, SPP_FULL, theirs, rel=0.01, mean_tol=0.015, planted=True)


@pytest.mark.parametrize("part", ["rayleigh", "mie"])
def test_single_scattering_of_both_integrators_agrees_with_mitsuba(work, part):
    theirs = mitsuba_pair(part, "above", 2, SPP_SINGLE)
    check(work, part, "above", "volpath", 2, SPP_SINGLE, theirs, rel=0.01, mean_tol=0.015)
    check(work, part, "above", "raycast", 2, SPP_RAYCAST, theirs, rel=0.01, mean_tol=0.015, planted=True)


@pytest.mark.parametrize("part", ["rayleigh", "mie"])
def test_a_camera_inside_the_air_agrees_with_mitsuba(work, part):
    theirs = mitsuba_pair(part, "inside", -1, SPP_FULL)
    check(work, part, "inside", "volpath", -1, SPP_FULL, theirs, rel=0.01, mean_tol=0.015)
    theirs = mitsuba_pair(part, "inside", 2, SPP_SINGLE)
    check(work, part, "inside", "raycast", 2, SPP_RAYCAST, theirs, rel=0.01, mean_tol=0.015)
