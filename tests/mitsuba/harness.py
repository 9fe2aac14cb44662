"""Mitsuba 3 reference renders of World Generator scene descriptions (an independent oracle).

A scene description is a plain dict (lengths in metres, y up, right-handed, linear RGB):

    desc = {
      "camera": {"position": [x, y, z], "look_at": [x, y, z], "up": [0, 1, 0],
                 "fov": 40.0,                      # vertical field of view, degrees
                 "width": 64, "height": 48},
      "sun": {"direction": [x, y, z],              # toward the light, any length
              "irradiance": [r, g, b]} or None,    # W/m² on a surface facing the sun
      "sky": [r, g, b] or None,                    # uniform radiance from every direction that hits nothing
      "ground": {"y": 0.0, "albedo": [r, g, b]} or None,   # infinite Lambertian plane y = const
      "media": [{"density": ndarray[nx, ny, nz],   # index [i, j, k] along x, y, z
                 "origin": [x, y, z],              # min corner of voxel (0, 0, 0)
                 "voxel": edge or [ex, ey, ez],    # m (a triple: box voxels, e.g. one per layer)
                 "sigma_t": s or [r, g, b],        # 1/m per unit density (a triple: per channel)
                 "albedo": a or [r, g, b],
                 "phase": "hg" | "rayleigh",       # optional (default "hg")
                 "g": g,                           # Henyey-Greenstein, > 0 forward
                 "filter": "nearest" | "trilinear",
                 "border": "clamp" | "zero"},      # optional, trilinear only (default "clamp", see below)
                ...],
      "spheres": [{"center": [x, y, z], "radius": r,          # optional, harness extension
                   "albedo": [r, g, b], "emission": [r, g, b] or None}, ...],
    }

Conventions reproduced (each one is checked by test_harness.py against a closed form):
- Camera: pinhole, w = normalize(look_at - position), u = normalize(cross(w, up)) is image
  right, v = cross(u, w) image up; pixel (px, py), (0, 0) the top-left corner, looks along
  normalize(w + u*sx + v*sy), sx = (2px/W - 1)*tan(fov/2)*W/H, sy = (1 - 2py/H)*tan(fov/2);
  box pixel filter. Mitsuba's look_at() builds the same frame (its camera +x is image left =
  cross(up, w)), `fov_axis` = "y".
- Film: `hdrfilm`, float32 RGB, `box` rfilter, sample_border False (the box filter's border is
  0 pixels, so True would render the identical image); `independent` sampler, seed passed on.
- Sun: Mitsuba `directional`, direction = -sun.direction (the way light travels),
  irradiance = E, so a Lambertian surface facing the sun has radiance albedo*E/pi.
- Sky: `constant` emitter (also below the horizon).
- Ground: a one-sided `diffuse` `rectangle` of half extent GROUND_HALF_EXTENT, its normal
  (local +z) turned to +y.
- Medium: voxel (i, j, k) covers origin + [i, i+1]*voxel etc. `heterogeneous` medium, sigma_t
  a `gridvolume` built from the array transposed to [z, y, x] (mi.VolumeGrid's order), scale =
  sigma_t, `hg` phase; the grid volume spans the unit cube (texel centres at (i + 0.5)/n)
  placed by translate(origin)*scale(n*voxel); a `cube` ([-1, 1]^3) with a `null` BSDF and the
  medium as interior, placed by translate(centre)*scale(half extent), bounds it.
  A voxel triple [ex, ey, ez] makes voxel (i, j, k) cover origin + [i*ex, (i+1)*ex] etc. (the
  same placement with extent = n*voxel per axis). A sigma_t triple [r, g, b] makes sigma_t a
  3-channel grid (density*sigma_t per channel, scale 1) with has_spectral_extinction True
  (Mitsuba's volpath then tracks one channel, picked per path, with spectral weights); a
  scalar keeps the grey grid and plain delta tracking. Phase "rayleigh": Mitsuba's `rayleigh`
  plugin, (3/16pi)(1 + cos^2 theta); "g" is then ignored. (The voxel and sigma_t triples are
  checked by test_air_against_mitsuba.py's layered-grid transmittance against its closed form; the
  rayleigh phase only through its comparisons with our renderer.)
  "nearest": piecewise constant voxels. "trilinear": interpolation between voxel centres.
  Border "clamp" (default): between the outermost centres and the lattice's faces the edge
  value holds (Mitsuba's `clamp` wrap mode), and the medium ends at the lattice box at full
  value; this is what World Generator's renderer does (render_volume.h: "Trilinear lookups
  clamp indices to the lattice"). Border "zero" (voxels outside the lattice count as 0, as a
  sparse VDB's background would): the grid is padded with one layer of zero voxels and the box
  grows by one voxel, so the density falls linearly to 0 half a voxel outside the lattice.
  A camera strictly inside a medium's box gets that medium as the sensor's medium. Overlapping
  media boxes are refused (Mitsuba cannot nest index-matched media).
- max_depth is Mitsuba's (1: emitters seen directly, 2: direct lighting, -1: unlimited); volpath
  does not count null-BSDF crossings (the medium boxes) as bounces.
"""
from __future__ import annotations

import math
import os
import pathlib
import threading

import numpy as np



def _find_libllvm19() -> str | None:
    """The dynamic linker's libLLVM 19 (Debian's libllvm19), as `ldconfig -p` lists it."""
    import subprocess
    try:
        listing = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    for line in listing.splitlines():
        name, _, path = line.strip().partition(" => ")
        if name.startswith("libLLVM.so.19") or name.startswith("libLLVM-19.so"):
            return path.strip()
    return None


if "DRJIT_LIBLLVM_PATH" not in os.environ:
    # drjit picks Debian's default libLLVM (15) otherwise, which crashes on `fminimum`
    _llvm = _find_libllvm19()
    if _llvm:
        os.environ["DRJIT_LIBLLVM_PATH"] = _llvm

import drjit as dr  # noqa: E402  (after DRJIT_LIBLLVM_PATH)
import mitsuba as mi  # noqa: E402

GROUND_HALF_EXTENT = 1.0e6  # m: the "infinite" ground rectangle spans ±this in x and z
FAR_CLIP = 1.0e8            # m: past the ground's far corners
NEAR_CLIP = 1.0e-4          # m

_lock = threading.Lock()
_chosen_variant: str | None = None


def default_variant() -> str:
    """llvm_ad_rgb when drjit's LLVM backend loads with a usable libLLVM, else scalar_rgb."""
    global _chosen_variant
    if _chosen_variant is None:
        variant = "scalar_rgb"
        path = os.environ.get("DRJIT_LIBLLVM_PATH")
        if path and os.path.exists(path) and "llvm_ad_rgb" in mi.variants():
            try:
                mi.set_variant("llvm_ad_rgb")
                if dr.has_backend(dr.JitBackend.LLVM):
                    variant = "llvm_ad_rgb"
            except Exception:  # noqa: BLE001 - any failure to start the JIT: fall back
                variant = "scalar_rgb"
        _chosen_variant = variant
    return _chosen_variant


# ----------------------------------------------------------------------------- geometry

def _vec3(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{what}: expected 3 finite numbers, got {x!r}")
    return a


def _rgb(x, what: str) -> list[float]:
    a = np.asarray(x, dtype=np.float64).reshape(-1)
    if a.shape == (1,):
        a = np.repeat(a, 3)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ValueError(f"{what}: expected a non-negative RGB triple, got {x!r}")
    return [float(c) for c in a]


def camera_frame(camera: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w, u, v): view direction, image right, image up (unit vectors)."""
    p = _vec3(camera["position"], "camera.position")
    w = _vec3(camera["look_at"], "camera.look_at") - p
    if np.linalg.norm(w) == 0:
        raise ValueError("camera.look_at equals camera.position")
    w /= np.linalg.norm(w)
    u = np.cross(w, _vec3(camera.get("up", [0, 1, 0]), "camera.up"))
    if np.linalg.norm(u) < 1e-9:
        raise ValueError("camera.up is parallel to the view direction")
    u /= np.linalg.norm(u)
    return w, u, np.cross(u, w)


def pixel_directions(camera: dict, px, py) -> np.ndarray:
    """Unit ray directions (..., 3) through image-plane points (px, py) in pixel units
    ((0, 0) the top-left corner, (W, H) the bottom-right; pixel centres at +0.5)."""
    w, u, v = camera_frame(camera)
    width, height = int(camera["width"]), int(camera["height"])
    t = math.tan(math.radians(float(camera["fov"])) / 2)
    sx = (2 * np.asarray(px, np.float64) / width - 1) * t * width / height
    sy = (1 - 2 * np.asarray(py, np.float64) / height) * t
    d = w + sx[..., None] * u + sy[..., None] * v
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def project(camera: dict, point) -> tuple[float, float]:
    """Image-plane coordinates (px, py) in pixel units of a world point in front of the camera."""
    w, u, v = camera_frame(camera)
    d = _vec3(point, "point") - _vec3(camera["position"], "camera.position")
    z = float(d @ w)
    if z <= 0:
        raise ValueError("point is behind the camera")
    width, height = int(camera["width"]), int(camera["height"])
    t = math.tan(math.radians(float(camera["fov"])) / 2)
    sx, sy = float(d @ u) / z, float(d @ v) / z
    return (sx / (t * width / height) + 1) * width / 2, (1 - sy / t) * height / 2


def medium_lattice(m: dict) -> tuple[np.ndarray, np.ndarray, "float | np.ndarray"]:
    """(density float32 [nx, ny, nz], lattice min corner, voxel) of one media entry, validated
    (voxel: a float, or a (3,) array where the entry gave a triple)."""
    d = np.asarray(m["density"], dtype=np.float32)
    if d.ndim != 3 or min(d.shape) < 1:
        raise ValueError(f"medium density: expected a 3-D array, got shape {d.shape}")
    if not np.all(np.isfinite(d)) or np.any(d < 0):
        raise ValueError("medium density: values must be finite and >= 0")
    if np.ndim(m["voxel"]) == 0:
        voxel = float(m["voxel"])
        if not voxel > 0:
            raise ValueError(f"medium voxel: must be > 0, got {voxel}")
    else:
        voxel = _vec3(m["voxel"], "medium voxel")
        if not np.all(voxel > 0):
            raise ValueError(f"medium voxel: must be > 0, got {m['voxel']!r}")
    return d, _vec3(m["origin"], "medium origin"), voxel


def medium_box(m: dict) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) world corners of the box Mitsuba gives the medium (padded for trilinear/zero)."""
    d, origin, voxel = medium_lattice(m)
    lo, hi = origin, origin + np.array(d.shape, np.float64) * voxel
    if m.get("filter", "nearest") == "trilinear" and m.get("border", "clamp") == "zero":
        lo, hi = lo - voxel, hi + voxel
    return lo, hi


# ----------------------------------------------------------------------------- scene dict

def _transform(matrix) -> "mi.ScalarTransform4f":
    return mi.ScalarTransform4f(np.asarray(matrix, dtype=np.float64).tolist())


def _medium_dict(m: dict) -> tuple[dict, np.ndarray, np.ndarray]:
    d, origin, voxel = medium_lattice(m)
    filt = m.get("filter", "nearest")
    if filt not in ("nearest", "trilinear"):
        raise ValueError(f"medium filter: 'nearest' or 'trilinear', got {filt!r}")
    border = m.get("border", "clamp")
    if border not in ("clamp", "zero"):
        raise ValueError(f"medium border: 'clamp' or 'zero', got {border!r}")
    spectral = np.ndim(m["sigma_t"]) != 0
    sigma_t = _rgb(m["sigma_t"], "medium sigma_t") if spectral else float(m["sigma_t"])
    if not spectral and not sigma_t >= 0:
        raise ValueError(f"medium sigma_t: must be >= 0, got {sigma_t}")
    phase_type = m.get("phase", "hg")
    if phase_type not in ("hg", "rayleigh"):
        raise ValueError(f"medium phase: 'hg' or 'rayleigh', got {phase_type!r}")
    g = float(m.get("g", 0.0))
    if not -1 < g < 1:
        raise ValueError(f"medium g: must be in (-1, 1), got {g}")
    albedo = m.get("albedo", 1.0)
    if np.ndim(albedo) == 0:
        if not 0 <= float(albedo) <= 1:
            raise ValueError(f"medium albedo: must be in [0, 1], got {albedo}")
        albedo_value: object = float(albedo)
    else:
        albedo_value = {"type": "rgb", "value": _rgb(albedo, "medium albedo")}

    if filt == "trilinear" and border == "zero":
        d = np.pad(d, 1)
        origin = origin - voxel
    lo = origin
    extent = np.array(d.shape, np.float64) * voxel
    hi = lo + extent
    zyx = np.transpose(d, (2, 1, 0))  # [x,y,z] -> [z,y,x]
    if spectral:  # channels last: [z, y, x, 3]
        zyx = zyx[..., None] * np.asarray(sigma_t, np.float32)
    grid = mi.VolumeGrid(np.ascontiguousarray(zyx, dtype=np.float32))
    # unit cube -> lattice box: translate(origin) * scale(extent)
    to_world = np.diag([*extent, 1.0])
    to_world[:3, 3] = lo
    medium = {
        "type": "heterogeneous",
        "sigma_t": {"type": "gridvolume", "grid": grid, "filter_type": filt, "wrap_mode": "clamp",
                    "to_world": _transform(to_world)},
        "scale": 1.0 if spectral else sigma_t,
        "albedo": albedo_value,
        "has_spectral_extinction": spectral,  # False for grey extinction: plain delta tracking
        "phase": {"type": "rayleigh"} if phase_type == "rayleigh" else {"type": "hg", "g": g},
    }
    return medium, lo, hi


def scene_dict(desc: dict, spp: int, max_depth: int) -> dict:
    """The Mitsuba scene dict for desc (the variant must be set already)."""
    cam = desc["camera"]
    width, height = int(cam["width"]), int(cam["height"])
    if width < 1 or height < 1:
        raise ValueError("camera width and height must be >= 1")
    fov = float(cam["fov"])
    if not 0 < fov < 180:
        raise ValueError(f"camera fov: must be in (0, 180), got {fov}")
    position = _vec3(cam["position"], "camera.position")
    camera_frame(cam)  # validates look_at / up
    sensor = {
        "type": "perspective",
        "fov": fov,
        "fov_axis": "y",
        "near_clip": NEAR_CLIP,
        "far_clip": FAR_CLIP,
        "to_world": mi.ScalarTransform4f().look_at(
            origin=position.tolist(), target=_vec3(cam["look_at"], "camera.look_at").tolist(),
            up=_vec3(cam.get("up", [0, 1, 0]), "camera.up").tolist()),
        "sampler": {"type": "independent", "sample_count": int(spp)},
        "film": {"type": "hdrfilm", "width": width, "height": height, "pixel_format": "rgb",
                 "component_format": "float32", "rfilter": {"type": "box"}, "sample_border": False},
    }
    scene: dict = {"type": "scene", "integrator": {"type": "volpath", "max_depth": int(max_depth)}}

    sun = desc.get("sun")
    if sun is not None:
        s = _vec3(sun["direction"], "sun.direction")
        if np.linalg.norm(s) == 0:
            raise ValueError("sun.direction is zero")
        scene["sun"] = {"type": "directional", "direction": (-s / np.linalg.norm(s)).tolist(),
                        "irradiance": {"type": "rgb", "value": _rgb(sun["irradiance"], "sun.irradiance")}}
    sky = desc.get("sky")
    if sky is not None:
        scene["sky"] = {"type": "constant", "radiance": {"type": "rgb", "value": _rgb(sky, "sky")}}
    ground = desc.get("ground")
    if ground is not None:
        s, y0 = GROUND_HALF_EXTENT, float(ground.get("y", 0.0))
        # rectangle: [-1, 1]^2 in local xy, normal +z (one-sided diffuse). Local x -> x, y -> -z,
        # z -> +y (a proper rotation), so the lit side faces +y.
        m = [[s, 0, 0, 0], [0, 0, 1, y0], [0, -s, 0, 0], [0, 0, 0, 1]]
        scene["ground"] = {"type": "rectangle", "to_world": _transform(m),
                           "bsdf": {"type": "diffuse",
                                    "reflectance": {"type": "rgb", "value": _rgb(ground["albedo"], "ground.albedo")}}}

    boxes = []
    for n, m in enumerate(desc.get("media") or []):
        if float(np.max(np.asarray(m["density"]), initial=0.0)) * float(np.max(m["sigma_t"])) <= 0:
            medium_lattice(m)
            continue  # an empty medium changes nothing (and a zero majorant is best avoided)
        medium, lo, hi = _medium_dict(m)
        for other, (olo, ohi) in boxes:
            if np.all(np.minimum(hi, ohi) - np.maximum(lo, olo) > 1e-9):
                raise ValueError(f"media[{n}] overlaps media[{other}]: Mitsuba cannot nest media")
        boxes.append((n, (lo, hi)))
        key = f"medium_{n}"
        scene[key] = medium
        centre, half = (lo + hi) / 2, (hi - lo) / 2
        box = np.diag([*half, 1.0])
        box[:3, 3] = centre
        scene[f"medium_box_{n}"] = {"type": "cube", "to_world": _transform(box), "bsdf": {"type": "null"},
                                    "interior": {"type": "ref", "id": key}}
        if np.all(position > lo) and np.all(position < hi):
            sensor["medium"] = {"type": "ref", "id": key}

    for n, sp in enumerate(desc.get("spheres") or []):
        entry = {"type": "sphere", "center": _vec3(sp["center"], "sphere center").tolist(),
                 "radius": float(sp["radius"]),
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": _rgb(sp.get("albedo", [0, 0, 0]), "sphere albedo")}}}
        if sp.get("emission") is not None:
            entry["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": _rgb(sp["emission"], "sphere emission")}}
        scene[f"sphere_{n}"] = entry

    scene["sensor"] = sensor
    return scene


# ----------------------------------------------------------------------------- rendering

def render(desc: dict, spp: int, max_depth: int, seed: int = 0, variant: str | None = None,
           threads: int | None = None) -> np.ndarray:
    """Renders desc with Mitsuba's volpath integrator; returns linear RGB float32 (height, width, 3),
    row 0 at the top.

    variant: a Mitsuba RGB variant ("llvm_ad_rgb", "scalar_rgb"); None picks llvm_ad_rgb when the
    LLVM backend works, else scalar_rgb. threads: drjit's worker thread count (None: leave it).
    """
    if spp < 1:
        raise ValueError("spp must be >= 1")
    if max_depth == 0 or max_depth < -1:
        raise ValueError("max_depth must be -1 or >= 1")
    with _lock:  # the variant and thread count are process-global
        mi.set_variant(variant or default_variant())
        if threads is not None:
            dr.set_thread_count(int(threads))
        scene = mi.load_dict(scene_dict(desc, spp, max_depth))
        image = mi.render(scene, seed=int(seed), spp=int(spp))
        out = np.array(image, dtype=np.float32)
    return np.ascontiguousarray(out[..., :3])


# ----------------------------------------------------------------------------- VDB input

def read_density_vdb(path, grid: str = "density", extent: str = "active", dims=None) -> dict:
    """Reads a float grid of a World Generator .vdb into the harness's medium layout.

    Returns {"density": float32 [nx, ny, nz] indexed [i, j, k] = x, y, z, "origin": min corner
    (3,) of the array's voxel [0, 0, 0], "voxel": edge}. extent "active": the array spans the
    grid's active-voxel bounding box; "lattice": from index (0, 0, 0) (our lattice origin, or the
    box minimum when it is lower) to the box maximum, or to dims − 1 when dims (the lattice's
    voxel counts, ceil((max − min)/voxel_size) per axis, which the file does not record) is given.
    For trilinear media with the "clamp" border, pass dims: the clamped border is the lattice's.
    Only transforms that are a uniform scale plus a translation (what `worldgen build` writes:
    voxel (0, 0, 0)'s centre at the translation) are accepted. The file is read by grid name,
    so grid types pyopenvdb does not know (our Int32 `type`/`material`) do not matter.
    """
    import pyopenvdb  # Debian's python3-openvdb

    g = pyopenvdb.read(str(pathlib.Path(path)), grid)
    if g.valueTypeName != "float":
        raise ValueError(f"{path}: grid {grid!r} holds {g.valueTypeName}, not float")
    tr = g.transform
    if not tr.isLinear:
        raise ValueError(f"{path}: grid {grid!r} has a non-linear transform")
    c0 = np.array(tr.indexToWorld((0, 0, 0)), np.float64)
    axes = np.array([np.array(tr.indexToWorld(e), np.float64) - c0 for e in np.eye(3)])  # rows: index axes
    voxel = float(axes[0, 0])
    if not voxel > 0 or not np.allclose(axes, np.eye(3) * voxel, rtol=1e-6, atol=1e-9 * max(voxel, 1.0)):
        raise ValueError(f"{path}: grid {grid!r} transform is not a uniform scale plus translation:\n{axes}")
    if extent not in ("active", "lattice"):
        raise ValueError(f"extent: 'active' or 'lattice', got {extent!r}")
    if dims is not None and extent != "lattice":
        raise ValueError("dims needs extent='lattice'")
    if g.activeVoxelCount() == 0:
        imin, imax = np.zeros(3, np.int64), np.full(3, -1, np.int64)
    else:
        imin, imax = (np.array(c, np.int64) for c in g.evalActiveVoxelBoundingBox())
    if extent == "lattice":
        imin = np.minimum(imin, 0)
        if dims is not None:
            dims = np.array(dims, np.int64).reshape(3)
            if np.any(imin < 0) or np.any(imax >= dims):
                raise ValueError(f"{path}: active voxels {imin.tolist()}..{imax.tolist()} outside the lattice {dims.tolist()}")
            imax = dims - 1
    dense = np.zeros(tuple(int(n) for n in imax - imin + 1), np.float32)
    if dense.size:
        g.copyToArray(dense, ijk=tuple(int(i) for i in imin))
    return {"density": dense, "origin": c0 + imin * voxel - voxel / 2, "voxel": voxel}
