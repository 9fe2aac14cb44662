"""World Generator's renderers against Mitsuba 3 on the same scenes (SPEC §6a).

Three scenes, each baked by `worldgen build` from a scene file and handed to Mitsuba through
harness.py (its conventions are proven in test_harness.py): a homogeneous box over a diffuse
ground, a cumulus from our own model, and a cloud deck (trilinear density) over a diffuse
ground; a sun, a uniform sky (or none), one grey medium material.

The test, per 8 × 8-pixel block b of a 64 × 48 image: each side renders two independent
images at N/2 samples (seeds 1 and 2); their mean is the estimate, and the per-pixel halves'
difference gives its variance (var(mean) = (a − b)²/4, summed over the block's pixels / 64²).
The block passes when |m_ours − m_mitsuba| ≤ 4·sqrt(var_ours + var_mitsuba) + rel·m_mitsuba,
with `rel` the stated allowance for what is not noise: 1 % for volpath (full depth and
depth 2), 3 % for raycast's single scattering under the sun alone, 10 % per block for
raycast's sky quadrature; and over the blocks the medium dominates, the mean ratio within
1.5 % (volpath) or 2 % (raycast), plus three of its standard
errors (from the same block variances).
A planted 5 % error in our albedo (σ_s × 0.95 at fixed σ_t) must fail the same test.
"""
from __future__ import annotations

import os
import pathlib
import subprocess
import tomllib

import numpy as np
import pytest

import harness

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLDGEN = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen")).resolve()
THREADS = int(os.environ.get("MITSUBA_THREADS", "2"))
BLOCK = 8
pytestmark = pytest.mark.slow  # about two minutes on 2 cores; the test command runs it

SUN = {"direction": [-0.5, 0.7, -0.3], "irradiance": [3.0, 3.0, 3.0]}
SKY = [0.3, 0.45, 0.6]
GROUND_ALBEDO = [0.4, 0.4, 0.4]

# name → (volume table, camera, medium: sigma_t per unit density, albedo, g), filter
SCENES = {
    "box": ("""
[[volume]]
name = "v"
kind = "constant"
min = [-40.0, 5.0, -40.0]
max = [40.0, 55.0, 40.0]
voxel_size = 2.0
density = 1.0
""", ([0.0, 60.0, -150.0], [0.0, 30.0, 0.0]), (0.1, 0.9, 0.5), "nearest"),
    "cumulus": ("""
[[volume]]
name = "v"
kind = "cumulus"
min = [-60.0, 10.0, -60.0]
max = [60.0, 90.0, 60.0]
voxel_size = 2.0
clouds = 1
blob_count = 30
radius = [8.0, 22.0]
flat_base = true
base_height = 15.0
noise_amplitude = 3.0
turbulence_amplitude = 2.0
noise_frequency = 0.1
B = 0.8
max_density = 1.0
k = 0.7
""", ([0.0, 60.0, -160.0], [0.0, 35.0, 0.0]), (0.2, 0.99, 0.85), "nearest"),
    "deck": ("""
[[volume]]
name = "v"
kind = "cloud_layer"
min = [-200.0, 40.0, -200.0]
max = [200.0, 100.0, 200.0]
voxel_size = 4.0
y0 = 45.0
y1 = 95.0
lower = 15.0
upper = 20.0
n_lower = 1.5
n_upper = 0.7
coverage = 0.1
density = 1.0
[volume.fbm]
octaves = 4
lacunarity = 2.0
H = 0.5
frequency = 0.012
""", ([0.0, 220.0, 330.0], [0.0, 60.0, 0.0]), (0.25, 0.99, 0.85), "trilinear"),
}


def scene_text(name: str, max_depth: int, sky: bool, albedo_scale: float = 1.0) -> str:
    volume, (position, look_at), (sigma_t, albedo, g), filt = SCENES[name]
    sigma_s = sigma_t * albedo * albedo_scale
    sky_rgb = SKY if sky else [0.0, 0.0, 0.0]
    return f"""
[world]
seed = 5
[camera]
position = {position}
look_at = {look_at}
fov = 40.0
width = 64
height = 48
[render]
max_depth = {max_depth}
filter = "{filt}"
[sky]
zenith = {sky_rgb}
horizon = {sky_rgb}
[[light]]
kind = "sun"
direction = {SUN["direction"]}
irradiance = {SUN["irradiance"]}
[[material]]
name = "cloud"
sigma_s = {sigma_s!r}
sigma_a = {sigma_t - sigma_s!r}
phase_g = {g}
[[material]]
name = "ground"
color = {GROUND_ALBEDO}
[[object]]
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "ground"
""" + volume


def read_exr(path) -> np.ndarray:
    import OpenImageIO as oiio  # Debian's python3-openimageio
    buf = oiio.ImageBuf(str(path))
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or px.size == 0:
        raise RuntimeError(f"{path}: {buf.geterror()}")
    return np.asarray(px, np.float32)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("mitsuba")


_descs: dict = {}


def mitsuba_desc(work, name: str, sky: bool) -> dict:
    """The Mitsuba description of scene `name`: our baked density grid, camera, sun, sky, ground."""
    if name not in _descs:
        text = scene_text(name, -1, True)
        (work / f"{name}.toml").write_text(text)
        out = work / f"{name}_build"
        proc = subprocess.run([str(WORLDGEN), "build", str(work / f"{name}.toml"), "--out", str(out)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        sc = tomllib.loads(text)
        v = sc["volume"][0]
        dims = np.ceil((np.array(v["max"]) - np.array(v["min"])) / v["voxel_size"]).astype(int)
        grid = harness.read_density_vdb(out / "v.vdb", extent="lattice", dims=tuple(dims))
        _, _, (sigma_t, albedo, g), filt = SCENES[name]
        cam = sc["camera"]
        _descs[name] = {
            "camera": {"position": cam["position"], "look_at": cam["look_at"], "up": [0, 1, 0], "fov": cam["fov"],
                       "width": cam["width"], "height": cam["height"]},
            "sun": SUN, "ground": {"y": 0.0, "albedo": GROUND_ALBEDO},
            "media": [{"density": grid["density"], "origin": grid["origin"], "voxel": grid["voxel"], "sigma_t": sigma_t,
                       "albedo": albedo, "g": g, "filter": filt}],
        }
    return dict(_descs[name], sky=SKY if sky else None)


def mitsuba_pair(work, name, max_depth, sky, spp):
    desc = mitsuba_desc(work, name, sky)
    return [harness.render(desc, spp=spp, max_depth=max_depth, seed=s, threads=THREADS) for s in (1, 2)]


def ours_pair(work, name, integrator, max_depth, sky, spp, albedo_scale=1.0, aov=False):
    tag = f"{name}_{integrator}_{max_depth}_{int(sky)}_{albedo_scale}"
    scene = work / f"{tag}.toml"
    scene.write_text(scene_text(name, max_depth, sky, albedo_scale))
    images = []
    for seed in (1, 2):
        image = work / f"{tag}_{seed}.exr"
        args = [str(WORLDGEN), "render", str(scene), "-o", str(image), "--integrator", integrator, "--spp", str(spp), "--seed", str(seed)]
        if aov:
            args += ["--aov", "transmittance"]
        proc = subprocess.run(args, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        images.append(read_exr(image)[..., :3])
    trans = read_exr(work / f"{tag}_1_transmittance.exr")[..., 0] if aov else None
    return images, trans


def block_stats(pair):
    """Per-block mean (luminance-free: the channel mean) and the variance of that mean."""
    a, b = (np.asarray(x, np.float64).mean(axis=2) for x in pair)
    h, w = a.shape
    shape = (h // BLOCK, BLOCK, w // BLOCK, BLOCK)
    mean = ((a + b) / 2)[: h // BLOCK * BLOCK, : w // BLOCK * BLOCK].reshape(shape).mean(axis=(1, 3))
    var = (((a - b) ** 2) / 4)[: h // BLOCK * BLOCK, : w // BLOCK * BLOCK].reshape(shape).sum(axis=(1, 3)) / BLOCK**4
    return mean, var


def blocks_of(image):
    h, w = image.shape
    return image[: h // BLOCK * BLOCK, : w // BLOCK * BLOCK].reshape(h // BLOCK, BLOCK, w // BLOCK, BLOCK).mean(axis=(1, 3))


def compare(ours, theirs, trans, rel, mean_tol, z=4.0, dense_below=0.1, min_dense=4):
    """The stated test. Per block: |Δ| ≤ z·σ + rel·m_mitsuba. Over the blocks the medium
    dominates (our camera-ray transmittance below `dense_below` there, at least `min_dense`
    of them), the mean of ours / mitsuba within mean_tol of 1: this is what a small
    systematic error (a planted 5 % albedo error) cannot hide from. Returns (passes, worst
    block's |Δ| / allowance, mean ratio, ratios)."""
    mo, vo = block_stats(ours)
    mt, vt = block_stats(theirs)
    allowed = z * np.sqrt(vo + vt) + rel * mt
    excess = np.abs(mo - mt) / np.maximum(allowed, 1e-12)
    ratio = mo / np.maximum(mt, 1e-12)
    dense = blocks_of(trans) < dense_below
    assert dense.sum() >= min_dense, f"the medium should dominate at least {min_dense} blocks, got {int(dense.sum())}"
    mean_ratio = float(ratio[dense].mean())
    # the mean ratio's own noise: each block ratio's variance ≈ (var_o + var_t) / m_t²
    se = float(np.sqrt(((vo + vt) / np.maximum(mt, 1e-12) ** 2)[dense].sum()) / dense.sum())
    ok = bool(np.all(excess <= 1.0)) and abs(mean_ratio - 1.0) <= mean_tol + 3.0 * se
    return ok, float(excess.max()), mean_ratio, ratio, se


def report(label, result):
    ok, worst, mean_ratio, ratio, se = result
    np.set_printoptions(precision=3, linewidth=160)
    print(f"\n{label}: {'pass' if ok else 'FAIL'}, worst block at {worst:.2f} of its allowance, "
          f"mean ratio {mean_ratio:.4f} ± {se:.4f} over the dense blocks; ours / mitsuba per block:\n{ratio}")
    return ok


def check(work, name, integrator, max_depth, sky, spp, theirs, rel, mean_tol, planted=False):
    """Renders ours, compares, and asserts pass — and, if `planted`, that albedo × 0.95 fails."""
    ours, trans = ours_pair(work, name, integrator, max_depth, sky, spp, aov=True)
    assert report(f"{name} {integrator}, max_depth {max_depth}, {'sun and sky' if sky else 'sun only'}",
                  compare(ours, theirs, trans, rel, mean_tol))
    if planted:
        wrong, _ = ours_pair(work, name, integrator, max_depth, sky, spp, albedo_scale=0.95)
        assert not report(f"{name} {integrator} with albedo × 0.95 (must fail)", compare(wrong, theirs, trans, rel, mean_tol)), \
            "a 5 % albedo error went unnoticed"
    return ours


@pytest.mark.parametrize("name", ["box", "cumulus", "deck"])
def test_volpath_full_depth_agrees_with_mitsuba(work, name):
    theirs = mitsuba_pair(work, name, -1, True, 128)
    check(work, name, "volpath", -1, True, 128, theirs, rel=0.01, mean_tol=0.015, planted=True)


@pytest.mark.parametrize("name", ["box", "cumulus", "deck"])
def test_single_scattering_of_both_integrators_agrees_with_mitsuba_under_the_sun(work, name):
    theirs = mitsuba_pair(work, name, 2, False, 512)
    check(work, name, "volpath", 2, False, 256, theirs, rel=0.01, mean_tol=0.015)
    check(work, name, "raycast", 2, False, 4, theirs, rel=0.03, mean_tol=0.02, planted=True)


@pytest.mark.parametrize("name", ["box", "cumulus", "deck"])
def test_single_scattering_with_the_sky_agrees_with_mitsuba(work, name):
    theirs = mitsuba_pair(work, name, 2, True, 2048)
    check(work, name, "volpath", 2, True, 256, theirs, rel=0.01, mean_tol=0.015)
    check(work, name, "raycast", 2, True, 4, theirs, rel=0.10, mean_tol=0.02, planted=True)


@pytest.mark.parametrize("name", ["box", "cumulus", "deck"])
def test_raycast_and_volpath_agree_at_depth_two(work, name):
    """Under the sun alone both solve single scattering exactly: within noise (+ 2 %). With the
    sky, raycast's quadrature is held to its target, 10 % per block and 4 % on average."""
    for sky, rel, mean_tol in ((False, 0.02, 0.02), (True, 0.10, 0.04)):
        volpath, trans = ours_pair(work, name, "volpath", 2, sky, 256, aov=True)
        raycast, _ = ours_pair(work, name, "raycast", 2, sky, 4)
        assert report(f"{name} raycast against volpath at max_depth 2, {'sun and sky' if sky else 'sun only'}",
                      compare(raycast, volpath, trans, rel=rel, mean_tol=mean_tol))
