#include <worldgen/render/light_cache.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include <worldgen/core/parallel.h>

namespace wg::render {

float transmittance(const RenderScene& scene, const std::vector<float>& sigma_t, const Vec3f& p, const Vec3f& dir, float tmax) {
  if (scene.geometry && scene.geometry->occluded(p, dir, 0.0f, tmax)) return 0.0f;
  float tau = 0.0f;
  for (const auto& v : scene.volumes) {
    bool blocked = false;
    tau += v->optical_depth(p, dir, 0.0f, tmax, sigma_t.data(), blocked);
    if (blocked) return 0.0f;
  }
  return std::exp(-tau);
}

LightCache::LightCache(const RenderScene& scene, const std::vector<float>& sigma_t, int cell, RenderStats& stats)
    : m_lights(scene.lights.size() + 1) {
  constexpr uint64_t kMaxCells = uint64_t(16) << 20;  // per volume
  constexpr uint64_t kTargetCells = 400000;
  std::atomic<uint64_t> rays{0};
  for (const auto& vol : scene.volumes) {
    Grid g;
    if (!vol->has_media()) {
      m_grids.push_back(g);
      continue;
    }
    const auto& l = vol->lattice();
    // cell edge in voxels: as asked, or about kTargetCells cells over the media (the
    // transmittance toward a light varies smoothly: a few voxels per cell follow it), and
    // never a grid above kMaxCells
    int r = std::max(cell, 1);
    if (cell <= 0) {
      uint64_t media = 0;
      vol->for_each_medium_voxel([&](const Vec3i&) { ++media; });
      r = std::max(1, int(std::lround(std::cbrt(double(media) / double(kTargetCells)))));
      while (uint64_t((l.dims.x + r - 1) / r + 1) * uint64_t((l.dims.y + r - 1) / r + 1) * uint64_t((l.dims.z + r - 1) / r + 1) > kMaxCells) ++r;
    }
    g.cell = float(l.voxel * r);
    g.inv_cell = 1.0f / g.cell;
    g.origin = Vec3f(l.origin) + Vec3f(0.5f * g.cell);
    g.dims = {(l.dims.x + r - 1) / r + 1, (l.dims.y + r - 1) / r + 1, (l.dims.z + r - 1) / r + 1};
    const size_t n = size_t(g.dims.x) * size_t(g.dims.y) * size_t(g.dims.z);
    // cells that trilinear lookups in media can touch: each medium voxel's cell and the next ones
    std::vector<uint8_t> need(n, 0);
    const auto index = [&](int i, int j, int k) { return (size_t(i) * size_t(g.dims.y) + size_t(j)) * size_t(g.dims.z) + size_t(k); };
    vol->for_each_medium_voxel([&](const Vec3i& c) {
      const Vec3f q = (Vec3f(l.center(c.x, c.y, c.z)) - g.origin) * g.inv_cell;
      const int i = std::clamp(int(std::floor(q.x)), 0, g.dims.x - 2), j = std::clamp(int(std::floor(q.y)), 0, g.dims.y - 2),
                k = std::clamp(int(std::floor(q.z)), 0, g.dims.z - 2);
      for (int a = 0; a < 8; ++a) need[index(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1))] = 1;
    });
    std::vector<size_t> todo;
    for (size_t c = 0; c < n; ++c)
      if (need[c]) todo.push_back(c);
    g.t.assign(n * m_lights, 1.0f);
    parallel_for(todo.size(), 64, [&](size_t b, size_t e) {
      for (size_t t = b; t < e; ++t) {
        const size_t c = todo[t];
        const int i = int(c / (size_t(g.dims.y) * size_t(g.dims.z))), j = int((c / size_t(g.dims.z)) % size_t(g.dims.y)),
                  k = int(c % size_t(g.dims.z));
        const Vec3f p = g.origin + Vec3f(float(i), float(j), float(k)) * g.cell;
        for (size_t li = 0; li < m_lights; ++li) {
          Vec3f dir, e_dummy;
          float dist = 1e30f;
          if (li < scene.lights.size()) light_at(scene.lights[li], p, dir, e_dummy, dist);
          else dir = {0.0f, 1.0f, 0.0f};  // the sky's ambient light comes from above
          g.t[li * n + c] = transmittance(scene, sigma_t, p, dir, dist);
        }
      }
      rays += (e - b) * m_lights;
    });
    m_grids.push_back(std::move(g));
  }
  stats.cache_rays += rays.load();
}

size_t LightCache::cells() const {
  size_t n = 0;
  for (const auto& g : m_grids) n += g.t.size();
  return n;
}

float LightCache::lookup(size_t volume, size_t light, const Vec3f& p) const {
  const Grid& g = m_grids[volume];
  if (g.t.empty()) return 1.0f;
  const Vec3f q = (p - g.origin) * g.inv_cell;
  const float x = std::clamp(q.x, 0.0f, float(g.dims.x - 1) - 1e-3f), y = std::clamp(q.y, 0.0f, float(g.dims.y - 1) - 1e-3f),
              z = std::clamp(q.z, 0.0f, float(g.dims.z - 1) - 1e-3f);
  const int i = int(x), j = int(y), k = int(z);
  const float u = x - float(i), v = y - float(j), w = z - float(k);
  const size_t n = size_t(g.dims.x) * size_t(g.dims.y) * size_t(g.dims.z);
  const float* t = g.t.data() + light * n;
  const auto at = [&](int a, int b, int c) { return t[(size_t(a) * size_t(g.dims.y) + size_t(b)) * size_t(g.dims.z) + size_t(c)]; };
  const float c00 = lerp(w, at(i, j, k), at(i, j, k + 1)), c01 = lerp(w, at(i, j + 1, k), at(i, j + 1, k + 1));
  const float c10 = lerp(w, at(i + 1, j, k), at(i + 1, j, k + 1)), c11 = lerp(w, at(i + 1, j + 1, k), at(i + 1, j + 1, k + 1));
  return lerp(u, lerp(v, c00, c01), lerp(v, c10, c11));
}

}  // namespace wg::render
