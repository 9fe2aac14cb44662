"""Proves harness.py's conventions against closed forms, so its renders can serve as an oracle.

Run from the project root: .venv/bin/python -m pytest -q -c pytest.ini tests/mitsuba
Renders are small (≤ 64×48) and use MITSUBA_THREADS threads (default 2).
"""
from __future__ import annotations

import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import harness
import reference as ref

THREADS = int(os.environ.get("MITSUBA_THREADS", "2"))
ROOT = pathlib.Path(__file__).resolve().parents[2]


def render(desc, spp, max_depth=-1, seed=0):
    return harness.render(desc, spp=spp, max_depth=max_depth, seed=seed, threads=THREADS)


def camera(position, look_at, fov=40.0, width=32, height=24, up=(0, 1, 0)):
    return {"position": list(position), "look_at": list(look_at), "up": list(up), "fov": fov,
            "width": width, "height": height}


def scene(cam, sun=None, sky=None, ground=None, media=(), spheres=()):
    return {"camera": cam, "sun": sun, "sky": sky, "ground": ground, "media": list(media), "spheres": list(spheres)}


def medium(density, origin, voxel, sigma_t, albedo=0.0, g=0.0, filt="nearest", **kw):
    return {"density": np.asarray(density, np.float32), "origin": list(origin), "voxel": voxel,
            "sigma_t": sigma_t, "albedo": albedo, "g": g, "filter": filt, **kw}


def centroid(img):
    """Brightness-weighted centroid (px, py) in pixel units ((0, 0) top-left, centres at +0.5)."""
    lum = img.sum(axis=-1)
    py, px = np.mgrid[0:img.shape[0], 0:img.shape[1]] + 0.5
    return float((lum * px).sum() / lum.sum()), float((lum * py).sum() / lum.sum())


def z_scores(img, sky, T, T_err, spp):
    """(img − sky·T) in units of its standard error, for an absorbing-only medium: Mitsuba's
    delta-tracking estimate is Bernoulli(T) per sample, the reference has its own error T_err.
    The 1/spp term keeps pixels with T within ~1/spp of 0 or 1 from reading one stray sample as
    many standard deviations (where the normal approximation of the binomial fails)."""
    sky = np.asarray(sky)
    var = (T * (1 - T) + 1 / spp) / spp + T_err ** 2
    return (img - T[..., None] * sky) / (sky * np.sqrt(np.maximum(var, 1e-10))[..., None])


# --------------------------------------------------------------------------- 1. camera

def test_orientation_right_and_up():
    # looking along +z with up +y: image right is −x
    cam = camera([0, 1, 0], [0, 1, 5], width=64, height=48)
    w, u, v = harness.camera_frame(cam)
    assert np.allclose(w, [0, 0, 1]) and np.allclose(u, [-1, 0, 0]) and np.allclose(v, [0, 1, 0])
    p = np.array(cam["position"], float)
    for offset, check in ((3 * w + 1 * u, lambda x, y: x > 32 + 5 and abs(y - 24) < 1),
                          (3 * w + 1 * v, lambda x, y: y < 24 - 5 and abs(x - 32) < 1),
                          (3 * w - 0.8 * u - 0.6 * v, lambda x, y: x < 32 - 5 and y > 24 + 5)):
        sphere = {"center": (p + offset).tolist(), "radius": 0.08, "emission": [1, 1, 1]}
        img = render(scene(cam, spheres=[sphere]), spp=8, max_depth=1)
        x, y = centroid(img)
        assert check(x, y), (offset, x, y)


def test_projection_of_a_known_point():
    # a generic camera (not axis-aligned, tilted up vector): a small emissive sphere shows where
    # our formula projects its centre, within a pixel
    cam = camera([1.0, 2.0, -3.0], [2.5, 1.2, 4.0], fov=35.0, width=64, height=48, up=(0.1, 1.0, 0.2))
    w, u, v = harness.camera_frame(cam)
    p = np.array(cam["position"], float)
    for point in (p + 6 * w + 1.1 * u - 0.7 * v, p + 5 * w - 1.3 * u + 0.9 * v):
        px, py = harness.project(cam, point)
        # the inverse: our formula at (px, py) points at the point
        assert np.allclose(ref.ray_directions(cam, np.array(px), np.array(py)),
                           (point - p) / np.linalg.norm(point - p), atol=1e-9)
        img = render(scene(cam, spheres=[{"center": point.tolist(), "radius": 0.05, "emission": [1, 1, 1]}]),
                     spp=16, max_depth=1)
        x, y = centroid(img)
        assert abs(x - px) < 0.5 and abs(y - py) < 0.5, ((x, y), (px, py))


def test_pixel_footprint_is_the_box_filter():
    # a big emissive sphere whose silhouette crosses many pixels: each pixel's value is the
    # fraction of its area (our formula, sub-sampled 32 × 32) that sees the sphere. A wider
    # reconstruction filter or film.sample_border would blur the edge pixels into their neighbours.
    cam = camera([0, 0, 0], [0, 0, 1], fov=20.0, width=16, height=12)
    centre, radius, spp = np.array([0.37, -0.21, 10.0]), 0.8, 256
    img = render(scene(cam, spheres=[{"center": centre.tolist(), "radius": radius, "emission": [1, 1, 1]}]),
                 spp=spp, max_depth=1)[..., 0]
    sub = 32
    ys, xs = np.mgrid[0:12 * sub, 0:16 * sub] + 0.5
    b = ref.ray_directions(cam, xs / sub, ys / sub) @ centre
    cover = ((b * b - (centre @ centre - radius * radius)) > 0).reshape(12, sub, 16, sub).mean(axis=(1, 3))
    edge = (cover > 0) & (cover < 1)
    assert edge.sum() >= 20
    z = (img - cover) / np.sqrt(cover * (1 - cover) / spp + 0.003 ** 2)
    assert np.mean(z[edge] ** 2) < 1.6 and np.abs(z).max() < 6, (np.mean(z[edge] ** 2), np.abs(z).max())
    assert np.all(img[cover == 0] < 0.02) and np.all(np.abs(img[cover == 1] - 1) < 1e-5)


# --------------------------------------------------------------------------- 2. sun on the ground

@pytest.mark.parametrize("sun_dir", [[0.0, 1.0, 0.0], [0.5, 0.5 * math.sqrt(2), -0.5], [-2.0, 1.1547, 0.0]])
def test_ground_under_the_sun(sun_dir):
    E, rho = np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.3, 0.8])
    cam = camera([0.3, 2.0, -1.0], [1.0, 0.0, 3.0])
    desc = scene(cam, sun={"direction": sun_dir, "irradiance": E.tolist()}, ground={"y": 0.0, "albedo": rho.tolist()})
    img = render(desc, spp=4)
    cos_sun = sun_dir[1] / np.linalg.norm(sun_dir)
    expected = rho * E * cos_sun / math.pi
    assert np.all(np.abs(img / expected - 1) < 0.01), (img.min((0, 1)), img.max((0, 1)), expected)
    # max_depth 1: only emitters seen directly; the delta sun is never hit, the ground is black
    assert np.all(render(desc, spp=1, max_depth=1) == 0)


def test_ground_at_other_height_and_below_camera_only():
    # the plane is at y = ground.y, lit from +y only: a camera under it sees black
    E, rho = np.array([2.0, 2.0, 2.0]), np.array([0.4, 0.4, 0.4])
    sun = {"direction": [0.0, 1.0, 0.0], "irradiance": E.tolist()}
    ground = {"y": 5.0, "albedo": rho.tolist()}
    above = render(scene(camera([0, 7, 0], [0, 5, 2]), sun=sun, ground=ground), spp=2)
    assert np.allclose(above, rho * E / math.pi, rtol=1e-3)
    below = render(scene(camera([0, 4, 0], [0, 6, 1]), sun=sun, ground=ground), spp=2)
    assert np.all(below == 0)


# --------------------------------------------------------------------------- 3. uniform sky

@pytest.mark.parametrize("look", [[0, 5, 1], [1, -3, 0.2], [0, 0, -1]])
def test_sky_seen_directly(look):
    L = [0.2, 0.5, 1.0]
    img = render(scene(camera([0, 1, 0], np.add([0, 1, 0], look), fov=60.0), sky=L), spp=1, max_depth=1)
    assert np.allclose(img, L, rtol=1e-5)


def test_ground_under_uniform_sky():
    L, rho = np.array([0.2, 0.5, 1.0]), np.array([0.5, 0.3, 0.8])
    desc = scene(camera([0, 2, 0], [0, 0, 2]), sky=L.tolist(), ground={"y": 0.0, "albedo": rho.tolist()})
    img = render(desc, spp=64, max_depth=2)
    mean = img.mean(axis=(0, 1))
    assert np.all(np.abs(mean / (rho * L) - 1) < 0.01), (mean, rho * L)
    assert np.all(np.abs(img / (rho * L) - 1) < 0.15)
    # max_depth 1: the sky is not seen by the ground
    assert np.all(render(desc, spp=1, max_depth=1) == 0)


# --------------------------------------------------------------------------- 4. Beer–Lambert

@pytest.mark.parametrize("filt,border", [("nearest", None), ("trilinear", "zero"), ("trilinear", "clamp")])
def test_beer_lambert_box(filt, border):
    # a 4 × 4 × 2 m box of density 1 in front of a uniform sky, the view straight through its
    # 2 m: T = exp(−sigma_t·2/cos) per ray. The rays stay ≥ 1 voxel from the box's sides, where
    # trilinear is 1 too, and along the view the trilinear ramps integrate to the same 2 m.
    # max_depth 1 also proves that the null-BSDF box faces do not count as bounces.
    L, sigma_t, h = np.array([0.3, 0.6, 0.9]), 0.35, 2.0
    extra = {} if border is None else {"border": border}
    box = medium(np.ones((8, 8, 4)), [-2.0, -1.0, 4.0], 0.5, sigma_t, filt=filt, **extra)
    cam = camera([0, 1, 0], [0, 1, 5], fov=6.0, width=16, height=12)
    spp = 1024
    img = render(scene(cam, sky=L.tolist(), media=[box]), spp=spp, max_depth=1)
    ys, xs = np.mgrid[0:12 * 4, 0:16 * 4] + 0.5
    cos = ref.ray_directions(cam, xs / 4, ys / 4)[..., 2]
    T = np.exp(-sigma_t * h / cos).mean()
    assert abs(T / math.exp(-sigma_t * h) - 1) < 0.002  # the obliquity is a small correction
    mean = img.mean(axis=(0, 1))
    sigma = math.sqrt(T * (1 - T) / (spp * 16 * 12))
    assert np.all(np.abs(mean / (L * T) - 1) < 0.01), (mean / L, T)
    assert np.all(np.abs(mean / L - T) < 4 * sigma), (mean / L, T, sigma)


def test_camera_inside_a_medium():
    # the camera inside the box (looking +x) gets the box's medium: T = exp(−sigma_t·distance to exit)
    L, sigma_t = np.array([1.0, 1.0, 1.0]), 0.5
    box = medium(np.ones((4, 4, 4)), [0, 0, 0], 1.0, sigma_t)
    cam = camera([1.5, 2.0, 2.0], [2.5, 2.0, 2.0], fov=4.0, width=8, height=6)
    img = render(scene(cam, sky=L.tolist(), media=[box]), spp=2048, max_depth=1)
    T = math.exp(-sigma_t * 2.5)
    assert abs(img.mean() - T) < 4 * math.sqrt(T * (1 - T) / (2048 * 48)), (img.mean(), T)


# --------------------------------------------------------------------------- 5. grid axes

def _octant_density():
    # non-zero where x > 1/2, y < 1/2, z > 1/4 of the lattice: a distinct fraction per axis
    # (and a non-cubic lattice), so no permutation of the axes maps the region onto itself
    d = np.zeros((6, 4, 8))
    d[3:, :2, 2:] = 1.0
    return d


@pytest.mark.parametrize("view", ["along+z", "along+x"])
def test_octant_axis_order(view):
    sigma_t, L = 0.4, np.array([1.0, 1.0, 1.0])
    lo = np.array([10.0, 2.0, -4.0])
    m = medium(_octant_density(), lo, 0.5, sigma_t)   # box 3 × 2 × 4 m
    c = lo + np.array([3.0, 2.0, 4.0]) / 2
    if view == "along+z":
        # looking +z at the centre: image right = −x, up = +y; the region (x > 1/2, y < 1/2) is
        # the bottom-left quadrant, its rays cross z > 1/4: 3 m
        cam = camera(c - [0, 0, 20], c, fov=4.0, width=32, height=24)
        absorbing, tau = "bottom-left", sigma_t * 3.0
    else:
        # looking +x at the plane z = 1/4 of the box: image right = +z, up = +y; the region
        # (z > 1/4, y < 1/2) is the bottom-right quadrant, its rays cross x > 1/2: 1.5 m
        target = np.array([c[0], c[1], lo[2] + 1.0])
        cam = camera(target - [20, 0, 0], target, fov=4.0, width=32, height=24)
        absorbing, tau = "bottom-right", sigma_t * 1.5
    spp = 128
    img = render(scene(cam, sky=L.tolist(), media=[m]), spp=spp, max_depth=1)[..., 0]
    q = {"top-left": img[:11, :15], "top-right": img[:11, 17:], "bottom-left": img[13:, :15],
         "bottom-right": img[13:, 17:]}
    T = math.exp(-tau)
    assert abs(q[absorbing].mean() - T) < 0.02, (q[absorbing].mean(), T)
    for k in q:
        if k != absorbing:
            assert np.all(q[k] == 1.0), k  # no medium on those rays: null collisions only
    # and pixel by pixel against the exact reference
    Tref, Terr = ref.transmittance_image(cam, [m], sub=6)
    z = z_scores(img[..., None], [1.0], Tref, Terr, spp)
    assert np.mean(z ** 2) < 1.4 and np.abs(z).max() < 5, (np.mean(z ** 2), np.abs(z).max())


# --------------------------------------------------------------------------- 4b. filters, exactly

@pytest.mark.parametrize("filt,border", [("nearest", None), ("trilinear", "zero"), ("trilinear", "clamp")])
def test_random_grid_matches_exact_optical_depth(filt, border):
    # an oblique view of a small random grid: every pixel against the exact optical depth of
    # our convention, and clearly not against the other filter conventions
    rng = np.random.default_rng(5)
    d = rng.random((5, 4, 3)) ** 2 * 2.0
    extra = {} if border is None else {"border": border}
    m = medium(d, [-1.5, 0.3, 2.0], 0.6, 1.2, filt=filt, **extra)
    cam = camera([-2.5, 3.2, -1.0], [0.0, 1.5, 2.9], fov=28.0, width=32, height=24)
    L, spp = np.array([0.5, 1.0, 2.0]), 256
    img = render(scene(cam, sky=L.tolist(), media=[m]), spp=spp, max_depth=1)
    assert np.allclose(img / L, img[..., :1] / L[0], atol=1e-6)  # grey: one Bernoulli per sample
    img1 = img[..., 1:2] / L[1]
    Tref, Terr = ref.transmittance_image(cam, [m], sub=6)
    z = z_scores(img1, [1.0], Tref, Terr, spp)
    assert np.mean(z ** 2) < 1.4 and np.abs(z).max() < 5, (np.mean(z ** 2), np.abs(z).max())
    for other in ({"filter": "nearest"}, {"filter": "trilinear", "border": "zero"},
                  {"filter": "trilinear", "border": "clamp"}):
        if other["filter"] == filt and other.get("border") == border:
            continue
        To, Toerr = ref.transmittance_image(cam, [{**m, **other}], sub=6)
        zo = z_scores(img1, [1.0], To, Toerr, spp)
        assert np.mean(zo ** 2) > 2.5, (other, np.mean(zo ** 2))


def test_trilinear_border_falloff():
    # a ray grazing the lattice through its outermost half voxel: "zero" falls off, "clamp" holds
    d = np.ones((4, 4, 4))
    cam = camera([0.05, 1.0, -30.0], [0.05, 1.0, 0.0], fov=0.05, width=4, height=4)  # x = 0.05: 1/10 of a voxel in
    out = {}
    for border in ("zero", "clamp"):
        m = medium(d, [0, 0, 0], 0.5, 0.5, filt="trilinear", border=border)
        out[border] = render(scene(cam, sky=[1, 1, 1], media=[m]), spp=1024, max_depth=1)[..., 0].mean()
        Tref, _ = ref.transmittance_image(cam, [m], sub=4)
        assert abs(out[border] - Tref.mean()) < 0.01, (border, out[border], Tref.mean())
    # zero: density at x = 0.05 is 0.6 (0 at −0.25, 1 at 0.25) → T = exp(−0.5·0.6·2); clamp: exp(−0.5·2)
    assert abs(out["zero"] - math.exp(-0.6)) < 0.015 and abs(out["clamp"] - math.exp(-1.0)) < 0.015, out
    # the default is "clamp", our renderer's border (the same samples: the same image)
    m = medium(d, [0, 0, 0], 0.5, 0.5, filt="trilinear")
    assert render(scene(cam, sky=[1, 1, 1], media=[m]), spp=1024, max_depth=1)[..., 0].mean() == out["clamp"]


# --------------------------------------------------------------------------- 6. single scattering

def _single_scattering(cam, slab_h, sigma_t, albedo, g, sun_dir, E, from_above):
    """Closed form per pixel centre for a homogeneous slab y in [0, h], infinite in x and z."""
    W, H = cam["width"], cam["height"]
    py, px = np.mgrid[0:H, 0:W] + 0.5
    d = ref.ray_directions(cam, px, py)                  # camera ray
    s = np.asarray(sun_dir, float) / np.linalg.norm(sun_dir)
    cos_theta = d @ s                                    # (−s)·(−d): propagation of sunlight vs toward the camera
    mu_v, mu_s = np.abs(d[..., 1]), s[1]
    a, b, tau = 1 / mu_s, 1 / mu_v, sigma_t * slab_h
    phi = lambda x: np.where(np.abs(x) < 1e-8, 1.0, np.expm1(x) / np.where(x == 0, 1, x))  # noqa: E731
    if from_above:   # depth z below the top: sun path z/mu_s, view path z/mu_v
        depth = slab_h * phi(-tau * (a + b))
    else:            # height y above the bottom: sun path (h − y)/mu_s, view path y/mu_v
        depth = slab_h * np.exp(-tau * a) * phi(tau * (a - b))
    sigma_s = sigma_t * np.asarray(albedo)
    return (sigma_s * np.asarray(E))[None, None, :] * (ref.hg(g, cos_theta) * b * depth)[..., None]


@pytest.mark.parametrize("from_above", [True, False])
def test_single_scattering_slab(from_above):
    sigma_t, h, albedo, g = 0.05, 2.0, [0.9, 0.6, 0.3], 0.6      # optical depth 0.1
    sun_dir, E = [0.3, 1.0, 0.5], [1.0, 2.0, 3.0]
    slab = medium(np.ones((100, 1, 100)), [-100.0, 0.0, -100.0], 2.0, sigma_t, albedo=albedo, g=g)
    cam = (camera([0.0, 12.0, -8.0], [0.0, 0.0, 0.0], fov=20.0) if from_above
           else camera([1.0, -10.0, 6.0], [0.0, 2.0, 0.0], fov=20.0))
    img = render(scene(cam, sun={"direction": sun_dir, "irradiance": E}, media=[slab]), spp=256, max_depth=2)
    expected = _single_scattering(cam, h, sigma_t, albedo, g, sun_dir, E, from_above)
    ratio = img.mean(axis=(0, 1)) / expected.mean(axis=(0, 1))
    assert np.all(np.abs(ratio - 1) < 0.02), ratio
    for band in range(4):  # the angular dependence across the image
        rows = slice(band * 6, band * 6 + 6)
        r = img[rows].mean(axis=(0, 1)) / expected[rows].mean(axis=(0, 1))
        assert np.all(np.abs(r - 1) < 0.05), (band, r)
    # the phase function's sign convention matters: the mirrored g is far off
    wrong = _single_scattering(cam, h, sigma_t, albedo, -g, sun_dir, E, from_above)
    assert np.all(np.abs(img.mean(axis=(0, 1)) / wrong.mean(axis=(0, 1)) - 1) > 0.3)


# --------------------------------------------------------------------------- 7. VDB input

def _write_vdb(path, values, imin, voxel, centre0, extra_grid=True):
    import pyopenvdb as vdb
    g = vdb.FloatGrid()
    g.name = "density"
    g.copyFromArray(values.astype(np.float32), ijk=tuple(int(i) for i in imin))
    m = [[voxel, 0, 0, 0], [0, voxel, 0, 0], [0, 0, voxel, 0], [*centre0, 1]]  # row vectors
    g.transform = vdb.createLinearTransform(m)
    grids = [g]
    if extra_grid:
        b = vdb.BoolGrid()
        b.name = "type"
        b.copyFromArray(values > 0.5, ijk=tuple(int(i) for i in imin))
        grids.insert(0, b)
    vdb.write(str(path), grids=grids)
    return g


def test_read_density_vdb_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    values = rng.random((5, 3, 4)) + 0.1      # all non-zero: the active box is the whole array
    imin, voxel, c0 = np.array([-2, 1, 3]), 0.25, np.array([10.0, -3.0, 7.5])
    g = _write_vdb(tmp_path / "a.vdb", values, imin, voxel, c0)
    r = harness.read_density_vdb(tmp_path / "a.vdb")
    assert r["density"].shape == (5, 3, 4) and r["density"].dtype == np.float32
    assert np.array_equal(r["density"], values.astype(np.float32))
    assert r["voxel"] == pytest.approx(voxel)
    assert np.allclose(r["origin"], c0 + imin * voxel - voxel / 2)
    # our layout places voxel [i, j, k]'s centre where OpenVDB puts index imin + (i, j, k)
    for ijk in ([0, 0, 0], [4, 2, 3], [1, 2, 0]):
        ours = r["origin"] + (np.array(ijk) + 0.5) * r["voxel"]
        assert np.allclose(ours, g.transform.indexToWorld(tuple(int(x) for x in imin + ijk)))
    # "lattice": from index min(box min, 0): here x starts below 0, y and z above it
    lat = harness.read_density_vdb(tmp_path / "a.vdb", extent="lattice")
    assert lat["density"].shape == (5, 4, 7) and np.allclose(lat["origin"], c0 + np.array([-2, 0, 0]) * voxel - voxel / 2)
    outside = np.ones(lat["density"].shape, bool)
    outside[:, 1:, 3:] = False
    assert np.array_equal(lat["density"][:, 1:, 3:], r["density"]) and not lat["density"][outside].any()


def test_read_density_vdb_lattice_extent_and_sparse(tmp_path):
    values = np.zeros((4, 4, 4))
    values[1:3, 2:4, 0:2] = 0.7               # active box (1, 2, 0)..(2, 3, 1) within the array
    _write_vdb(tmp_path / "b.vdb", values, np.array([2, 0, 1]), 0.5, np.array([0.0, 0.0, 0.0]))
    a = harness.read_density_vdb(tmp_path / "b.vdb")
    assert a["density"].shape == (2, 2, 2) and np.all(a["density"] == np.float32(0.7))
    assert np.allclose(a["origin"], (np.array([2, 0, 1]) + [1, 2, 0]) * 0.5 - 0.25)
    lat = harness.read_density_vdb(tmp_path / "b.vdb", extent="lattice")
    assert lat["density"].shape == (5, 4, 3) and np.allclose(lat["origin"], [-0.25, -0.25, -0.25])
    assert np.array_equal(lat["density"][3:5, 2:4, 1:3], a["density"]) and lat["density"].sum() == pytest.approx(8 * 0.7, rel=1e-6)
    # dims: the whole lattice [0, dims), which the file does not record (needed for "clamp" borders)
    full = harness.read_density_vdb(tmp_path / "b.vdb", extent="lattice", dims=(7, 5, 4))
    assert full["density"].shape == (7, 5, 4) and np.allclose(full["origin"], lat["origin"])
    assert np.array_equal(full["density"][:5, :4, :3], lat["density"]) and np.count_nonzero(full["density"]) == 8
    with pytest.raises(ValueError, match="outside the lattice"):
        harness.read_density_vdb(tmp_path / "b.vdb", extent="lattice", dims=(4, 4, 4))


def test_read_density_vdb_rejects_non_uniform_scale(tmp_path):
    import pyopenvdb as vdb
    g = vdb.FloatGrid()
    g.name = "density"
    g.copyFromArray(np.ones((2, 2, 2), np.float32))
    g.transform = vdb.createLinearTransform([[0.5, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0.5, 0], [0, 0, 0, 1]])
    vdb.write(str(tmp_path / "c.vdb"), grids=[g])
    with pytest.raises(ValueError, match="uniform"):
        harness.read_density_vdb(tmp_path / "c.vdb")


def test_read_density_vdb_of_a_worldgen_build(tmp_path):
    # a real `worldgen build` output (its Int32 `type`/`material` grids make pyopenvdb.readAll raise)
    exe = pathlib.Path(os.environ.get("WORLDGEN", ROOT / "build" / "apps" / "cli" / "worldgen"))
    if not exe.exists():
        pytest.skip(f"no worldgen binary at {exe}")
    (tmp_path / "s.toml").write_text('[[volume]]\nname = "box"\nkind = "constant"\nmin = [1.0, 2.0, 3.0]\n'
                                     'max = [3.0, 3.0, 4.5]\nvoxel_size = 0.5\ndensity = 0.7\n')
    subprocess.run([str(exe), "build", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")],
                   check=True, capture_output=True, timeout=120)
    for kw in ({}, {"extent": "lattice", "dims": (4, 2, 3)}):   # lattice: ceil(([3, 3, 4.5] − min)/0.5)
        r = harness.read_density_vdb(tmp_path / "out" / "box.vdb", **kw)
        assert r["density"].shape == (4, 2, 3) and np.allclose(r["density"], 0.7)
        assert np.allclose(r["origin"], [1.0, 2.0, 3.0]) and r["voxel"] == pytest.approx(0.5)


# --------------------------------------------------------------------------- misc

def test_scalar_variant_agrees():
    desc = scene(camera([0, 2, 0], [0, 0, 2], width=8, height=6), sun={"direction": [0.2, 1, 0.1], "irradiance": [1, 1, 1]},
                 ground={"y": 0, "albedo": [0.5, 0.5, 0.5]})
    a = harness.render(desc, spp=2, max_depth=-1, variant="scalar_rgb", threads=THREADS)
    b = harness.render(desc, spp=2, max_depth=-1, threads=THREADS)
    assert a.shape == b.shape == (6, 8, 3) and a.dtype == np.float32
    assert np.allclose(a, b, rtol=1e-4)


def test_overlapping_media_are_refused():
    m = medium(np.ones((2, 2, 2)), [0, 0, 0], 1.0, 1.0)
    with pytest.raises(ValueError, match="overlaps"):
        render(scene(camera([0, 0, -5], [0, 0, 0], width=4, height=3), media=[m, {**m, "origin": [1, 1, 1]}]), spp=1)
