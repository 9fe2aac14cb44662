#include <worldgen/render/media.h>

#include <worldgen/render/phase.h>

namespace wg::render {

namespace {
float part_phase(float g, float cos_theta) {
  return g == MediumPoint::kRayleigh ? rayleigh_phase(cos_theta) : henyey_greenstein(cos_theta, g);
}
}  // namespace

Rgb MediumPoint::phase(float cos_theta) const {
  if (parts == 1) return Rgb(part_phase(g[0], cos_theta));
  Rgb sum{};
  for (int i = 0; i < parts; ++i) sum += part_s[i] * part_phase(g[i], cos_theta);
  return safe_div(sum, sigma_s);
}

float MediumPoint::pdf(float cos_theta) const {
  if (parts == 1) return part_phase(g[0], cos_theta);
  float sum = 0.0f, w = 0.0f;
  for (int i = 0; i < parts; ++i) {
    const float wi = average(part_s[i]);
    sum += wi * part_phase(g[i], cos_theta);
    w += wi;
  }
  return w > 0.0f ? sum / w : 0.0f;
}

Vec3f MediumPoint::sample(const Vec3f& d, float u0, float u1, float u2, float& pdf_out) const {
  // one part in proportion to its mean σ_s
  int pick = 0;
  if (parts > 1) {
    float w = 0.0f;
    for (int i = 0; i < parts; ++i) w += average(part_s[i]);
    float x = u0 * w;
    pick = parts - 1;
    for (int i = 0; i < parts; ++i) {
      const float wi = average(part_s[i]);
      if (x < wi) {
        pick = i;
        break;
      }
      x -= wi;
    }
  }
  Vec3f wi;
  if (g[pick] == kRayleigh) {
    const float c = sample_rayleigh_cos(u1), s = std::sqrt(std::max(0.0f, 1.0f - c * c)), phi = 2.0f * kPiF * u2;
    wi = normalize(Frame(d).to_world(Vec3f(s * std::cos(phi), s * std::sin(phi), c)));
  } else {
    float unused;
    wi = sample_henyey_greenstein(d, g[pick], u1, u2, unused);
  }
  pdf_out = pdf(dot(d, wi));
  return wi;
}

Media::Media(const RenderScene& scene, volume::Filter filter, MemoryBudget& budget, bool allow_dense) : m_scene(scene), m_filter(filter) {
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
  if (scene.atmosphere.enabled) m_chromatic = true;  // Rayleigh: σ ∝ λ⁻⁴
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
    // small single-material clouds: a dense copy of the density, if the budget allows
    Dense dense;
    const uint64_t bytes = v.lattice().voxel_count() * sizeof(float);
    constexpr uint64_t kDenseMax = uint64_t(64) << 20;
    if (allow_dense && v.only_cloud_material() >= 0 && bytes <= kDenseMax && (budget.limit() == 0 || budget.used() + bytes <= budget.limit())) {
      budget.charge(bytes, fmt::format("the dense density copy of volume \"{}\"", v.name()));
      dense.density.assign(v.lattice().voxel_count(), 0.0f);
      v.fill_dense(dense.density.data());
      dense.origin = v.lattice().origin;
      dense.inv_voxel = float(1.0 / v.lattice().voxel);
      dense.dims = v.lattice().dims;
      dense.material = v.only_cloud_material();
    }
    m_dense.push_back(std::move(dense));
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

float MediaTracker::dense_lookup(const Media::Dense& dn, const Vec3f& p, int32_t& material) const {
  const float qx = float(double(p.x) - dn.origin.x) * dn.inv_voxel, qy = float(double(p.y) - dn.origin.y) * dn.inv_voxel,
              qz = float(double(p.z) - dn.origin.z) * dn.inv_voxel;
  const Vec3i n = dn.dims;
  if (!(qx >= 0.0f && qy >= 0.0f && qz >= 0.0f && qx < float(n.x) && qy < float(n.y) && qz < float(n.z))) return 0.0f;
  material = dn.material;
  const auto at = [&](int i, int j, int k) { return dn.density[(size_t(k) * size_t(n.y) + size_t(j)) * size_t(n.x) + size_t(i)]; };
  if (m_media.filter() == volume::Filter::Nearest) return at(int(qx), int(qy), int(qz));
  // trilinear between voxel centres, indices clamped to the lattice
  const float x = qx - 0.5f, y = qy - 0.5f, z = qz - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const float u = x - fx, v = y - fy, w = z - fz;
  const int i0 = std::max(int(fx), 0), j0 = std::max(int(fy), 0), k0 = std::max(int(fz), 0);
  const int i1 = std::min(int(fx) + 1, n.x - 1), j1 = std::min(int(fy) + 1, n.y - 1), k1 = std::min(int(fz) + 1, n.z - 1);
  const float c00 = at(i0, j0, k0) * (1 - u) + at(i1, j0, k0) * u, c10 = at(i0, j1, k0) * (1 - u) + at(i1, j1, k0) * u;
  const float c01 = at(i0, j0, k1) * (1 - u) + at(i1, j0, k1) * u, c11 = at(i0, j1, k1) * (1 - u) + at(i1, j1, k1) * u;
  return (c00 * (1 - v) + c10 * v) * (1 - w) + (c01 * (1 - v) + c11 * v) * w;
}

MediumPoint MediaTracker::at(const Vec3f& p, int32_t water, bool with_air) const {
  MediumPoint mp;
  const auto add_part = [&](const Rgb& sa, const Rgb& ss, float g) {
    mp.sigma_a += sa;
    mp.sigma_s += ss;
    if (mp.parts < MediumPoint::kMaxParts) {
      mp.g[mp.parts] = g;
      mp.part_s[mp.parts] = ss;
      ++mp.parts;
    }
  };
  const auto add = [&](const MediumCoefficients& c, float dens) {
    mp.emission += c.emission * dens;
    add_part(c.sigma_a * dens, c.sigma_s * dens, c.g);
  };
  for (size_t i = 0; i < m_readers.size(); ++i) {
    int32_t material = -1;
    const Media::Dense& dn = m_media.dense(i);
    const float dens = dn.density.empty() ? m_readers[i].cloud(p, m_media.filter(), material) : dense_lookup(dn, p, material);
    if (dens > 0.0f && material >= 0) add(m_media.coefficients(material), dens);
  }
  if (water >= 0) add(m_media.coefficients(water), 1.0f);
  const Atmosphere& air = m_media.atmosphere();
  if (with_air && air.enabled && p.y < air.top && p.y > air.bottom) {
    const float rho_r = air.rayleigh_density(p.y), rho_m = air.mie_density(p.y);
    add_part({}, air.rayleigh * rho_r, MediumPoint::kRayleigh);
    add_part(Rgb((air.mie_extinction - air.mie_scattering) * rho_m), Rgb(air.mie_scattering * rho_m), air.mie_g);
  }
  return mp;
}

}  // namespace wg::render
