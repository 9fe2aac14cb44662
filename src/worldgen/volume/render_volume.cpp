// SPEC.md §6: volumes while rendering — NanoVDB grids, hierarchical DDA over the sparse
// tree, piecewise-constant media segments, iso-surfaces of solid and water types.
#include <worldgen/volume/render_volume.h>

#include <algorithm>
#include <cmath>

#include <nanovdb/util/HDDA.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <nanovdb/util/Ray.h>

#include <worldgen/core/error.h>
#include <worldgen/volume/grids_impl.h>

namespace wg::volume {

namespace {
using RayT = nanovdb::Ray<float>;
using Vec3n = nanovdb::Vec3f;

// (type, material) packed in one int32 so a march needs one lookup for both
constexpr int32_t pack(int32_t type, int32_t material) { return (type << 16) | (material & 0xffff); }
constexpr int32_t type_of(int32_t code) { return code >> 16; }
constexpr int32_t material_of(int32_t code) { return code & 0xffff; }

// the two iso-surface fields: solids (every occupying type but water) and water
enum class SurfaceKind { None, Solid, Water };
constexpr SurfaceKind surface_kind(int32_t type) {
  if (type == int32_t(model::ElementType::Water)) return SurfaceKind::Water;
  return model::occupies(type) ? SurfaceKind::Solid : SurfaceKind::None;
}
}  // namespace

struct RenderVolume::Impl {
  nanovdb::GridHandle<nanovdb::HostBuffer> density_handle, code_handle;
  const nanovdb::NanoGrid<float>* density = nullptr;
  const nanovdb::NanoGrid<int32_t>* code = nullptr;
  openvdb::Int32Grid::Ptr code_grid;  // kept for for_each_medium_voxel

  struct Accessors {
    nanovdb::DefaultReadAccessor<float> d;
    nanovdb::DefaultReadAccessor<int32_t> c;
  };
  Accessors accessors() const { return {density->getAccessor(), code->getAccessor()}; }

  static float voxel(Accessors& a, SurfaceKind kind, const nanovdb::Coord& ijk) {
    if (!a.d.isActive(ijk) || surface_kind(type_of(a.c.getValue(ijk))) != kind) return 0.0f;
    return a.d.getValue(ijk);
  }

  static Vec3f gradient(Accessors& a, SurfaceKind kind, const Vec3n& q) {
    const float x = q[0] - 0.5f, y = q[1] - 0.5f, z = q[2] - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const int i = int(fx), j = int(fy), k = int(fz);
    const float u = x - fx, v = y - fy, w = z - fz;
    Vec3f g{};
    for (int c = 0; c < 8; ++c) {
      const nanovdb::Coord p(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
      const float wt = ((c & 1) ? u : 1 - u) * (((c >> 1) & 1) ? v : 1 - v) * (((c >> 2) & 1) ? w : 1 - w);
      const Vec3f gc(voxel(a, kind, p.offsetBy(1, 0, 0)) - voxel(a, kind, p.offsetBy(-1, 0, 0)),
                     voxel(a, kind, p.offsetBy(0, 1, 0)) - voxel(a, kind, p.offsetBy(0, -1, 0)),
                     voxel(a, kind, p.offsetBy(0, 0, 1)) - voxel(a, kind, p.offsetBy(0, 0, -1)));
      g += gc * (0.5f * wt);
    }
    return g;
  }

  // the field of one surface kind at cell-space point q (voxel i spans [i, i+1)), trilinear
  // between voxel centres; `material` gets the material of the surface voxel there: the
  // nearest partly covered voxel (density < 1), else the nearest one (full voxels deep in a
  // terrain hold its bedrock, not what its surface is dressed in)
  static float field(Accessors& a, SurfaceKind kind, const Vec3n& q, int32_t* material = nullptr) {
    const float x = q[0] - 0.5f, y = q[1] - 0.5f, z = q[2] - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const int i = int(fx), j = int(fy), k = int(fz);
    const float u = x - fx, v = y - fy, w = z - fz;
    float f = 0.0f, best = -1.0f;
    for (int c = 0; c < 8; ++c) {
      const nanovdb::Coord ijk(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
      if (!a.d.isActive(ijk)) continue;
      const int32_t code = a.c.getValue(ijk);
      if (surface_kind(type_of(code)) != kind) continue;
      const float dv = a.d.getValue(ijk);
      const float wt = ((c & 1) ? u : 1 - u) * (((c >> 1) & 1) ? v : 1 - v) * (((c >> 2) & 1) ? w : 1 - w);
      f += wt * dv;
      const float score = wt + (dv < 1.0f ? 2.0f : 0.0f);
      if (material && score > best) {
        best = score;
        *material = material_of(code);
      }
    }
    return f;
  }
};

RenderVolume::RenderVolume(const BakedVolume& v) : m(std::make_unique<Impl>()), m_name(v.name()), m_lattice(v.lattice()) {
  ensure_openvdb();
  const Grids& g = v.grids();
  // pack type and material into one grid with the same topology
  m->code_grid = g.type->deepCopy();
  auto macc = g.material->getConstAccessor();
  for (auto it = m->code_grid->beginValueOn(); it; ++it) {
    const int32_t type = *it;
    it.setValue(pack(type, macc.getValue(it.getCoord())));
    m_has_media = m_has_media || is_medium(type);
    m_has_surfaces = m_has_surfaces || is_surface(type);
  }
  m->density_handle = nanovdb::openToNanoVDB(*g.density);
  m->code_handle = nanovdb::openToNanoVDB(*m->code_grid);
  m->density = m->density_handle.grid<float>();
  m->code = m->code_handle.grid<int32_t>();
  WG_CHECK(m->density && m->code);
}

RenderVolume::~RenderVolume() = default;

namespace {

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
  const auto cell_at = [&](float t) {
    const Vec3n p = ray(t) + dir * (nudge / std::max({std::fabs(dir[0]), std::fabs(dir[1]), std::fabs(dir[2])}));
    return nanovdb::RoundDown<nanovdb::Coord>(p);
  };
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

}  // namespace

SurfaceCrossing RenderVolume::march(const Vec3f& o, const Vec3f& d, float tmin, float tmax, std::vector<MediumSegment>* segments,
                                    bool find_surface) const {
  SurfaceCrossing hit;
  Vec3n eye, dir;
  if (!to_cells(m_lattice, o, d, tmin, tmax, eye, dir)) return hit;
  auto a = m->accessors();
  find_surface = find_surface && m_has_surfaces;
  const auto cell_point = [&](float t) { return Vec3n(eye[0] + dir[0] * t, eye[1] + dir[1] * t, eye[2] + dir[2] * t); };
  // the first entering crossing: bisect [lo, hi] on the field that crossed, take the material
  // of its densest voxel there and the normal from the smooth gradient; media end there
  const auto finish = [&](SurfaceKind kind, float lo, float hi, int32_t type) {
    for (int it = 0; it < 12; ++it) {
      const float mid = 0.5f * (lo + hi);
      (Impl::field(a, kind, cell_point(mid)) >= 0.5f ? hi : lo) = mid;
    }
    hit.t = hi;
    hit.type = kind == SurfaceKind::Water ? int32_t(model::ElementType::Water) : type;
    Impl::field(a, kind, cell_point(hi), &hit.material);
    const Vec3f grad = Impl::gradient(a, kind, cell_point(hi));
    hit.normal = dot(grad, grad) > 0 ? normalize(-grad) : -d;
    if (segments) {
      while (!segments->empty() && segments->back().t0 >= hi) segments->pop_back();
      if (!segments->empty()) segments->back().t1 = std::min(segments->back().t1, hi);
    }
  };
  float prev_solid = 0.0f, prev_water = 0.0f, prev_t = tmin, last_t0 = tmin;
  bool primed = false;
  walk(a.d, eye, dir, tmin, tmax, [&](float t0, float t1, const nanovdb::Coord& ijk, int dim) {
    const float region_start = last_t0;
    last_t0 = t0;
    if (!a.d.isActive(ijk)) {
      primed = false;  // empty space: the fields are re-read where the next active voxel starts
      return true;
    }
    const int32_t code = a.c.getValue(ijk);
    const int32_t type = type_of(code);
    if (segments && is_medium(type)) {
      const float dens = a.d.getValue(ijk);
      if (!segments->empty() && segments->back().t1 == t0 && segments->back().density == dens &&
          segments->back().material == material_of(code) && segments->back().type == type)
        segments->back().t1 = t1;
      else
        segments->push_back({t0, t1, dens, material_of(code), type});
    }
    if (!find_surface || !is_surface(type)) return true;
    if (!primed) {
      prev_t = t0;
      prev_solid = Impl::field(a, SurfaceKind::Solid, cell_point(t0));
      prev_water = Impl::field(a, SurfaceKind::Water, cell_point(t0));
      primed = true;
      if ((prev_solid >= 0.5f || prev_water >= 0.5f) && t0 > tmin) {
        // the field rose past 0.5 in the empty voxel before (near an edge or corner)
        finish(prev_solid >= 0.5f ? SurfaceKind::Solid : SurfaceKind::Water, region_start, t0, type);
        return false;
      }
    }
    const int steps = dim > 1 ? 2 * dim : 1;  // tiles: sample along them too
    for (int s = 1; s <= steps; ++s) {
      const float t = t0 + (t1 - t0) * float(s) / float(steps);
      const float fs = Impl::field(a, SurfaceKind::Solid, cell_point(t));
      const float fw = Impl::field(a, SurfaceKind::Water, cell_point(t));
      const bool enter_solid = prev_solid < 0.5f && fs >= 0.5f, enter_water = prev_water < 0.5f && fw >= 0.5f;
      if (enter_solid || enter_water) {
        finish(enter_solid ? SurfaceKind::Solid : SurfaceKind::Water, prev_t, t, type);
        return false;
      }
      prev_solid = fs;
      prev_water = fw;
      prev_t = t;
    }
    return true;
  });
  return hit;
}

float RenderVolume::optical_depth(const Vec3f& o, const Vec3f& d, float tmin, float tmax, const float* sigma_t, bool& blocked) const {
  Vec3n eye, dir;
  if (!to_cells(m_lattice, o, d, tmin, tmax, eye, dir)) return 0.0f;
  auto a = m->accessors();
  float tau = 0.0f;
  walk(a.d, eye, dir, tmin, tmax, [&](float t0, float t1, const nanovdb::Coord& ijk, int) {
    if (!a.d.isActive(ijk)) return true;
    const int32_t code = a.c.getValue(ijk);
    const int32_t type = type_of(code);
    const float dens = a.d.getValue(ijk);
    // a solid blocks where its smooth field passes 0.5 (the surface camera rays see), so
    // a shadow ray leaving a surface point does not shadow itself on the voxel it starts in
    if (surface_kind(type) == SurfaceKind::Solid && dens >= 0.5f) {
      const float tm = 0.5f * (t0 + t1);
      if (Impl::field(a, SurfaceKind::Solid, Vec3n(eye[0] + dir[0] * tm, eye[1] + dir[1] * tm, eye[2] + dir[2] * tm)) >= 0.5f) {
        blocked = true;
        return false;
      }
    }
    if (is_medium(type)) tau += dens * sigma_t[material_of(code)] * (t1 - t0);
    return true;
  });
  return tau;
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
  for (auto it = m->code_grid->cbeginValueOn(); it; ++it) {
    if (!is_medium(type_of(*it))) continue;
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    for (auto c = bb.begin(); c; ++c) fn({(*c).x(), (*c).y(), (*c).z()});
  }
}

}  // namespace wg::volume
