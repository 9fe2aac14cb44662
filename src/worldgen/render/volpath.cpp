// SPEC.md §6, §6a: unbiased volumetric path tracing (pbrt-v4's VolPathIntegrator, with
// Mitsuba 3's depth counting). Free flight by delta tracking against majorants kept apart
// from the densities; chromatic media by single-sample spectral MIS over a hero channel
// (rescaled path probabilities r_u, r_l); next-event estimation toward every delta light
// and the sky, the sky combined with phase/BSDF sampling by multiple importance; shadow
// rays by ratio tracking with Russian roulette; surfaces (geometry and iso-surfaces) as
// BSDFs, water as a dielectric around its homogeneous medium; Russian roulette on paths
// after `rr_depth` segments.
#include <algorithm>
#include <cmath>

#include <worldgen/core/error.h>
#include <worldgen/render/bsdf.h>
#include <worldgen/render/integrator.h>
#include <worldgen/render/media.h>
#include <worldgen/render/phase.h>
#include <worldgen/render/surfaces.h>

namespace wg::render {

namespace {

constexpr float kInf = 1e30f;

class VolpathIntegrator final : public Integrator {
 public:
  VolpathIntegrator(const RenderScene& s, const RenderSettings& set, MemoryBudget& budget)
      : scene(s), settings(set), media(s, set.filter, budget) {}
  std::unique_ptr<Worker> make_worker() const override;

  const RenderScene& scene;
  const RenderSettings settings;  // a copy: the integrator outlives the settings it was made with (render sessions)
  Media media;
};

// How the path got to its current vertex, for weighing emitters it hits.
struct PathState {
  Rgb beta{1.0f}, r_u{1.0f}, r_l{1.0f};
  int segments = 1;        ///< path length of the current ray (camera ray = 1), Mitsuba's counting
  bool specular = true;    ///< the last vertex was the camera or a delta lobe: no MIS at emitters
  int32_t water = -1;      ///< material of the water the ray is in, −1 in air
  int hero = 0;            ///< channel whose coefficients drive collision choices
  float sky_select = 1.0f; ///< probability that the last vertex's next-event estimation chose the sky
};

class VolpathWorker final : public Integrator::Worker {
 public:
  explicit VolpathWorker(const VolpathIntegrator& in)
      : m_in(in), m_s(in.scene), m_tracker(in.media), m_sky_luminance(luminance(in.scene.sky.mean_radiance())) {}

  Rgb sample(const Ray& ray, Sampler& sampler) override;
  void add_stats(RenderStats& st) const override {
    st.camera_rays += m_camera;
    st.shadow_rays += m_shadow;
    st.secondary_rays += m_secondary;
    st.scatter_events += m_scatters;
    st.surface_events += m_bounces;
    st.tracking_steps += m_tracker.counters.steps;
    st.null_collisions += m_nulls;
    st.tightness_sum += m_tightness;
    st.majorant_segments += m_tracker.counters.segments;
  }

 private:
  // Russian roulette past rr_depth segments: survive with probability min(1, max β/avg r_u)
  // (pbrt's rule: only paths whose weight has fallen are thinned, so surviving weights never
  // grow; Mitsuba's cap of 0.95 would let them grow 1.04× per bounce in an albedo-0.99 cloud)
  bool roulette(PathState& ps, Sampler& sampler) const {
    if (ps.segments <= m_in.settings.rr_depth) return true;
    const float q = max_channel(ps.beta / average(ps.r_u));
    if (q >= 1.0f) return true;
    if (sampler.get1d() >= q) return false;
    ps.beta = ps.beta / q;
    return true;
  }
  bool allowed(int segments) const { return m_in.settings.max_depth < 0 || segments <= m_in.settings.max_depth; }
  float hero_of(const Rgb& c, int h) const { return c[h]; }

  // ratio-tracking transmittance toward a light; updates r_l and r_u as pbrt's SampleLd
  Rgb transmittance(const Vec3f& p, const Vec3f& dir, float dist, int32_t water, int hero, Sampler& sampler, Rgb& r_l, Rgb& r_u,
                    bool surfaces = true);
  // the sun seen from under a flat water surface: the one refracted connection
  bool refracted_sun(const Light& l, int32_t water, Vec3f& w_inside, float& factor) const;
  Rgb transmittance_through_water(const Vec3f& p, const Vec3f& w_inside, const Vec3f& w_sun, int32_t water, int hero, Sampler& sampler,
                                  Rgb& r_l, Rgb& r_u);
  // next-event estimation from a medium point (phase) or a surface point (bsdf)
  // next-event estimation toward one emitter, chosen in proportion to its unoccluded
  // contribution (each delta light: its irradiance × the scattering toward it; the sky: its
  // mean radiance × the scattering's albedo); `f(w)` is the phase value or f·|cos|, `pdf(w)`
  // the density with which the vertex samples w (given f(w)). Returns the estimate; `sky_select` gets
  // the probability the sky had of being chosen (for MIS when a later ray escapes)
  template <typename Scatter, typename Pdf>
  Rgb direct(const Vec3f& p, Scatter&& f, Pdf&& pdf, float sky_albedo, const PathState& ps, Sampler& sampler, float& sky_select);

  const VolpathIntegrator& m_in;
  const RenderScene& m_s;
  MediaTracker m_tracker;
  float m_sky_luminance = 0.0f;  // the sky's mean luminance over the sphere, for choosing emitters
  uint64_t m_camera = 0, m_shadow = 0, m_secondary = 0, m_scatters = 0, m_bounces = 0, m_nulls = 0;
  double m_tightness = 0.0;  // Σ σ_t/σ̄ (hero channel) over every tentative collision
};

std::unique_ptr<Integrator::Worker> VolpathIntegrator::make_worker() const { return std::make_unique<VolpathWorker>(*this); }

bool VolpathWorker::refracted_sun(const Light& l, int32_t water, Vec3f& w_inside, float& factor) const {
  if (l.kind != Light::Kind::Sun || l.direction.y <= 0.0f) return false;
  const float n = m_s.materials[size_t(water)].ior, cos_s = l.direction.y;
  const float hx = l.direction.x / n, hz = l.direction.z / n, cos_w = std::sqrt(std::max(0.0f, 1.0f - hx * hx - hz * hz));
  w_inside = normalize(Vec3f(hx, cos_w, hz));
  // Fresnel transmission, and the beam's cross-section: its irradiance grows by cos θ_s / cos θ_w
  factor = (1.0f - fresnel_dielectric(cos_s, n)) * cos_s / cos_w;
  return true;
}

Rgb VolpathWorker::transmittance_through_water(const Vec3f& p, const Vec3f& w_inside, const Vec3f& w_sun, int32_t water, int hero,
                                               Sampler& sampler, Rgb& r_l, Rgb& r_u) {
  // up through the water to its surface, which must be the first thing met and flat there
  const SurfaceInteraction si = find_surface(m_s, p, w_inside, 0.0f, kInf, true, m_in.media.filter());
  if (!si.hit() || !si.water || std::fabs(si.n.y) < 0.99f) return {};
  const Rgb t1 = transmittance(p, w_inside, si.t, water, hero, sampler, r_l, r_u, false);
  if (is_black(t1)) return {};
  // and on to the sun in the open
  const Vec3f q = si.p + Vec3f(0.0f, si.offset, 0.0f);
  return t1 * transmittance(q, w_sun, kInf, -1, hero, sampler, r_l, r_u);
}

Rgb VolpathWorker::transmittance(const Vec3f& p, const Vec3f& dir, float dist, int32_t water, int hero, Sampler& sampler, Rgb& r_l,
                                 Rgb& r_u, bool surfaces) {
  ++m_shadow;
  if (surfaces && surface_between(m_s, p, dir, dist, water >= 0, m_in.media.filter())) return {};
  // the air's share in closed form (no sampling: the path pdfs r_u, r_l do not change); the
  // voxels' and water's by ratio tracking
  Rgb T = m_s.atmosphere.transmittance(p, dir, 0.0f, dist);
  m_tracker.track(p, dir, dist, water, sampler, [&](float, const Vec3f& x, float sigma_maj) {
    const MediumPoint mp = m_tracker.at(x, water, false);
    const Rgb sigma_n = max(Rgb(sigma_maj) - mp.sigma_t(), Rgb(0.0f));
    // ratio tracking with the majorant as the sampling density (pdf = T_maj·σ̄, T_maj cancels)
    T = T * sigma_n / sigma_maj;
    r_u = r_u * sigma_n / sigma_maj;
    m_tightness += double(mp.sigma_t()[hero] / sigma_maj);
    // Russian roulette once the estimate is small
    const Rgb Tr = T / average(r_l + r_u);
    if (max_channel(Tr) < 0.05f) {
      if (sampler.get1d() < 0.75f) T = {};
      else T = T / 0.25f;
    }
    return !is_black(T);
  }, false);
  return T;
}

template <typename Scatter, typename Pdf>
Rgb VolpathWorker::direct(const Vec3f& p, Scatter&& f, Pdf&& pdf, float sky_albedo, const PathState& ps, Sampler& sampler,
                          float& sky_select) {
  // the emitters' weights at p
  constexpr size_t kMaxLights = 16;
  const size_t nl = std::min(m_s.lights.size(), kMaxLights);
  float w[kMaxLights + 1];
  Vec3f dirs[kMaxLights];
  Rgb E[kMaxLights];
  float dist[kMaxLights];
  Rgb fl[kMaxLights];
  float total = 0.0f;
  bool refracted[kMaxLights] = {};
  for (size_t i = 0; i < nl; ++i) {
    light_at(m_s.lights[i], p, dirs[i], E[i], dist[i]);
    // under water the sun arrives along its refracted direction (a flat surface has one)
    float factor;
    Vec3f w_inside;
    if (ps.water >= 0 && refracted_sun(m_s.lights[i], ps.water, w_inside, factor)) {
      dirs[i] = w_inside;
      E[i] = E[i] * factor;
      refracted[i] = true;
    }
    fl[i] = f(dirs[i]);
    w[i] = luminance(E[i] * fl[i]);
    total += w[i];
  }
  w[nl] = m_s.sky.black() ? 0.0f : m_sky_luminance * sky_albedo;
  total += w[nl];
  sky_select = total > 0.0f ? w[nl] / total : 0.0f;
  if (!(total > 0.0f)) return {};
  // choose one
  float x = sampler.get1d() * total;
  size_t pick = nl;
  for (size_t i = 0; i <= nl; ++i) {
    if (x < w[i] || i == nl) {
      pick = i;
      break;
    }
    x -= w[i];
  }
  if (w[pick] <= 0.0f) return {};
  const float p_select = w[pick] / total;
  Rgb r_l(1.0f), r_u(1.0f);
  if (pick < nl) {
    // a delta light: no MIS
    const Rgb T = refracted[pick] ? transmittance_through_water(p, dirs[pick], m_s.lights[pick].direction, ps.water, ps.hero, sampler, r_l, r_u)
                                  : transmittance(p, dirs[pick], dist[pick], ps.water, ps.hero, sampler, r_l, r_u);
    if (is_black(T)) return {};
    return ps.beta * E[pick] * T * fl[pick] / (p_select * average(ps.r_u * r_l));
  }
  // the sky, with MIS against the vertex's own sampling
  Vec3f wi;
  float pdf_l;
  const float u1 = sampler.get1d(), u2 = sampler.get1d();
  const Rgb Le = m_s.sky.sample(u1, u2, wi, pdf_l);
  const Rgb fs = f(wi);
  if (!(pdf_l > 0.0f) || is_black(fs) || is_black(Le)) return {};
  const Rgb T = transmittance(p, wi, kInf, ps.water, ps.hero, sampler, r_l, r_u);
  if (is_black(T)) return {};
  r_l = r_l * ps.r_u * (p_select * pdf_l);
  r_u = r_u * ps.r_u * pdf(wi, fs);
  return ps.beta * Le * T * fs / average(r_l + r_u);
}

Rgb VolpathWorker::sample(const Ray& camera_ray, Sampler& sampler) {
  ++m_camera;
  const Media& media = m_in.media;
  PathState ps;
  if (media.chromatic()) ps.hero = int(std::min(sampler.get1d() * 3.0f, 2.0f));
  Rgb L{};
  Vec3f o = camera_ray.o, d = camera_ray.d;
  for (int guard = 0; guard < 1 << 20; ++guard) {
    const SurfaceInteraction si = find_surface(m_s, o, d, 0.0f, kInf, ps.water >= 0, media.filter());
    const float tmax = si.hit() ? si.t : kInf;

    // --- media along the segment: delta tracking ---
    {
      bool scattered = false, terminated = false;
      const int h = ps.hero;
      m_tracker.track(o, d, tmax, ps.water, sampler, [&](float, const Vec3f& p, float sigma_maj) {
        const MediumPoint mp = m_tracker.at(p, ps.water);
        m_tightness += double(mp.sigma_t()[h] / sigma_maj);
        // emission σ_a·L_e, estimated at every tentative collision
        if (allowed(ps.segments) && !is_black(mp.emission)) L += ps.beta * mp.emission / (sigma_maj * average(ps.r_u));
        const float p_absorb = hero_of(mp.sigma_a, h) / sigma_maj, p_scatter = hero_of(mp.sigma_s, h) / sigma_maj;
        const float u = sampler.get1d();
        if (u < p_absorb) {
          terminated = true;
          return false;
        }
        if (u < p_absorb + p_scatter) {
          // a real scattering event: next-event estimation, then a new direction
          ++m_scatters;
          if (!allowed(ps.segments + 1)) {
            terminated = true;
            return false;
          }
          const float pdf = hero_of(mp.sigma_s, h);
          ps.beta = ps.beta * mp.sigma_s / pdf;
          ps.r_u = ps.r_u * mp.sigma_s / pdf;
          if (is_black(ps.beta) || is_black(ps.r_u)) {
            terminated = true;
            return false;
          }
          L += direct(
              p, [&](const Vec3f& w) { return mp.phase(dot(d, w)); }, [&](const Vec3f& w, const Rgb&) { return mp.pdf(dot(d, w)); },
              1.0f, ps, sampler, ps.sky_select);
          float phase_pdf;
          const float u0 = sampler.get1d(), u1 = sampler.get1d(), u2 = sampler.get1d();
          const Vec3f wi = mp.sample(d, u0, u1, u2, phase_pdf);
          if (!(phase_pdf > 0.0f)) {
            terminated = true;
            return false;
          }
          // 1 for a grey mixture; per channel where the parts' shares differ (air)
          ps.beta = ps.beta * mp.phase(dot(d, wi)) / phase_pdf;
          ps.r_l = ps.r_u / phase_pdf;
          ps.specular = false;
          ps.segments += 1;
          o = p;
          d = wi;
          scattered = true;
          return false;
        }
        // a null collision
        ++m_nulls;
        const Rgb sigma_n = max(Rgb(sigma_maj) - mp.sigma_t(), Rgb(0.0f));
        const float pdf = sigma_n[h];
        if (pdf <= 0.0f) {
          terminated = true;
          return false;
        }
        ps.beta = ps.beta * sigma_n / pdf;
        ps.r_u = ps.r_u * sigma_n / pdf;
        ps.r_l = ps.r_l * sigma_maj / pdf;
        return !is_black(ps.beta) && !is_black(ps.r_u);
      });
      if (terminated || is_black(ps.beta) || is_black(ps.r_u)) return L;
      if (scattered) {
        if (!roulette(ps, sampler)) return L;
        continue;
      }
    }

    // --- the ray escaped: the sky ---
    if (!si.hit()) {
      if (allowed(ps.segments) && !m_s.sky.black()) {
        const Rgb Le = m_s.sky.radiance(d);
        if (ps.specular) {
          // the sun's disc too: after the camera or a delta lobe no estimator sampled the sun
          L += ps.beta * (Le + m_s.sky.sun_disc(d)) / average(ps.r_u);
        } else {
          const Rgb r_l = ps.r_l * (ps.sky_select * m_s.sky.pdf(d));
          L += ps.beta * Le / average(ps.r_u + r_l);
        }
      }
      return L;
    }

    // --- a surface: next-event estimation, then a BSDF sample ---
    if (!allowed(ps.segments + 1)) return L;
    ++m_bounces;
    const Material& m = m_s.materials[size_t(si.material)];
    const Bsdf bsdf(m, si.n, -d);
    const Vec3f nf = bsdf.facing_normal();
    if (bsdf.has_non_delta())
      L += direct(
          si.p + nf * si.offset, [&](const Vec3f& w) { return bsdf.eval(w); }, [&](const Vec3f& w, const Rgb&) { return bsdf.pdf(w); },
          m.kd * luminance(m.color) + m.ks, ps, sampler, ps.sky_select);
    BsdfSample bs;
    const float ul = sampler.get1d(), u1 = sampler.get1d(), u2 = sampler.get1d();
    if (!bsdf.sample(ul, u1, u2, bs)) return L;
    ps.beta = ps.beta * bs.weight;
    ps.r_l = ps.r_u / bs.pdf;
    ps.specular = bs.delta;
    if (bs.transmission && si.water) ps.water = bsdf.entering() ? si.material : -1;
    o = si.p + (bs.transmission ? -nf : nf) * si.offset;
    d = bs.wi;
    ps.segments += 1;
    ++m_secondary;
    if (!roulette(ps, sampler)) return L;
  }
  return L;
}

}  // namespace

std::unique_ptr<Integrator> make_volpath(const RenderScene& scene, const RenderSettings& settings, RenderStats& stats) {
  MemoryBudget budget(settings.memory_budget, settings.memory_used, settings.budget_label);
  auto in = std::make_unique<VolpathIntegrator>(scene, settings, budget);
  stats.memory_bytes += budget.used() - settings.memory_used;
  return in;
}

}  // namespace wg::render
