#include <worldgen/render/light_cache.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include <worldgen/core/parallel.h>
#include <worldgen/render/phase.h>

namespace wg::render {

Rgb transmittance(const RenderScene& scene, const std::vector<Vec3f>& sigma_t, const volume::MarchOptions& options, const Vec3f& p,
                  const Vec3f& dir, float tmax) {
  if (scene.geometry && scene.geometry->occluded(p, dir, 0.0f, tmax)) return {};
  Vec3f tau{};
  for (const auto& v : scene.volumes) {
    bool blocked = false;
    tau += v->optical_depth(p, dir, 0.0f, tmax, sigma_t.data(), options, blocked);
    if (blocked) return {};
  }
  tau += scene.atmosphere.optical_depth(p, dir, 0.0f, tmax);  // the air, in closed form
  return exp(-tau);
}

// --- the sky quadrature -------------------------------------------------------------------

namespace {
constexpr int kTable = 1024;  // entries over cos θ ∈ [−1, 1]

// fraction of the circle of directions at angle γ from d that lies in a cap of angular
// radius α whose centre is at angle θ from d
double circle_in_cap(double cos_g, double cos_t, double cos_a) {
  const double sin_g = std::sqrt(std::max(0.0, 1.0 - cos_g * cos_g)), sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
  const double den = sin_g * sin_t;
  const double num = cos_a - cos_g * cos_t;
  if (den < 1e-12) return cos_g * cos_t + den >= cos_a ? 1.0 : 0.0;
  const double x = num / den;
  if (x <= -1.0) return 1.0;
  if (x >= 1.0) return 0.0;
  return std::acos(x) / kPi;
}
}  // namespace

SkyQuadrature::SkyQuadrature(const Sky& sky, int directions, const std::vector<float>& g_values) {
  const int K = std::max(directions, 1);
  const double cos_a = 1.0 - 2.0 / K;  // a cap of solid angle 4π/K
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < K; ++k) {
    const double y = 1.0 - (2.0 * k + 1.0) / K, r = std::sqrt(std::max(0.0, 1.0 - y * y)), phi = golden * k;
    m_dirs.emplace_back(Vec3d(r * std::cos(phi), y, r * std::sin(phi)));
  }
  // the cap-mean radiance from 8 × 16 stratified directions in each cap
  for (const Vec3f& c : m_dirs) {
    const Frame f(c);
    Rgb sum{};
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 16; ++b) {
        const double cz = 1.0 - (1.0 - cos_a) * (a + 0.5) / 8.0, sz = std::sqrt(std::max(0.0, 1.0 - cz * cz)), ph = 2.0 * kPi * (b + 0.5) / 16.0;
        sum += sky.radiance(normalize(f.to_world(Vec3f(Vec3d(sz * std::cos(ph), sz * std::sin(ph), cz)))));
      }
    m_radiance.push_back(sum * (1.0f / 128.0f));
  }
  // the cap integral of HG at each cos θ: P(ω ∈ cap) for ω ~ HG around d, by inverting
  // the CDF at 4096 midpoints (its density never has to be resolved, whatever g)
  // (outside the forward cone)
  for (float g : g_values) {
    std::vector<float> tab(kTable + 1);
    constexpr int kU = 4096;
    std::vector<double> cos_g;
    int inside = 0;
    for (int i = 0; i < kU; ++i) {
      const double c = sample_henyey_greenstein_cos(g, float((i + 0.5) / kU));
      if (c >= cos_a) ++inside;  // the forward cone: as wide as a cap
      else cos_g.push_back(c);
    }
    for (int e = 0; e <= kTable; ++e) {
      const double cos_t = -1.0 + 2.0 * e / kTable;
      double sum = 0.0;
      for (double c : cos_g) sum += circle_in_cap(c, cos_t, cos_a);
      tab[size_t(e)] = float(sum / kU);
    }
    m_tables.push_back(std::move(tab));
    m_forward.push_back(float(inside) / float(kU));
  }
}

float SkyQuadrature::cap_integral(size_t gi, float cos_theta) const {
  const auto& tab = m_tables[gi];
  const float x = (std::clamp(cos_theta, -1.0f, 1.0f) + 1.0f) * 0.5f * float(kTable);
  const int i = std::min(int(x), kTable - 1);
  const float f = x - float(i);
  return tab[size_t(i)] * (1.0f - f) + tab[size_t(i) + 1] * f;
}

void SkyQuadrature::weights(size_t gi, const Vec3f& d, Rgb* c) const {
  float sum = 0.0f;
  for (size_t k = 0; k < m_dirs.size(); ++k) {
    const float w = cap_integral(gi, dot(m_dirs[k], d));
    c[k] = m_radiance[k] * w;
    sum += w;
  }
  const float inv = sum > 0.0f ? (1.0f - m_forward[gi]) / sum : 0.0f;
  for (size_t k = 0; k < m_dirs.size(); ++k) c[k] *= inv;
}

// --- the caches -----------------------------------------------------------------------------

namespace {
// the samples trilinear lookups anywhere inside a medium voxel can touch: samples sit on
// every r-th voxel corner, so a voxel lies in exactly one cell and needs its 8 corners
template <typename GridT>
std::vector<uint8_t> needed_samples_of(const volume::RenderVolume& vol, const GridT& g) {
  const int r = std::max(1, int(std::lround(g.cell / float(vol.lattice().voxel))));
  const Vec3i cells(g.dims.x - 1, g.dims.y - 1, g.dims.z - 1);
  std::vector<uint8_t> occupied(size_t(cells.x) * size_t(cells.y) * size_t(cells.z), 0);
  vol.for_each_medium_voxel([&](const Vec3i& c) {
    const int i = std::min(c.x / r, cells.x - 1), j = std::min(c.y / r, cells.y - 1), k = std::min(c.z / r, cells.z - 1);
    occupied[(size_t(i) * size_t(cells.y) + size_t(j)) * size_t(cells.z) + size_t(k)] = 1;
  });
  std::vector<uint8_t> need(size_t(g.dims.x) * size_t(g.dims.y) * size_t(g.dims.z), 0);
  for (int i = 0; i < cells.x; ++i)
    for (int j = 0; j < cells.y; ++j)
      for (int k = 0; k < cells.z; ++k)
        if (occupied[(size_t(i) * size_t(cells.y) + size_t(j)) * size_t(cells.z) + size_t(k)])
          for (int a = 0; a < 8; ++a) need[g.index(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1))] = 1;
  return need;
}
}  // namespace

std::vector<uint8_t> LightCache::needed_samples(const volume::RenderVolume& vol, const Grid& g) { return needed_samples_of(vol, g); }

// samples on voxel corners (every r-th): the faces of piecewise-constant media lie on them,
// so the blend between two samples never straddles a medium's edge inside a cell
LightCache::Grid LightCache::layout(const volume::RenderVolume& vol, int r) {
  Grid g;
  const auto& l = vol.lattice();
  g.cell = float(l.voxel * r);
  g.inv_cell = 1.0f / g.cell;
  g.origin = Vec3f(l.origin);
  g.dims = {(l.dims.x + r - 1) / r + 1, (l.dims.y + r - 1) / r + 1, (l.dims.z + r - 1) / r + 1};
  return g;
}

size_t LightCache::count_needed(const volume::RenderVolume& vol, int r) {
  const Grid g = layout(vol, r);
  const auto need = needed_samples_of(vol, g);
  size_t n = 0;
  for (uint8_t b : need) n += b;
  return n;
}

LightCache::Grid LightCache::build(const RenderScene& scene, const volume::RenderVolume& vol, const std::vector<Vec3f>& sigma_t, int r,
                                   const std::vector<Vec3f>& dirs, const std::vector<size_t>& lights, int channels,
                                   MemoryBudget& budget, RenderStats& stats, const volume::MarchOptions& mopt) {
  Grid g = layout(vol, r);
  g.layers = int(dirs.size() + lights.size());
  g.channels = channels;
  const size_t n = size_t(g.dims.x) * size_t(g.dims.y) * size_t(g.dims.z);
  budget.charge(n * (sizeof(int32_t) + 1), fmt::format("the light cache index of volume \"{}\"", vol.name()));
  const std::vector<uint8_t> need = needed_samples(vol, g);
  std::vector<size_t> todo;
  g.slot.assign(n, -1);
  for (size_t c = 0; c < n; ++c)
    if (need[c]) {
      g.slot[c] = int32_t(todo.size());
      todo.push_back(c);
    }
  const size_t per_cell = size_t(g.layers) * size_t(channels);
  budget.charge(todo.size() * per_cell * sizeof(float),
                fmt::format("the light cache of volume \"{}\" ({} cells × {} directions)", vol.name(), todo.size(), g.layers));
  g.t.assign(todo.size() * per_cell, 1.0f);
  std::atomic<uint64_t> rays{0};
  parallel_for(todo.size(), 64, [&](size_t b, size_t e) {
    for (size_t t = b; t < e; ++t) {
      const size_t c = todo[t];
      const int i = int(c / (size_t(g.dims.y) * size_t(g.dims.z))), j = int((c / size_t(g.dims.z)) % size_t(g.dims.y)),
                k = int(c % size_t(g.dims.z));
      const Vec3f p = g.origin + Vec3f(float(i), float(j), float(k)) * g.cell;
      float* out = g.t.data() + t * per_cell;
      for (int layer = 0; layer < g.layers; ++layer) {
        Vec3f dir;
        Rgb e_dummy;
        float dist = 1e30f;
        if (size_t(layer) < lights.size()) light_at(scene.lights[lights[size_t(layer)]], p, dir, e_dummy, dist);
        else dir = dirs[size_t(layer) - lights.size()];
        const Rgb T = transmittance(scene, sigma_t, mopt, p, dir, dist);
        if (channels == 1) out[layer] = T.x;
        else for (int ch = 0; ch < 3; ++ch) out[layer * 3 + ch] = T[ch];
      }
    }
    rays += (e - b) * (lights.size() + dirs.size());
  });
  stats.cache_rays += rays.load();
  return g;
}

LightCache::LightCache(const RenderScene& scene, const std::vector<Vec3f>& sigma_t, const std::vector<float>& g_values,
                       const Options& opt, MemoryBudget& budget, RenderStats& stats, const Progress& progress)
    : m_lights(scene.lights.size()) {
  constexpr uint64_t kSunTarget = 400000, kSkyTarget = 40000, kMaxCells = uint64_t(16) << 20;
  // the sky caches of all volumes share about 4 M rays; a volume gets up to kSkyTarget
  // samples, fewer in proportion to its media when the scene has several large ones
  constexpr double kSkyRays = 4.0e6;
  double all_media = 0.0;
  for (const auto& vol : scene.volumes) all_media += double(vol->medium_voxel_count());
  if (opt.sky_directions > 0 && !scene.sky.black()) m_quadrature = SkyQuadrature(scene.sky, opt.sky_directions, g_values);
  std::vector<Vec3f> sky_dirs;
  for (size_t k = 0; k < m_quadrature.size(); ++k) sky_dirs.push_back(m_quadrature.direction(k));
  std::vector<size_t> lights;
  for (size_t i = 0; i < scene.lights.size(); ++i) lights.push_back(i);
  // one channel unless some medium's extinction differs between channels
  int channels = 1;
  for (const auto& s : sigma_t)
    if (s.x != s.y || s.y != s.z) channels = 3;
  const volume::MarchOptions mopt{.water_medium = true, .find_surface = true, .inside_water = false, .filter = opt.filter, .coarse_blocking = true};
  size_t done = 0;
  for (const auto& vol : scene.volumes) {
    progress("light cache", double(done++) / double(scene.volumes.size()));
    if (!vol->has_media()) {
      m_sun.emplace_back();
      m_sky.emplace_back();
      continue;
    }
    const auto& l = vol->lattice();
    const double media = double(vol->medium_voxel_count());
    const auto fits = [&](int r) {
      return uint64_t((l.dims.x + r - 1) / r + 1) * uint64_t((l.dims.y + r - 1) / r + 1) * uint64_t((l.dims.z + r - 1) / r + 1) <= kMaxCells;
    };
    // sun: as asked, or about kSunTarget cells over the media (the transmittance toward a
    // light varies smoothly: a few voxels per cell follow it)
    int r = opt.sun_cell > 0 ? opt.sun_cell : std::max(1, int(std::lround(std::cbrt(media / double(kSunTarget)))));
    if (opt.sun_cell <= 0) {
      while (!fits(r)) ++r;
      while (!lights.empty() && double(count_needed(*vol, r)) > 1.25 * double(kSunTarget) && r < 64) ++r;
    }
    m_sun.push_back(lights.empty() ? Grid{} : build(scene, *vol, sigma_t, r, {}, lights, channels, budget, stats, mopt));
    // sky: coarser, since it is a weighted mean over directions
    const double share = sky_dirs.empty() ? 1.0 : kSkyRays / double(sky_dirs.size()) * media / std::max(all_media, 1.0);
    const double target = std::max(1000.0, std::min(double(kSkyTarget), share));
    int rs = std::max(r, int(std::ceil(std::cbrt(media / target))));
    while (!fits(rs)) ++rs;
    // the estimate counts media voxels; the samples around them are more where the media
    // are thin or broken: coarsen until the samples themselves fit the target
    if (!sky_dirs.empty())
      while (double(count_needed(*vol, rs)) > 1.25 * target && rs < 64) ++rs;
    m_sky.push_back(sky_dirs.empty() ? Grid{} : build(scene, *vol, sigma_t, rs, sky_dirs, {}, channels, budget, stats, mopt));
  }
  progress("light cache", 1.0);
}

size_t LightCache::cells() const {
  size_t n = 0;
  for (const auto& g : m_sun) n += g.t.size();
  for (const auto& g : m_sky) n += g.t.size();
  return n;
}

bool LightCache::corners(const Grid& g, const Vec3f& p, Corners& c) const {
  if (g.t.empty()) return false;
  const Vec3f q = (p - g.origin) * g.inv_cell;
  const float x = std::clamp(q.x, 0.0f, float(g.dims.x - 1) - 1e-3f), y = std::clamp(q.y, 0.0f, float(g.dims.y - 1) - 1e-3f),
              z = std::clamp(q.z, 0.0f, float(g.dims.z - 1) - 1e-3f);
  const int i = int(x), j = int(y), k = int(z);
  const float u = x - float(i), v = y - float(j), w = z - float(k);
  for (int a = 0; a < 8; ++a) {
    const int32_t s = g.slot[g.index(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1))];
    c.idx[a] = s < 0 ? size_t(-1) : size_t(s);
    c.w[a] = ((a & 1) ? u : 1 - u) * (((a >> 1) & 1) ? v : 1 - v) * (((a >> 2) & 1) ? w : 1 - w);
  }
  return true;
}

Rgb LightCache::sun(size_t volume, size_t light, const Vec3f& p) const {
  const Grid& g = m_sun[volume];
  Corners c;
  if (!corners(g, p, c)) return Rgb(1.0f);
  Rgb v[8];
  const size_t per = size_t(g.layers) * size_t(g.channels);
  for (int a = 0; a < 8; ++a) {
    if (c.idx[a] == size_t(-1)) {
      v[a] = Rgb(1.0f);
      continue;
    }
    const float* t = g.t.data() + c.idx[a] * per + light * size_t(g.channels);
    v[a] = g.channels == 1 ? Rgb(t[0]) : Rgb(t[0], t[1], t[2]);
  }
  return blend_transmittance(v, c.w);
}

bool LightCache::sky_corners(size_t volume, const Vec3f& p, SkyCorners& out) const {
  Corners c;
  if (!corners(m_sky[volume], p, c)) return false;
  for (int a = 0; a < 8; ++a) {
    out.slot[a] = c.idx[a] == size_t(-1) ? -1 : int32_t(c.idx[a]);
    out.w[a] = c.w[a];
  }
  return true;
}

Rgb LightCache::sky_cell(size_t volume, int32_t slot, const Rgb* cw) const {
  const Grid& g = m_sky[volume];
  const size_t K = size_t(g.layers);
  Rgb L{};
  if (slot < 0) {
    for (size_t k = 0; k < K; ++k) L += cw[k];
    return L;
  }
  const float* t = g.t.data() + size_t(slot) * K * size_t(g.channels);
  if (g.channels == 1)
    for (size_t k = 0; k < K; ++k) L += cw[k] * t[k];
  else
    for (size_t k = 0; k < K; ++k) L += cw[k] * Rgb(t[3 * k], t[3 * k + 1], t[3 * k + 2]);
  return L;
}


}  // namespace wg::render
