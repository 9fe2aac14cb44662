// SPEC.md §6: volumes while rendering — NanoVDB grids, hierarchical DDA over the sparse
// tree, media segments, point lookups and majorant grids for trackers, iso-surfaces of solid
// and water types.
#include <worldgen/volume/render_volume.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nanovdb/util/HDDA.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/Ray.h>

#include <worldgen/core/error.h>
#include <worldgen/volume/grids_impl.h>

namespace wg::volume {

namespace {
using RayT = nanovdb::Ray<float>;
using Vec3n = nanovdb::Vec3f;
using model::ElementType;

// (type, material) packed in one int32 so a lookup reads both: the volume's 16-bit codes
// index a table of these (decisions 60)
constexpr int32_t pack(int32_t type, int32_t material) { return (type << 16) | (material & 0xffff); }
constexpr int32_t type_of(int32_t code) { return code >> 16; }
constexpr int32_t material_of(int32_t code) { return code & 0xffff; }
constexpr int32_t kCloud = int32_t(ElementType::Cloud), kWater = int32_t(ElementType::Water);

// the two iso-surface fields: solids (every occupying type but water) and water
enum class SurfaceKind { None, Solid, Water };
constexpr SurfaceKind surface_kind(int32_t type) {
  if (type == kWater) return SurfaceKind::Water;
  return model::occupies(type) ? SurfaceKind::Solid : SurfaceKind::None;
}

// trilinear weights of the 8 voxel centres around cell-space point q (voxel i spans [i, i+1))
struct Trilinear {
  int i, j, k;
  float u, v, w;
  explicit Trilinear(const Vec3n& q) {
    const float x = q[0] - 0.5f, y = q[1] - 0.5f, z = q[2] - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    i = int(fx), j = int(fy), k = int(fz);
    u = x - fx, v = y - fy, w = z - fz;
  }
  float weight(int c) const { return ((c & 1) ? u : 1 - u) * (((c >> 1) & 1) ? v : 1 - v) * (((c >> 2) & 1) ? w : 1 - w); }
  nanovdb::Coord corner(int c) const { return {i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)}; }
};

using DensityAcc = nanovdb::DefaultReadAccessor<float>;

// a voxel's packed (type, material): its code looked up in the volume's table
class CodeAcc {
 public:
  CodeAcc(const nanovdb::NanoGrid<int16_t>& grid, const int32_t* packed) : m_acc(grid.getAccessor()), m_packed(packed) {}
  int32_t getValue(const nanovdb::Coord& ijk) const { return m_packed[size_t(m_acc.getValue(ijk))]; }

 private:
  nanovdb::DefaultReadAccessor<int16_t> m_acc;
  const int32_t* m_packed;
};
}  // namespace

struct RenderVolume::Impl {
  nanovdb::GridHandle<nanovdb::HostBuffer> density_handle, code_handle;
  const nanovdb::NanoGrid<float>* density = nullptr;
  const nanovdb::NanoGrid<int16_t>* code = nullptr;
  std::shared_ptr<const Grids> grids;  // the baked grids, for iteration over active voxels and tiles
  std::vector<int32_t> class_table;    // the packed (type, material) of each code
  int32_t packed_of(int16_t c) const { return class_table[size_t(c)]; }
  Vec3i dims;
  int32_t only_material = -1;  // ≥ 0: every active voxel is cloud of this material (air is 0 density)

  struct Accessors {
    DensityAcc d;
    CodeAcc c;
  };
  Accessors accessors() const { return {density->getAccessor(), CodeAcc(*code, class_table.data())}; }

  // --- sampling: what the grids hold around a point -------------------------------------

  // the solid and water fields at cell-space point q, trilinear between voxel centres;
  // `material` (if given) gets the material of the surface voxel of `kind` there: the nearest
  // partly covered voxel (density < 1), else the nearest one (full voxels deep in a terrain
  // hold its bedrock, not what its surface is dressed in)
  static void fields(Accessors& a, const Vec3n& q, float& solid, float& water, SurfaceKind kind = SurfaceKind::None,
                     int32_t* material = nullptr, int32_t* type = nullptr) {
    const Trilinear tl(q);
    solid = water = 0.0f;
    float best = -1.0f;
    for (int c = 0; c < 8; ++c) {
      const nanovdb::Coord ijk = tl.corner(c);
      if (!a.d.isActive(ijk)) continue;
      const int32_t code = a.c.getValue(ijk);
      const SurfaceKind k = surface_kind(type_of(code));
      if (k == SurfaceKind::None) continue;
      const float dv = a.d.getValue(ijk), wt = tl.weight(c);
      (k == SurfaceKind::Solid ? solid : water) += wt * dv;
      const float score = wt + (dv < 1.0f ? 2.0f : 0.0f);
      if (material && k == kind && score > best) {
        best = score;
        *material = material_of(code);
        if (type) *type = type_of(code);
      }
    }
  }

  static float voxel(Accessors& a, SurfaceKind kind, const nanovdb::Coord& ijk) {
    if (!a.d.isActive(ijk) || surface_kind(type_of(a.c.getValue(ijk))) != kind) return 0.0f;
    return a.d.getValue(ijk);
  }

  // Levoy's smooth gradient: central differences at the eight surrounding centres, trilinear
  static Vec3f gradient(Accessors& a, SurfaceKind kind, const Vec3n& q) {
    const Trilinear tl(q);
    Vec3f g{};
    for (int c = 0; c < 8; ++c) {
      const nanovdb::Coord p = tl.corner(c);
      const Vec3f gc(voxel(a, kind, p.offsetBy(1, 0, 0)) - voxel(a, kind, p.offsetBy(-1, 0, 0)),
                     voxel(a, kind, p.offsetBy(0, 1, 0)) - voxel(a, kind, p.offsetBy(0, -1, 0)),
                     voxel(a, kind, p.offsetBy(0, 0, 1)) - voxel(a, kind, p.offsetBy(0, 0, -1)));
      g += gc * (0.5f * tl.weight(c));
    }
    return g;
  }

  float cloud_voxel(DensityAcc& d, CodeAcc& c, const nanovdb::Coord& ijk, int32_t& material) const {
    if (only_material >= 0) {
      // one lookup: air and inactive voxels hold the background density 0
      material = only_material;
      return d.getValue(ijk);
    }
    if (!d.isActive(ijk)) return 0.0f;
    const int32_t packed = c.getValue(ijk);
    if (type_of(packed) != kCloud) return 0.0f;
    material = material_of(packed);
    return d.getValue(ijk);
  }

  // the cloud medium at cell-space point q (inside the lattice)
  float cloud(DensityAcc& d, CodeAcc& c, const Vec3n& q, Filter filter, int32_t& material) const {
    if (filter == Filter::Nearest) return cloud_voxel(d, c, nanovdb::RoundDown<nanovdb::Coord>(q), material);
    const Trilinear tl(q);
    float sum = 0.0f, best = -1.0f;
    for (int n = 0; n < 8; ++n) {
      nanovdb::Coord ijk = tl.corner(n);
      ijk = nanovdb::Coord(std::clamp(ijk[0], 0, dims.x - 1), std::clamp(ijk[1], 0, dims.y - 1), std::clamp(ijk[2], 0, dims.z - 1));
      int32_t m = -1;
      const float dv = cloud_voxel(d, c, ijk, m);
      if (dv <= 0.0f) continue;
      const float wt = tl.weight(n);
      sum += wt * dv;
      if (wt > best) {
        best = wt;
        material = m;
      }
    }
    return sum;
  }
};

RenderVolume::RenderVolume(const BakedVolume& v) : m(std::make_unique<Impl>()), m_name(v.name()), m_lattice(v.lattice()) {
  ensure_openvdb();
  m->grids = v.shared_grids();
  const Grids& g = *m->grids;
  m->dims = m_lattice.dims;
  // every class but code 0's is held by some stored voxel
  for (size_t c = 0; c < g.classes.size(); ++c) {
    const auto [type, material] = g.classes[c];
    if (type < 0 || type >= model::kElementTypeCount || material < 0 || material > 0xffff)
      throw InputError(fmt::format("volume '{}': class ({}, {}) outside the renderer's range (types 0 … {}, materials 0 … 65535)", m_name,
                              type, material, model::kElementTypeCount - 1));
    m->class_table.push_back(pack(type, material));
    if (c == 0) continue;
    m_has_media = m_has_media || is_medium(type);
    m_has_clouds = m_has_clouds || type == kCloud;
    m_has_surfaces = m_has_surfaces || is_surface(type);
  }
  for (auto it = g.code->cbeginValueOn(); it; ++it)
    if (is_medium(type_of(m->packed_of(*it)))) m_medium_voxels += it.getVoxelCount();
  // the one-lookup path: every stored voxel is cloud of one material, and air is exactly 0
  // wherever a density is stored but not active
  if (g.classes.size() == 2 && g.classes[1].type == kCloud && g.density->background() == 0.0f) m->only_material = g.classes[1].material;
  m_only_cloud_material = m->only_material;
  m->density_handle = nanovdb::openToNanoVDB(*g.density);
  m->code_handle = nanovdb::openToNanoVDB(*g.code);
  m->density = m->density_handle.grid<float>();
  m->code = m->code_handle.grid<int16_t>();
  WG_CHECK(m->density && m->code);
}

RenderVolume::~RenderVolume() = default;

uint64_t RenderVolume::estimate_bytes(const BakedVolume& v) {
  const Grids& g = v.grids();
  // NanoVDB: per leaf, lower and upper node of each grid (the baked grids are shared, not copied)
  const auto counts = g.density->tree().nodeCount();  // leaf, lower, upper (root last)
  const uint64_t leaves = counts[0], lower = counts.size() > 1 ? counts[1] : 0, upper = counts.size() > 2 ? counts[2] : 0;
  const uint64_t nano_float = leaves * sizeof(nanovdb::NanoLeaf<float>) + lower * sizeof(nanovdb::NanoLower<float>) +
                              upper * sizeof(nanovdb::NanoUpper<float>) + 4096;
  const uint64_t nano_code = leaves * sizeof(nanovdb::NanoLeaf<int16_t>) + lower * sizeof(nanovdb::NanoLower<int16_t>) +
                             upper * sizeof(nanovdb::NanoUpper<int16_t>) + 4096;
  return nano_float + nano_code;
}

uint64_t RenderVolume::memory_bytes() const { return m->density_handle.size() + m->code_handle.size(); }

namespace {

// --- traversal: which cells a ray crosses ---------------------------------------------

// The ray in cell space (voxel i spans [i, i+1)), clipped to the lattice; t stays the world
// distance because the direction is divided by the voxel size too.
bool to_cells(const Lattice& l, const Vec3f& o, const Vec3f& d, float& tmin, float& tmax, Vec3n& eye, Vec3n& dir) {
  const auto inv_v = float(1.0 / l.voxel);
  eye = Vec3n(float(double(o.x) - l.origin.x) * inv_v, float(double(o.y) - l.origin.y) * inv_v, float(double(o.z) - l.origin.z) * inv_v);
  dir = Vec3n(d.x * inv_v, d.y * inv_v, d.z * inv_v);
  const float hi[3] = {float(l.dims.x), float(l.dims.y), float(l.dims.z)};
  for (int a = 0; a < 3; ++a) {
    if (dir[a] == 0.0f) {
      if (eye[a] < 0.0f || eye[a] > hi[a]) return false;
      continue;
    }
    float t0 = (0.0f - eye[a]) / dir[a], t1 = (hi[a] - eye[a]) / dir[a];
    if (t0 > t1) std::swap(t0, t1);
    tmin = std::max(tmin, t0);
    tmax = std::min(tmax, t1);
  }
  return tmin < tmax;
}

// Walks the HDDA over [tmin, tmax], calling visit(t0, t1, ijk, dim) for each node or voxel
// the ray crosses; visit returns false to stop.
template <typename Acc, typename Visit>
void walk(const Acc& acc, const Vec3n& eye, const Vec3n& dir, float tmin, float tmax, Visit&& visit) {
  RayT ray(eye, dir, tmin, tmax);
  const float nudge = 1e-4f;  // in cells: enough to land inside the next voxel
  const float inv_major = 1.0f / std::max({std::fabs(dir[0]), std::fabs(dir[1]), std::fabs(dir[2])});
  const auto cell_at = [&](float t) { return nanovdb::RoundDown<nanovdb::Coord>(ray(t) + dir * (nudge * inv_major)); };
  nanovdb::Coord ijk = cell_at(tmin);
  nanovdb::HDDA<RayT, nanovdb::Coord> hdda(ray, int(acc.getDim(ijk, ray)));
  float t = tmin;
  for (int guard = 0; guard < 1 << 24; ++guard) {
    const float tn = std::min(hdda.next(), tmax);
    if (tn > t && !visit(t, tn, ijk, hdda.dim())) return;
    if (!hdda.step()) return;
    t = std::max(hdda.time(), t);
    if (t >= tmax) return;
    ijk = cell_at(t);
    hdda.update(ray, int(acc.getDim(ijk, ray)));
  }
}

// --- events: iso-surface crossings along the walk -------------------------------------

// Follows the solid and water fields along the ray and reports the first crossing: entering
// a solid; entering water, or leaving it when the ray starts inside water. The fields are
// sampled at the end of every voxel crossed (twice per voxel of a tile's length) and where
// the ray comes back from empty space; a crossing is bisected to 1/4096 of its step.
class SurfaceSearch {
 public:
  SurfaceSearch(RenderVolume::Impl::Accessors& a, const Vec3n& eye, const Vec3n& dir, bool water, bool inside_water)
      : m_a(a), m_eye(eye), m_dir(dir), m_water(water), m_inside(inside_water) {}

  Vec3n point(float t) const { return Vec3n(m_eye[0] + m_dir[0] * t, m_eye[1] + m_dir[1] * t, m_eye[2] + m_dir[2] * t); }

  void prime(float t, bool from_empty) {
    m_t = t;
    if (from_empty) {
      m_solid = 0.0f;
      m_water_f = m_inside ? 1.0f : 0.0f;
    } else {
      sample_fields(point(t), m_solid, m_water_f);
    }
    m_primed = true;
  }
  bool primed() const { return m_primed; }
  /// @brief After prime(t, false): whether t lies inside a solid; then `hit` is a crossing at t
  /// (a ray starting in rock sees rock, and no light reaches a point inside it).
  bool inside_solid(SurfaceCrossing& hit, const Vec3f& world_dir) const {
    if (m_solid < 0.5f) return false;
    hit.t = m_t;
    float s, w;
    int32_t material = -1, type = int32_t(ElementType::Rock);
    RenderVolume::Impl::fields(m_a, point(m_t), s, w, SurfaceKind::Solid, &material, &type);
    hit.material = std::max(material, 0);
    hit.type = type;
    const Vec3f grad = RenderVolume::Impl::gradient(m_a, SurfaceKind::Solid, point(m_t));
    hit.normal = dot(grad, grad) > 0 ? normalize(-grad) : -world_dir;
    return true;
  }
  void unprime() { m_primed = false; }

  /// @brief Samples the fields at t; true if a crossing lies in (previous sample, t], then
  /// `hit` is filled.
  bool advance(float t, SurfaceCrossing& hit, const Vec3f& world_dir) {
    float s, w;
    sample_fields(point(t), s, w);
    const bool solid_in = m_solid < 0.5f && s >= 0.5f;
    const bool water_x = m_water && (m_inside ? (m_water_f >= 0.5f && w < 0.5f) : (m_water_f < 0.5f && w >= 0.5f));
    if (solid_in || water_x) {
      finish(solid_in ? SurfaceKind::Solid : SurfaceKind::Water, m_t, t, hit, world_dir);
      return true;
    }
    m_solid = s;
    m_water_f = w;
    m_t = t;
    return false;
  }

 private:
  void sample_fields(const Vec3n& q, float& s, float& w) const { RenderVolume::Impl::fields(m_a, q, s, w); }

  float field_of(SurfaceKind kind, float t) const {
    float s, w;
    sample_fields(point(t), s, w);
    return kind == SurfaceKind::Solid ? s : w;
  }

  // bisect [lo, hi] on the field that crossed; take the material of its surface voxel there
  // and the normal from the smooth gradient
  void finish(SurfaceKind kind, float lo, float hi, SurfaceCrossing& hit, const Vec3f& world_dir) const {
    const bool lo_inside = field_of(kind, lo) >= 0.5f;
    for (int it = 0; it < 12; ++it) {
      const float mid = 0.5f * (lo + hi);
      ((field_of(kind, mid) >= 0.5f) == lo_inside ? lo : hi) = mid;
    }
    hit.t = hi;
    float s, w;
    int32_t material = -1, type = kind == SurfaceKind::Water ? kWater : int32_t(ElementType::Rock);
    RenderVolume::Impl::fields(m_a, point(hi), s, w, kind, &material, &type);
    if (material < 0) RenderVolume::Impl::fields(m_a, point(lo), s, w, kind, &material, &type);
    hit.material = std::max(material, 0);
    hit.type = type;
    const Vec3f grad = RenderVolume::Impl::gradient(m_a, kind, point(hi));
    hit.normal = dot(grad, grad) > 0 ? normalize(-grad) : -world_dir;
  }

  RenderVolume::Impl::Accessors& m_a;
  Vec3n m_eye, m_dir;
  bool m_water, m_inside;
  bool m_primed = false;
  float m_t = 0.0f, m_solid = 0.0f, m_water_f = 0.0f;
};

}  // namespace

// One walk for march() and optical_depth(): emits medium pieces in ray order through
// `piece(t0, t1, density, material, type)` and returns the first surface crossing.
// `water_events`: whether water surfaces are crossings (camera rays; shadow rays of volpath).
template <typename Piece>
static SurfaceCrossing traverse(const RenderVolume::Impl& m, const Lattice& lattice, bool has_surfaces, bool has_clouds,
                                const Vec3f& o, const Vec3f& d, float tmin, float tmax, const MarchOptions& opt,
                                bool water_events, Piece&& piece) {
  SurfaceCrossing hit;
  Vec3n eye, dir;
  if (!to_cells(lattice, o, d, tmin, tmax, eye, dir)) return hit;
  auto a = m.accessors();
  const bool find = opt.find_surface && has_surfaces;
  const bool trilinear = opt.filter == Filter::Trilinear && has_clouds;
  SurfaceSearch search(a, eye, dir, water_events, opt.inside_water);
  if (find && opt.inside_water) search.prime(tmin, false);
  const float voxel_t = 1.0f / std::max({std::fabs(dir[0]), std::fabs(dir[1]), std::fabs(dir[2])});  // t across one voxel, at most

  // medium pieces of [t0, t1] in one cell: constant, or trilinear at half-voxel midpoints
  const auto emit = [&](float t0, float t1, int dim, float dens, int32_t code, bool active) {
    const int32_t type = type_of(code);
    if (trilinear && (!active || type == kCloud)) {
      const int n = 2 * dim;
      const float dt = (t1 - t0) / float(n);
      for (int s = 0; s < n; ++s) {
        const float tm = t0 + dt * (float(s) + 0.5f);
        int32_t material = 0;
        const float dv = m.cloud(a.d, a.c, search.point(tm), Filter::Trilinear, material);
        if (dv > 0.0f) piece(t0 + dt * float(s), t0 + dt * float(s + 1), dv, material, kCloud);
      }
      return;
    }
    if (active && (type == kCloud || (type == kWater && opt.water_medium))) piece(t0, t1, dens, material_of(code), type);
  };

  float region_start = tmin;
  walk(a.d, eye, dir, tmin, tmax, [&](float t0, float t1, const nanovdb::Coord& ijk, int dim) {
    const float from = region_start;
    region_start = t0;
    if (!a.d.isActive(ijk)) {
      if (trilinear && dim == 1) emit(t0, t1, 1, 0.0f, 0, false);
      if (!find || !search.primed() || !opt.inside_water) {
        if (dim > 1) search.unprime();
        return true;
      }
      // leaving the fields into empty space: one sample a voxel in, then re-prime later
      const float te = dim == 1 ? t1 : std::min(t1, t0 + voxel_t);
      if (search.advance(te, hit, d)) return false;
      if (dim > 1) search.unprime();
      return true;
    }
    const int32_t code = a.c.getValue(ijk);
    const float dens = a.d.getValue(ijk);
    if (!find) {
      emit(t0, t1, dim, dens, code, true);
      return true;
    }
    if (!search.primed()) {
      search.prime(from, t0 > tmin);
      if (t0 <= tmin && search.inside_solid(hit, d)) return false;
      // the field may have risen past 0.5 in the empty stretch before this voxel
      if (search.advance(t0, hit, d)) return false;
    }
    // the fields cross 0.5 only near voxels of a surface type: elsewhere the next sample
    // (bisected back over the skipped stretch) finds any crossing
    if (!is_surface(type_of(code)) && !opt.inside_water) {
      emit(t0, t1, dim, dens, code, true);
      return true;
    }
    const int steps = dim > 1 ? 2 * dim : 1;  // tiles: sample along them too
    float last = t0;
    for (int s = 1; s <= steps; ++s) {
      const float t = t0 + (t1 - t0) * float(s) / float(steps);
      if (search.advance(t, hit, d)) {
        if (hit.t > t0) emit(t0, hit.t, dim, dens, code, true);
        return false;
      }
      last = t;
    }
    emit(t0, last, dim, dens, code, true);
    return true;
  });
  return hit;
}

SurfaceCrossing RenderVolume::march(const Vec3f& o, const Vec3f& d, float tmin, float tmax, std::vector<MediumSegment>* segments,
                                    const MarchOptions& opt) const {
  return traverse(*m, m_lattice, m_has_surfaces, m_has_clouds, o, d, tmin, tmax, opt, true,
                  [&](float t0, float t1, float dens, int32_t material, int32_t type) {
                    if (!segments) return;
                    auto& s = *segments;
                    if (!s.empty() && s.back().t1 == t0 && s.back().density == dens && s.back().material == material && s.back().type == type)
                      s.back().t1 = t1;
                    else
                      s.push_back({t0, t1, dens, material, type});
                  });
}

Vec3f RenderVolume::optical_depth(const Vec3f& o, const Vec3f& d, float tmin, float tmax, const Vec3f* sigma_t, const MarchOptions& options,
                                  bool& blocked) const {
  MarchOptions opt = options;
  Vec3f tau{};
  if (opt.coarse_blocking) {
    Vec3n eye, dir;
    if (!to_cells(m_lattice, o, d, tmin, tmax, eye, dir)) return tau;
    auto a = m->accessors();
    walk(a.d, eye, dir, tmin, tmax, [&](float t0, float t1, const nanovdb::Coord& ijk, int) {
      if (!a.d.isActive(ijk)) return true;
      const int32_t code = a.c.getValue(ijk);
      const int32_t type = type_of(code);
      const float dens = a.d.getValue(ijk);
      if (surface_kind(type) == SurfaceKind::Solid && dens >= 0.5f) {
        blocked = true;
        return false;
      }
      if (type == kCloud || (type == kWater && opt.water_medium)) tau += sigma_t[material_of(code)] * (dens * (t1 - t0));
      return true;
    });
    return tau;
  }
  opt.find_surface = true;
  const SurfaceCrossing hit = traverse(*m, m_lattice, m_has_surfaces, m_has_clouds, o, d, tmin, tmax, opt, !opt.water_medium,
                                       [&](float t0, float t1, float dens, int32_t material, int32_t) {
                                         tau += sigma_t[material] * (dens * (t1 - t0));
                                       });
  if (hit.hit()) blocked = true;
  return tau;
}

// --- point lookups for trackers ---------------------------------------------------------

struct RenderVolume::Reader::Impl {
  const RenderVolume::Impl& v;
  Vec3d origin;
  float inv_voxel;
  Vec3f hi;
  mutable DensityAcc d;
  mutable CodeAcc c;
};

RenderVolume::Reader::Reader(const RenderVolume& v)
    : m(std::make_unique<Impl>(Impl{*v.m, v.m_lattice.origin, float(1.0 / v.m_lattice.voxel), Vec3f(v.m_lattice.dims),
                                    v.m->density->getAccessor(), CodeAcc(*v.m->code, v.m->class_table.data())})) {}
RenderVolume::Reader::~Reader() = default;
RenderVolume::Reader::Reader(Reader&&) noexcept = default;

float RenderVolume::Reader::cloud(const Vec3f& p, Filter filter, int32_t& material) const {
  const Vec3n q(float(double(p.x) - m->origin.x) * m->inv_voxel, float(double(p.y) - m->origin.y) * m->inv_voxel,
                float(double(p.z) - m->origin.z) * m->inv_voxel);
  if (!(q[0] >= 0.0f && q[1] >= 0.0f && q[2] >= 0.0f && q[0] < m->hi.x && q[1] < m->hi.y && q[2] < m->hi.z)) return 0.0f;
  return m->v.cloud(m->d, m->c, q, filter, material);
}

// --- majorant grids -------------------------------------------------------------------------

Vec3i RenderVolume::majorant_dims(const Lattice& l, int cell_voxels, uint64_t max_cells, int& chosen) {
  int c = std::max(cell_voxels, 1);
  const auto dims = [&](int cv) { return Vec3i((l.dims.x + cv - 1) / cv, (l.dims.y + cv - 1) / cv, (l.dims.z + cv - 1) / cv); };
  while (uint64_t(dims(c).x) * uint64_t(dims(c).y) * uint64_t(dims(c).z) > std::max<uint64_t>(max_cells, 1)) c *= 2;
  chosen = c;
  return dims(c);
}

MajorantGrid RenderVolume::cloud_majorants(const float* sigma_max, size_t materials, Filter filter, int cell_voxels,
                                           uint64_t max_cells) const {
  MajorantGrid g;
  g.dims = majorant_dims(m_lattice, cell_voxels, max_cells, g.cell_voxels);
  g.origin = m_lattice.origin;
  g.cell = m_lattice.voxel * g.cell_voxels;
  g.inv_cell = float(1.0 / g.cell);
  g.sigma.assign(size_t(g.dims.x) * size_t(g.dims.y) * size_t(g.dims.z), 0.0f);
  if (!m_has_clouds) return g;
  auto dacc = m->density->getAccessor();
  const int C = g.cell_voxels, pad = filter == Filter::Trilinear ? 1 : 0;
  const auto cell_of = [&](int v, int n) { return std::clamp(v >= 0 ? v / C : -1, 0, n - 1); };
  for (auto it = m->grids->code->cbeginValueOn(); it; ++it) {
    const int32_t code = m->packed_of(*it);
    if (type_of(code) != kCloud) continue;
    const size_t mat = size_t(material_of(code));
    if (mat >= materials) continue;
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    // raise the cells a stretch of voxels [lo, hi] can reach (one voxel further for trilinear)
    const auto raise = [&](const nanovdb::Coord& lo, const nanovdb::Coord& hi, float density, int reach) {
      const float value = density * sigma_max[mat];
      if (!(value > 0.0f)) return;
      const int i0 = cell_of(lo[0] - reach, g.dims.x), i1 = cell_of(hi[0] + reach, g.dims.x);
      const int j0 = cell_of(lo[1] - reach, g.dims.y), j1 = cell_of(hi[1] + reach, g.dims.y);
      const int k0 = cell_of(lo[2] - reach, g.dims.z), k1 = cell_of(hi[2] + reach, g.dims.z);
      for (int k = k0; k <= k1; ++k)
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            float& s = g.sigma[g.index(i, j, k)];
            s = std::max(s, value);
          }
    };
    const nanovdb::Coord lo(bb.min().x(), bb.min().y(), bb.min().z()), hi(bb.max().x(), bb.max().y(), bb.max().z());
    if (bb.volume() == 1) {
      raise(lo, hi, dacc.getValue(lo), pad);
      continue;
    }
    // the (type, material) grid is pruned on its own: one of its tiles may cover density
    // leaves of varying values — take each leaf's maximum (NanoVDB's node statistics)
    for (int x = lo[0]; x <= hi[0]; x += 8)
      for (int y = lo[1]; y <= hi[1]; y += 8)
        for (int z = lo[2]; z <= hi[2]; z += 8) {
          const nanovdb::Coord c(x, y, z), e(std::min(x + 7, hi[0]), std::min(y + 7, hi[1]), std::min(z + 7, hi[2]));
          const auto* leaf = dacc.probeLeaf(c);
          if (!leaf) {
            raise(c, e, dacc.getValue(c), pad);
          } else {
            // cells are whole leaves: a leaf's maximum is its own cell's; trilinear lookups
            // reach one voxel into the next cell, which takes only the voxels on the faces
            raise(c, e, leaf->maximum(), 0);
            if (pad == 0) continue;
            for (uint32_t n = 0; n < 512; ++n) {
              const nanovdb::Coord v = leaf->offsetToGlobalCoord(n);
              const int fx = (v[0] & 7), fy = (v[1] & 7), fz = (v[2] & 7);
              if (fx != 0 && fx != 7 && fy != 0 && fy != 7 && fz != 0 && fz != 7) continue;
              if (leaf->isActive(n)) raise(v, v, leaf->getValue(n), pad);
            }
          }
        }
  }
  g.max_sigma = *std::max_element(g.sigma.begin(), g.sigma.end());
  return g;
}

// --- whole-volume queries -----------------------------------------------------------------

void RenderVolume::fill_dense(float* out) const {
  auto dacc = m->density->getAccessor();
  const Vec3i n = m_lattice.dims;
  for (auto it = m->grids->code->cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    bb.intersect(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n.x - 1, n.y - 1, n.z - 1)));
    if (bb.empty()) continue;
    for (int k = bb.min().z(); k <= bb.max().z(); ++k)
      for (int j = bb.min().y(); j <= bb.max().y(); ++j)
        for (int i = bb.min().x(); i <= bb.max().x(); ++i)
          out[(size_t(k) * size_t(n.y) + size_t(j)) * size_t(n.x) + size_t(i)] = dacc.getValue(nanovdb::Coord(i, j, k));
  }
}

model::VoxelSample RenderVolume::at(const Vec3d& p) const {
  const Vec3i c = m_lattice.index_of(p);
  auto a = m->accessors();
  const nanovdb::Coord ijk(c.x, c.y, c.z);
  if (!a.d.isActive(ijk)) return {};
  const int32_t code = a.c.getValue(ijk);
  return {a.d.getValue(ijk), type_of(code), material_of(code)};
}

void RenderVolume::for_each_medium_voxel(const std::function<void(const Vec3i&)>& fn) const {
  for (auto it = m->grids->code->cbeginValueOn(); it; ++it) {
    if (!is_medium(type_of(m->packed_of(*it)))) continue;
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    for (auto c = bb.begin(); c; ++c) fn({(*c).x(), (*c).y(), (*c).z()});
  }
}

}  // namespace wg::volume
