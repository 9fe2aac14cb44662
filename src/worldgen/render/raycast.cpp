// SPEC.md §6: the paper's hybrid ray tracer. Camera rays meet geometry (Embree) and volumes
// (NanoVDB HDDA); along the ray, media are integrated exactly per piecewise-constant piece,
//   I_v = Σ_pieces T(x, t0) · S · (1 − e^{−σ_t Δ}) / σ_t,   T ← T·e^{−σ_t Δ}   (per channel),
// with S the single-scattered light — toward every light (Henyey–Greenstein phase, cached
// transmittance toward the light) and from the sky (the phase-weighted quadrature of
// light_cache.h) — plus emission σ_a·L_e; at the first surface (a geometric object or an
// iso-surface inside a volume) I = I_v + τ·I_s with I_s the BSDF's direct light from every
// light and from the sky (cosine-weighted sky directions with shadow rays), and Whitted
// mirror and Fresnel-weighted dielectric rays up to max_depth (Mitsuba's counting); rays that
// escape see the sky.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <worldgen/core/error.h>
#include <worldgen/render/bsdf.h>
#include <worldgen/render/integrator.h>
#include <worldgen/render/atmosphere.h>
#include <worldgen/render/light_cache.h>
#include <worldgen/render/phase.h>

namespace wg::render {

namespace {

using Clock = std::chrono::steady_clock;
constexpr float kInf = 1e30f;
constexpr int kMaxRecursion = 64;  // max_depth = −1 still ends between two mirrors
constexpr float kOpaque = 1e-4f;
constexpr float kVolumeOffset = 0.05f;  // voxels off an iso-surface for rays leaving it

struct Tagged {
  volume::MediumSegment seg;
  uint32_t volume;
};

class RaycastIntegrator;

class RaycastWorker final : public Integrator::Worker {
 public:
  explicit RaycastWorker(const RaycastIntegrator& in);
  Rgb sample(const Ray& ray, Sampler& sampler) override { return trace(ray.o, ray.d, 1, 0.0f, false, sampler); }
  void add_stats(RenderStats& st) const override {
    st.camera_rays += m_camera;
    st.shadow_rays += m_shadow;
    st.secondary_rays += m_secondary;
    st.volume_seconds += m_volume_s;
    st.geometry_seconds += m_geometry_s;
  }

 private:
  bool allowed(int depth) const;
  Rgb trace(const Vec3f& o, const Vec3f& d, int depth, float tmin, bool inside_water, Sampler& sampler);
  Rgb source_at(size_t first, float a, float e, const Vec3f& x, const Vec3f& d, bool light, const Rgb& t_forward, Rgb& sigma_t,
                float& voxel);
  void integrate_media(uint32_t nvol, const Vec3f& o, const Vec3f& d, float tmin, float t_end, bool escapes, int depth, Rgb& L, Rgb& T);
  Rgb integrate_air(const Vec3f& o, const Vec3f& d, float tmin, float t_end, int depth, bool inside_water, Sampler& sampler, Rgb& T_air);
  Rgb volume_transmittance_at(float t) const;
  Rgb shade(const Vec3f& p, const Vec3f& n, const Vec3f& d, int32_t mi, int depth, float offset, bool water_surface, bool inside_water,
            Sampler& sampler);
  const Rgb* sky_weights(int32_t material, const Vec3f& d);
  Rgb sky_light(uint32_t volume, int32_t material, const Vec3f& d, const Vec3f& x);

  const RaycastIntegrator& m_in;
  std::vector<Tagged> m_segs;
  std::vector<volume::MediumSegment> m_local;
  std::vector<float> m_breaks;
  // the volumes' transmittance along the current ray after each march step, for the air
  std::vector<std::pair<float, Rgb>> m_profile;
  // the sky quadrature's weights for the current ray, per material (stamped by ray)
  std::vector<Rgb> m_weights;
  std::vector<uint64_t> m_weight_stamp;
  uint64_t m_ray_id = 0;
  // sky cells already weighed along the current ray (consecutive steps share cells)
  struct CellEntry {
    uint64_t ray = 0;
    uint32_t volume = 0;
    int32_t material = 0, slot = 0;
    Rgb value;
  };
  std::array<CellEntry, 256> m_cells{};
  uint64_t m_camera = 0, m_shadow = 0, m_secondary = 0;
  double m_volume_s = 0, m_geometry_s = 0;
};

class RaycastIntegrator final : public Integrator {
 public:
  RaycastIntegrator(const RenderScene& s, const RenderSettings& set, RenderStats& stats) : scene(s), settings(set) {
    for (const auto& m : s.materials) sigma_t.push_back(m.sigma_t());
    // one HG cap-integral table per material (tables are cheap; most scenes have few)
    std::vector<float> gs;
    for (const auto& m : s.materials) gs.push_back(m.g);
    const bool scatter = set.max_depth < 0 || set.max_depth >= 2;
    bool media = false;
    for (const auto& v : s.volumes) media = media || v->has_media();
    if (scatter && media) {
      MemoryBudget budget(set.memory_budget, set.memory_used, set.budget_label);
      const auto start = Clock::now();
      cache = std::make_unique<LightCache>(
          s, sigma_t, gs, LightCache::Options{.sun_cell = set.light_cache_cell, .sky_directions = set.sky_directions, .filter = set.filter},
          budget, stats, set.progress);
      stats.cache_seconds += std::chrono::duration<double>(Clock::now() - start).count();
      stats.memory_bytes = budget.used() - set.memory_used;
    }
    march = {.water_medium = true, .find_surface = true, .inside_water = false, .filter = set.filter};
  }
  std::unique_ptr<Worker> make_worker() const override { return std::make_unique<RaycastWorker>(*this); }

  const RenderScene& scene;
  const RenderSettings settings;  // a copy: the integrator outlives the settings it was made with (render sessions)
  std::vector<Vec3f> sigma_t;
  std::unique_ptr<LightCache> cache;
  volume::MarchOptions march;
};

RaycastWorker::RaycastWorker(const RaycastIntegrator& in) : m_in(in) {
  const size_t K = in.cache ? in.cache->quadrature().size() : 0;
  m_weights.resize(K * in.scene.materials.size());
  m_weight_stamp.assign(in.scene.materials.size(), 0);
}

bool RaycastWorker::allowed(int depth) const { return m_in.settings.max_depth < 0 || depth <= m_in.settings.max_depth; }

const Rgb* RaycastWorker::sky_weights(int32_t material, const Vec3f& d) {
  const size_t K = m_in.cache->quadrature().size();
  Rgb* w = m_weights.data() + size_t(material) * K;
  if (m_weight_stamp[size_t(material)] != m_ray_id) {
    m_in.cache->quadrature().weights(size_t(material), d, w);
    m_weight_stamp[size_t(material)] = m_ray_id;
  }
  return w;
}

Rgb RaycastWorker::sky_light(uint32_t volume, int32_t material, const Vec3f& d, const Vec3f& x) {
  LightCache::SkyCorners c;
  if (!m_in.cache->sky_corners(volume, x, c)) return {};
  const Rgb* w = nullptr;
  Rgb v[8];
  for (int a = 0; a < 8; ++a) {
    if (c.w[a] <= 0.0f) continue;
    const uint32_t h = (uint32_t(c.slot[a]) * 2654435761u ^ volume * 40503u ^ uint32_t(material) * 9973u) & 255u;
    CellEntry& e = m_cells[h];
    if (e.ray != m_ray_id || e.volume != volume || e.material != material || e.slot != c.slot[a]) {
      if (!w) w = sky_weights(material, d);
      e = {m_ray_id, volume, material, c.slot[a], m_in.cache->sky_cell(volume, c.slot[a], w)};
    }
    v[a] = e.value;
  }
  // the weighed cells are sums of transmittances: blended like them
  return blend_transmittance(v, c.w);
}

Rgb RaycastWorker::trace(const Vec3f& o, const Vec3f& d, int depth, float tmin, bool inside_water, Sampler& sampler) {
  if (!allowed(depth)) return {};
  const RenderScene& s = m_in.scene;
  if (depth == 1) ++m_camera;
  ++m_ray_id;
  // geometry first: it bounds the volume march
  auto t0 = Clock::now();
  const geometry::SurfaceHit gh = s.geometry ? s.geometry->intersect(o, d, tmin, kInf) : geometry::SurfaceHit{};
  auto t1 = Clock::now();
  m_geometry_s += std::chrono::duration<double>(t1 - t0).count();
  float t_end = gh.hit() ? gh.t : kInf;
  Vec3f normal = gh.normal;
  int32_t material = gh.material;
  float offset = 1e-4f * (1.0f + (gh.hit() ? gh.t : 0.0f));
  bool water_surface = false;

  // volumes: media segments and the nearest iso-surface
  m_segs.clear();
  uint32_t volumes_with_media = 0;
  volume::MarchOptions mo = m_in.march;
  mo.inside_water = inside_water;
  for (uint32_t vi = 0; vi < s.volumes.size(); ++vi) {
    const auto& v = *s.volumes[vi];
    m_local.clear();
    mo.find_surface = v.has_surfaces();
    const volume::SurfaceCrossing c = v.march(o, d, tmin, t_end, v.has_media() ? &m_local : nullptr, mo);
    if (c.hit() && c.t < t_end) {
      t_end = c.t;
      normal = c.normal;
      material = c.material;
      offset = kVolumeOffset * float(v.lattice().voxel);
      water_surface = c.type == int32_t(model::ElementType::Water);
    }
    if (!m_local.empty()) ++volumes_with_media;
    for (const auto& sgm : m_local) m_segs.push_back({sgm, vi});
  }
  m_volume_s += std::chrono::duration<double>(Clock::now() - t1).count();

  // media along [tmin, t_end]: the volumes', then the air's (lit through the volumes)
  Rgb L{}, T(1.0f);
  m_profile.clear();
  if (!m_segs.empty()) integrate_media(volumes_with_media, o, d, tmin, t_end, material < 0, depth, L, T);
  if (s.atmosphere.enabled && !inside_water) {
    Rgb T_air;
    L += integrate_air(o, d, tmin, t_end, depth, inside_water, sampler, T_air);
    T = T * T_air;
  }
  if (max_channel(T) <= kOpaque) return L;
  if (material < 0) return L + (s.sky.radiance(d) + s.sky.sun_disc(d)) * T;
  return L + shade(o + d * t_end, normal, d, material, depth, offset, water_surface, inside_water, sampler) * T;
}

// The source (in-scattered light toward every light and from the sky, plus emission) of the
// segments active over a piece, at point x; sigma_t gets their summed extinction.
// `t_forward` is the transmittance from x along d to the sky (0 where a surface ends the ray).
Rgb RaycastWorker::source_at(size_t first, float a, float e, const Vec3f& x, const Vec3f& d, bool light, const Rgb& t_forward,
                             Rgb& sigma_t, float& voxel) {
  const RenderScene& s = m_in.scene;
  sigma_t = {};
  voxel = kInf;
  Rgb src{};
  for (size_t k = first; k < m_segs.size() && m_segs[k].seg.t0 <= a; ++k) {
    const Tagged& tg = m_segs[k];
    if (tg.seg.t1 < e) continue;
    const Material& m = s.materials[size_t(tg.seg.material)];
    sigma_t += m.sigma_t() * tg.seg.density;
    voxel = std::min(voxel, float(s.volumes[tg.volume]->lattice().voxel));
    src += m.sigma_a * m.emission * tg.seg.density;
    if (!light || max_channel(m.sigma_s) <= 0.0f) continue;
    const Rgb ss = m.sigma_s * tg.seg.density;
    for (size_t li = 0; li < s.lights.size(); ++li) {
      Vec3f ldir;
      Rgb E;
      float dist;
      light_at(s.lights[li], x, ldir, E, dist);
      src += E * ss * m_in.cache->sun(tg.volume, li, x) * henyey_greenstein(dot(ldir, d), m.g);
    }
    if (m_in.cache->has_sky()) {
      const SkyQuadrature& q = m_in.cache->quadrature();
      src += ss * (sky_light(tg.volume, tg.seg.material, d, x) + s.sky.radiance(d) * t_forward * q.forward(size_t(tg.seg.material)));
    }
  }
  return src;
}

// ∫0^Δ S(t)·e^{−σ t} dt for a source known at both ends: exact when S varies exponentially
// (a homogeneous medium lit through more of itself), linear where an end is zero.
float piece_integral(float s0, float s1, float sigma, float dt) {
  if (s0 <= 0.0f && s1 <= 0.0f) return 0.0f;
  if (s0 > 0.0f && s1 > 0.0f) {
    const float k = sigma + std::log(s0 / s1) / dt;
    return std::fabs(k * dt) > 1e-5f ? s0 * (1.0f - std::exp(-k * dt)) / k : s0 * dt;
  }
  const float sd = sigma * dt;
  if (sd < 1e-4f) return 0.5f * (s0 + s1) * dt;
  const float E = std::exp(-sd), A = (1.0f - E) / sigma, B = (1.0f - E * (1.0f + sd)) / (sigma * sigma);
  return s0 * A + (s1 - s0) / dt * B;
}

// I_v over pieces where every overlapping volume's density is constant; pieces longer than
// a voxel (uniform tiles) are cut to voxels so the light's variation is followed.
void RaycastWorker::integrate_media(uint32_t nvol, const Vec3f& o, const Vec3f& d, float tmin, float t_end, bool escapes, int depth, Rgb& L,
                                    Rgb& T) {
  const Atmosphere& air = m_in.scene.atmosphere;
  const bool light = m_in.cache && allowed(depth + 1);  // single scattering is a path of 2
  if (nvol > 1) std::stable_sort(m_segs.begin(), m_segs.end(), [](const Tagged& a, const Tagged& b) { return a.seg.t0 < b.seg.t0; });
  m_breaks.clear();
  // the optical depth still ahead, for the forward sky term (a surface blocks what is behind)
  Rgb tau_ahead{};
  for (const auto& sg : m_segs) {
    if (sg.seg.t0 >= t_end) continue;
    m_breaks.push_back(sg.seg.t0);
    m_breaks.push_back(std::min(sg.seg.t1, t_end));
    tau_ahead += m_in.sigma_t[size_t(sg.seg.material)] * (sg.seg.density * (std::min(sg.seg.t1, t_end) - sg.seg.t0));
  }
  const auto forward = [&](const Rgb& tau) { return escapes ? exp(-max(tau, Rgb(0.0f))) : Rgb(0.0f); };
  std::sort(m_breaks.begin(), m_breaks.end());
  m_breaks.erase(std::unique(m_breaks.begin(), m_breaks.end()), m_breaks.end());
  size_t first = 0;  // segments before `first` end before the current piece
  for (size_t b = 0; b + 1 < m_breaks.size(); ++b) {
    const float a = m_breaks[b], e = m_breaks[b + 1];
    if (e <= a) continue;
    while (first < m_segs.size() && m_segs[first].seg.t1 <= a) ++first;
    Rgb sigma_t;
    float voxel;
    Rgb s0 = source_at(first, a, e, o + d * a, d, light, forward(tau_ahead), sigma_t, voxel);
    if (is_black(sigma_t) && is_black(s0)) continue;
    const int n = std::clamp(int(std::ceil((e - a) / voxel)), 1, 4096);
    const float dt = (e - a) / float(n);
    for (int i = 0; i < n; ++i) {
      Rgb st1;
      float v1;
      const Rgb ahead1 = tau_ahead - sigma_t * dt;
      const Rgb s1 = source_at(first, a, e, o + d * (a + dt * float(i + 1)), d, light, forward(ahead1), st1, v1);
      const float ta = a + dt * float(i);
      // the air in front dims what the volumes send (its own light is integrate_air's)
      const Rgb T_front = air.enabled ? air.transmittance(o, d, tmin, ta) : Rgb(1.0f);
      L += Rgb(piece_integral(s0.x, s1.x, sigma_t.x, dt), piece_integral(s0.y, s1.y, sigma_t.y, dt),
               piece_integral(s0.z, s1.z, sigma_t.z, dt)) * T * T_front;
      T = T * exp(-sigma_t * dt);
      if (air.enabled) m_profile.emplace_back(ta + dt, T);
      tau_ahead = ahead1;
      if (max_channel(T) <= kOpaque) {
        T = {};
        if (air.enabled) m_profile.emplace_back(ta + dt, T);
        return;
      }
      s0 = s1;
    }
  }
}

Rgb RaycastWorker::volume_transmittance_at(float t) const {
  // the profile holds T after each step, in order: the last step ending before t
  const auto it = std::upper_bound(m_profile.begin(), m_profile.end(), t, [](float x, const auto& e) { return x < e.first; });
  return it == m_profile.begin() ? Rgb(1.0f) : std::prev(it)->second;
}

// The air's single scattering along [tmin, t_end] (SPEC.md §6b), by stratified samples of
// distance (dense where little air lies in front): at each, the sun's light through everything toward it (terrain, volumes and the
// air itself: god rays under a broken deck) with Rayleigh's and Mie's phases, and the sky's
// mean radiance (isotropic, unshadowed); dimmed by the air and the volumes in front.
// `T_air` gets the air's transmittance over the whole piece.
Rgb RaycastWorker::integrate_air(const Vec3f& o, const Vec3f& d, float tmin, float t_end, int depth, bool inside_water,
                                 Sampler& sampler, Rgb& T_air) {
  const RenderScene& s = m_in.scene;
  const Atmosphere& air = s.atmosphere;
  float a = tmin, b = t_end;
  T_air = Rgb(1.0f);
  if (!air.clip(o.y, d.y, a, b)) return {};
  // a ray that never leaves the air: its end where the air has hidden everything (red, the
  // most transparent channel, past an optical depth of 9)
  if (b >= kInf) {
    float lo = 0.0f, hi = 1e3f;
    while (hi < 1e8f && air.optical_depth(o, d, a, a + hi).x < 9.0f) {
      lo = hi;
      hi *= 2.0f;
    }
    for (int k = 0; k < 20; ++k) {  // to within 1e-6 of the doubling's last step
      const float mid = 0.5f * (lo + hi);
      (air.optical_depth(o, d, a, a + mid).x < 9.0f ? lo : hi) = mid;
    }
    b = a + hi;
  }
  T_air = air.transmittance(o, d, a, b);
  if (!allowed(depth + 1)) return {};
  // samples: about one per 0.02 of green optical depth, 4 to 16, drawn in proportion to the
  // green channel's σ_t·T (stratified in 1 − T, the optical depth inverted by Newton steps),
  // so long rays put their samples where the air is still seen
  const double tau_total = air.optical_depth(o, d, a, b).y;
  if (!(tau_total > 1e-7)) return {};
  const int n = std::clamp(int(std::ceil(tau_total / 0.02)), 4, 16);
  const double span = -std::expm1(-tau_total);  // 1 − T over [a, b]
  volume::MarchOptions shadow = m_in.march;
  shadow.inside_water = inside_water;
  const Rgb sky_mean = s.sky.mean_radiance();  // the air's isotropic sky light
  Rgb L{};
  double lo = 0.0;  // the strata are in order: each inversion starts from the last
  for (int i = 0; i < n; ++i) {
    const double u = (double(i) + double(sampler.get1d())) / double(n);
    const double target = -std::log1p(-u * span);  // the optical depth to reach
    double s_lo = lo, s_hi = double(b - a), s_t = lo;
    for (int k = 0; k < 30; ++k) {
      const double f = double(air.optical_depth(o, d, a, a + float(s_t)).y) - target;
      if (std::fabs(f) < 1e-6 * target + 1e-9) break;
      (f < 0 ? s_lo : s_hi) = s_t;
      const double sig = double(air.sigma_t(o.y + d.y * (a + float(s_t))).y);
      double next = sig > 0.0 ? s_t - f / sig : 0.5 * (s_lo + s_hi);
      if (!(next > s_lo && next < s_hi)) next = 0.5 * (s_lo + s_hi);  // Newton left the bracket
      s_t = next;
    }
    lo = s_t;
    const float t = a + float(s_t);
    const Vec3f x = o + d * t;
    // 1 / (n · pdf), pdf = σ_g(t) e^{−τ_g(t)} / (1 − T)
    const double sig_g = double(air.sigma_t(x.y).y);
    if (!(sig_g > 0.0)) continue;
    const float dt = float(span / (double(n) * sig_g * std::exp(-target)));
    const float rho_r = air.rayleigh_density(x.y), rho_m = air.mie_density(x.y);
    const Rgb ray_s = air.rayleigh * rho_r, mie_s(air.mie_scattering * rho_m);
    Rgb src = (ray_s + mie_s) * sky_mean;
    for (const Light& l : s.lights) {
      Vec3f ldir;
      Rgb E;
      float dist;
      light_at(l, x, ldir, E, dist);
      const float c = dot(ldir, d);
      const Rgb f = ray_s * rayleigh_phase(c) + mie_s * henyey_greenstein(c, air.mie_g);
      ++m_shadow;
      src += f * E * transmittance(s, m_in.sigma_t, shadow, x, ldir, dist);
    }
    L += src * air.transmittance(o, d, a, t) * volume_transmittance_at(t) * dt;
  }
  return L;
}

Rgb RaycastWorker::shade(const Vec3f& p, const Vec3f& n, const Vec3f& d, int32_t mi, int depth, float offset, bool water_surface,
                         bool inside_water, Sampler& sampler) {
  const RenderScene& s = m_in.scene;
  const Material& m = s.materials[size_t(mi)];
  const Bsdf bsdf(m, n, -d);
  const Vec3f nf = bsdf.facing_normal();
  Rgb I{};
  volume::MarchOptions shadow = m_in.march;
  shadow.inside_water = inside_water;
  if (allowed(depth + 1) && bsdf.has_non_delta()) {
    const Vec3f po = p + nf * offset;
    for (const Light& l : s.lights) {
      Vec3f ldir;
      Rgb E;
      float dist;
      light_at(l, po, ldir, E, dist);
      const Rgb f = bsdf.eval(ldir);
      if (is_black(f)) continue;
      ++m_shadow;
      I += f * E * transmittance(s, m_in.sigma_t, shadow, po, ldir, dist);
    }
    // sky light: cosine-weighted directions, each with its shadow ray
    const int n_sky = m_in.settings.sky_samples;
    if (!s.sky.black() && n_sky > 0) {
      const Frame frame(nf);
      Rgb sum{};
      for (int i = 0; i < n_sky; ++i) {
        const float u1 = sampler.get1d(), u2 = sampler.get1d();
        const Vec3f local = sample_cosine_hemisphere(u1, u2);
        if (local.z <= 0.0f) continue;
        const Vec3f w = normalize(frame.to_world(local));
        const Rgb f = bsdf.eval(w);
        if (is_black(f)) continue;
        ++m_shadow;
        sum += f * s.sky.radiance(w) * transmittance(s, m_in.sigma_t, shadow, po, w, kInf) * (kPiF / local.z);
      }
      I += sum * (1.0f / float(n_sky));
    }
  }
  if (depth + 1 > kMaxRecursion || !allowed(depth + 1) || !bsdf.has_delta()) return I;
  // Whitted: mirror and Fresnel-weighted dielectric rays
  Vec3f rdir, tdir;
  Rgb rw, tw;
  bsdf.specular_lobes(rdir, rw, tdir, tw);
  if (max_channel(tw) > 0.0f) {
    ++m_secondary;
    const bool into_water = water_surface ? bsdf.entering() : inside_water;
    I += trace(p - nf * offset, tdir, depth + 1, 0.0f, into_water, sampler) * tw;
  }
  if (max_channel(rw) > 0.0f) {
    ++m_secondary;
    I += trace(p + nf * offset, rdir, depth + 1, 0.0f, inside_water, sampler) * rw;
  }
  return I;
}

}  // namespace

std::unique_ptr<Integrator> make_raycast(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats) {
  return std::make_unique<RaycastIntegrator>(scene, settings, stats);
}

}  // namespace wg::render
