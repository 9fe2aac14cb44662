"""Independent numpy references for test_harness.py: exact optical depths of our voxel media.

Written from the World Generator conventions alone (nothing from harness.py but the camera
formula, which test_harness.py checks separately): voxel (i, j, k) covers
origin + [i, i+1]·voxel …; "nearest" is piecewise constant; "trilinear" interpolates between
voxel centres (origin + (i + 0.5)·voxel) with border "clamp" (default: inside the lattice box,
indices clamped to the lattice; 0 outside the box) or "zero" (voxels outside the lattice are 0).
"""
from __future__ import annotations

import math

import numpy as np

# 3-point Gauss–Legendre on [0, 1]: exact for polynomials of degree <= 5 (trilinear along a
# line is cubic inside each cell of the centre lattice)
_GL_X = np.array([0.5 - math.sqrt(15) / 10, 0.5, 0.5 + math.sqrt(15) / 10])
_GL_W = np.array([5 / 18, 8 / 18, 5 / 18])


def ray_directions(camera: dict, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Our camera formula: unit directions through image-plane points (pixel units, (0, 0) top-left)."""
    p = np.asarray(camera["position"], float)
    w = np.asarray(camera["look_at"], float) - p
    w /= np.linalg.norm(w)
    u = np.cross(w, np.asarray(camera.get("up", [0, 1, 0]), float))
    u /= np.linalg.norm(u)
    v = np.cross(u, w)
    W, H = camera["width"], camera["height"]
    t = math.tan(math.radians(camera["fov"]) / 2)
    sx = (2 * px / W - 1) * t * W / H
    sy = (1 - 2 * py / H) * t
    d = w + sx[..., None] * u + sy[..., None] * v
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def density_at(m: dict, p: np.ndarray) -> np.ndarray:
    """Density of media entry m at world points p (..., 3)."""
    d = np.asarray(m["density"], float)
    n = np.array(d.shape)
    c = (p - np.asarray(m["origin"], float)) / float(m["voxel"])  # cell space: voxel i spans [i, i+1)
    filt = m.get("filter", "nearest")
    if filt == "nearest":
        i = np.floor(c).astype(np.int64)
        inside = np.all((i >= 0) & (i < n), axis=-1)
        i = np.clip(i, 0, n - 1)
        return np.where(inside, d[i[..., 0], i[..., 1], i[..., 2]], 0.0)
    border = m.get("border", "clamp")
    q = c - 0.5
    if border == "clamp":
        inside_box = np.all((c >= 0) & (c <= n), axis=-1)
        q = np.clip(q, 0, n - 1)
    i0 = np.floor(q).astype(np.int64)
    f = q - i0
    out = np.zeros(p.shape[:-1])
    for corner in range(8):
        o = np.array([(corner >> a) & 1 for a in range(3)])
        idx = i0 + o
        wgt = np.prod(np.where(o == 1, f, 1 - f), axis=-1)
        ok = np.all((idx >= 0) & (idx < n), axis=-1)
        idx = np.clip(idx, 0, n - 1)
        out += np.where(ok, wgt * d[idx[..., 0], idx[..., 1], idx[..., 2]], 0.0)
    if border == "clamp":
        out = np.where(inside_box, out, 0.0)
    return out


def optical_depth(m: dict, o: np.ndarray, dirs: np.ndarray, tmax: float = np.inf) -> np.ndarray:
    """Exact ∫ sigma_t·density dt along o + t·d, t in [0, tmax], for unit dirs (N, 3)."""
    d = np.asarray(m["density"], float)
    n = np.array(d.shape)
    origin, voxel = np.asarray(m["origin"], float), float(m["voxel"])
    filt, border = m.get("filter", "nearest"), m.get("border", "clamp")
    faces = [np.arange(0, k + 1) for k in n]              # voxel faces, in voxels from origin
    centres = [np.arange(0, k) + 0.5 for k in n]           # voxel centres
    if filt == "nearest":
        planes, margin = faces, 0.0
    elif border == "zero":
        planes, margin = [np.arange(-1, k + 1) + 0.5 for k in n], 0.5
    else:
        planes, margin = [np.concatenate([[0, k], c]) for k, c in zip(n, centres)], 0.0
    lo, hi = origin - margin * voxel, origin + (n + margin) * voxel  # the support
    o = np.broadcast_to(np.asarray(o, float), dirs.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        ta, tb = (lo - o) * inv, (hi - o) * inv
    tnear = np.nanmax(np.minimum(ta, tb), axis=-1).clip(0, None)
    tfar = np.nanmin(np.maximum(ta, tb), axis=-1).clip(None, tmax)
    tau = np.zeros(len(dirs))
    hit = tfar > tnear
    if not hit.any():
        return tau
    o, dirs, inv, tnear, tfar = o[hit], dirs[hit], inv[hit], tnear[hit], tfar[hit]
    # every plane where the integrand's polynomial piece changes
    ts = [tnear[:, None], tfar[:, None]]
    for a in range(3):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (origin[a] + voxel * planes[a][None, :] - o[:, a:a + 1]) * inv[:, a:a + 1]
        ts.append(np.where(np.isfinite(t), t, tnear[:, None]))
    t = np.clip(np.sort(np.concatenate(ts, axis=1), axis=1), tnear[:, None], tfar[:, None])
    t0, dt = t[:, :-1], np.diff(t, axis=1)
    rule = ((0.5,), (1.0,)) if filt == "nearest" else (_GL_X, _GL_W)  # constant / cubic pieces
    part = np.zeros(len(dirs))
    for x, wq in zip(*rule):
        pts = o[:, None, :] + (t0 + x * dt)[..., None] * dirs[:, None, :]
        part += wq * np.sum(dt * density_at(m, pts), axis=1)
    tau[hit] = float(m["sigma_t"]) * part
    return tau


def transmittance_image(camera: dict, media: list[dict], sub: int = 8, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel (H, W): an estimate of the pixel-averaged transmittance along camera rays (each
    pixel sampled at sub×sub jittered-stratified points) and its standard error."""
    rng = np.random.default_rng(seed)
    W, H = camera["width"], camera["height"]
    sy, sx = np.meshgrid(np.arange(sub), np.arange(sub), indexing="ij")
    py, px = np.meshgrid(np.arange(H), np.arange(W), indexing="ij")
    jx = (sx[None, None] + rng.random((H, W, sub, sub))) / sub
    jy = (sy[None, None] + rng.random((H, W, sub, sub))) / sub
    X = (px[..., None, None] + jx).reshape(-1)
    Y = (py[..., None, None] + jy).reshape(-1)
    dirs = ray_directions(camera, X, Y)
    o = np.asarray(camera["position"], float)
    tau = sum(optical_depth(m, o, dirs) for m in media)
    T = np.exp(-tau).reshape(H, W, sub * sub)
    return T.mean(axis=-1), T.std(axis=-1, ddof=1) / sub


def hg(g: float, cos_theta):
    """Henyey–Greenstein phase function, cos_theta between propagation directions (g > 0 forward)."""
    return (1 - g * g) / (4 * math.pi * (1 + g * g - 2 * g * np.asarray(cos_theta)) ** 1.5)
