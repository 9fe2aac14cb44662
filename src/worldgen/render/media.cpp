#include <worldgen/render/media.h>

#include <worldgen/render/phase.h>

namespace wg::render {

float MediumPoint::phase(float cos_theta) const {
  if (parts == 1) return henyey_greenstein(cos_theta, g[0]);
  float sum = 0.0f, w = 0.0f;
  for (int i = 0; i < parts; ++i) {
    sum += weight[i] * henyey_greenstein(cos_theta, g[i]);
    w += weight[i];
  }
  return w > 0.0f ? sum / w : 0.0f;
}

float MediumPoint::pick_g(float u) const {
  if (parts <= 1) return g[0];
  float w = 0.0f;
  for (int i = 0; i < parts; ++i) w += weight[i];
  float x = u * w;
  for (int i = 0; i < parts; ++i) {
    if (x < weight[i]) return g[i];
    x -= weight[i];
  }
  return g[parts - 1];
}

Media::Media(const RenderScene& scene, volume::Filter filter, MemoryBudget& budget) : m_scene(scene), m_filter(filter) {
  std::vector<float> sigma_max;
  for (const auto& m : scene.materials) {
    MediumCoefficients c;
    c.sigma_a = m.sigma_a;
    c.sigma_s = m.sigma_s;
    c.emission = m.sigma_a * m.emission;
    c.g = m.g;
    c.sigma_max = max_channel(m.sigma_t());
    const Rgb st = m.sigma_t();
    if (st.x != st.y || st.y != st.z) m_chromatic = true;
    m_coeffs.push_back(c);
    sigma_max.push_back(c.sigma_max);
  }
  constexpr int kCellVoxels = 8;
  constexpr uint64_t kMaxCells = uint64_t(4) << 20;
  for (uint32_t i = 0; i < scene.volumes.size(); ++i) {
    const auto& v = *scene.volumes[i];
    if (!v.has_clouds()) continue;
    int cv = 0;
    const Vec3i dims = volume::RenderVolume::majorant_dims(v.lattice(), kCellVoxels, kMaxCells, cv);
    budget.charge(uint64_t(dims.x) * uint64_t(dims.y) * uint64_t(dims.z) * sizeof(float),
                  fmt::format("the majorant grid of volume \"{}\"", v.name()));
    volume::MajorantGrid g = v.cloud_majorants(sigma_max.data(), sigma_max.size(), filter, kCellVoxels, kMaxCells);
    if (g.empty()) continue;
    m_cloud_volumes.push_back(i);
    m_majorants.push_back(std::move(g));
  }
}

MediaTracker::MediaTracker(const Media& media) : m_media(media), m_sources(media.cloud_volumes().size()) {
  for (uint32_t v : media.cloud_volumes()) m_readers.emplace_back(*media.scene().volumes[v]);
}

bool MediaTracker::next_merged(float& t0, float& t1, float& sigma) {
  while (true) {
    bool any = false;
    float start = 3e38f;
    for (auto& s : m_sources) {
      while (s.live && (s.t1 <= m_t || s.sigma <= 0.0f)) s.advance();
      if (!s.live) continue;
      any = true;
      start = std::min(start, std::max(s.t0, m_t));
    }
    if (!any) return false;
    float end = 3e38f;
    sigma = 0.0f;
    for (const auto& s : m_sources) {
      if (!s.live) continue;
      if (s.t0 > start) {
        end = std::min(end, s.t0);
      } else {
        end = std::min(end, s.t1);
        sigma += s.sigma;
      }
    }
    t0 = start;
    t1 = end;
    m_t = end;
    ++counters.segments;
    if (sigma > 0.0f && t1 > t0) return true;
  }
}

MediumPoint MediaTracker::at(const Vec3f& p, int32_t water) const {
  MediumPoint mp;
  const auto add = [&](const MediumCoefficients& c, float dens) {
    mp.sigma_a += c.sigma_a * dens;
    mp.sigma_s += c.sigma_s * dens;
    mp.emission += c.emission * dens;
    if (mp.parts < MediumPoint::kMaxParts) {
      mp.g[mp.parts] = c.g;
      mp.weight[mp.parts] = average(c.sigma_s) * dens;
      ++mp.parts;
    }
  };
  for (size_t i = 0; i < m_readers.size(); ++i) {
    int32_t material = -1;
    const float dens = m_readers[i].cloud(p, m_media.filter(), material);
    if (dens > 0.0f && material >= 0) add(m_media.coefficients(material), dens);
  }
  if (water >= 0) add(m_media.coefficients(water), 1.0f);
  return mp;
}

bool MediaTracker::any(const Vec3f& o, const Vec3f& d, float tmax, int32_t water) const {
  if (water >= 0) return true;
  for (uint32_t v : m_media.cloud_volumes()) {
    const Box3d b = m_media.scene().volumes[v]->bounds();
    float t0 = 0.0f, t1 = tmax;
    bool hit = true;
    for (int a = 0; a < 3 && hit; ++a) {
      if (d[a] == 0.0f) {
        hit = o[a] >= float(b.lo[a]) && o[a] <= float(b.hi[a]);
        continue;
      }
      float ta = (float(b.lo[a]) - o[a]) / d[a], tb = (float(b.hi[a]) - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    if (hit) return true;
  }
  return false;
}

}  // namespace wg::render
