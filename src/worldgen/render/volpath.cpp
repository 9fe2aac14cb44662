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
  const RenderSettings& settings;
  Media media;
};

// How the path got to its current vertex, for weighing emitters it hits.
struct PathState {
  Rgb beta{1.0f}, r_u{1.0f}, r_l{1.0f};
  int segments = 1;        ///< path length of the current ray (camera ray = 1), Mitsuba's counting
  bool specular = true;    ///< the last vertex was the camera or a delta lobe: no MIS at emitters
  int32_t water = -1;      ///< material of the water the ray is in, −1 in air
  int hero = 0;            ///< channel whose coefficients drive collision choices
};

class VolpathWorker final : public Integrator::Worker {
 public:
  explicit VolpathWorker(const VolpathIntegrator& in) : m_in(in), m_s(in.scene), m_tracker(in.media) {}

  Rgb sample(const Ray& ray, Sampler& sampler) override;
  void add_stats(RenderStats& st) const override {
    st.camera_rays += m_camera;
    st.shadow_rays += m_shadow;
    st.secondary_rays += m_secondary;
    st.scatter_events += m_scatters;
    st.surface_events += m_bounces;
    st.tracking_steps += m_tracker.counters.steps;
    st.null_collisions += m_nulls;
    st.majorant_segments += m_tracker.counters.segments;
  }

 private:
  bool allowed(int segments) const { return m_in.settings.max_depth < 0 || segments <= m_in.settings.max_depth; }
  float hero_of(const Rgb& c, int h) const { return c[h]; }

  // ratio-tracking transmittance toward a light; updates r_l and r_u as pbrt's SampleLd
  Rgb transmittance(const Vec3f& p, const Vec3f& dir, float dist, int32_t water, int hero, Sampler& sampler, Rgb& r_l, Rgb& r_u);
  // next-event estimation from a medium point (phase) or a surface point (bsdf)
  Rgb direct_medium(const Vec3f& p, const Vec3f& d, const MediumPoint& mp, const PathState& ps, Sampler& sampler);
  Rgb direct_surface(const Vec3f& p, const Bsdf& bsdf, const PathState& ps, Sampler& sampler);

  const VolpathIntegrator& m_in;
  const RenderScene& m_s;
  MediaTracker m_tracker;
  uint64_t m_camera = 0, m_shadow = 0, m_secondary = 0, m_scatters = 0, m_bounces = 0, m_nulls = 0;
};

std::unique_ptr<Integrator::Worker> VolpathIntegrator::make_worker() const { return std::make_unique<VolpathWorker>(*this); }

Rgb VolpathWorker::transmittance(const Vec3f& p, const Vec3f& dir, float dist, int32_t water, int hero, Sampler& sampler, Rgb& r_l,
                                 Rgb& r_u) {
  ++m_shadow;
  if (surface_between(m_s, p, dir, dist, water >= 0, m_in.media.filter())) return {};
  Rgb T(1.0f);
  if (!m_tracker.any(p, dir, dist, water)) return T;
  m_tracker.track(p, dir, dist, water, sampler, [&](float, const Vec3f& x, float sigma_maj) {
    const MediumPoint mp = m_tracker.at(x, water);
    const Rgb sigma_n = max(Rgb(sigma_maj) - mp.sigma_t(), Rgb(0.0f));
    // ratio tracking with the majorant as the sampling density (pdf = T_maj·σ̄, T_maj cancels)
    T = T * sigma_n / sigma_maj;
    r_u = r_u * sigma_n / sigma_maj;
    if (sigma_n[hero] < sigma_maj) ++m_nulls;
    // Russian roulette once the estimate is small
    const Rgb Tr = T / average(r_l + r_u);
    if (max_channel(Tr) < 0.05f) {
      if (sampler.get1d() < 0.75f) T = {};
      else T = T / 0.25f;
    }
    return !is_black(T);
  });
  return T;
}

Rgb VolpathWorker::direct_medium(const Vec3f& p, const Vec3f& d, const MediumPoint& mp, const PathState& ps, Sampler& sampler) {
  Rgb L{};
  // delta lights
  for (const Light& l : m_s.lights) {
    Vec3f ldir;
    Rgb E;
    float dist;
    light_at(l, p, ldir, E, dist);
    const float f = mp.phase(dot(d, ldir));
    if (f <= 0.0f) continue;
    Rgb r_l(1.0f), r_u(1.0f);
    const Rgb T = transmittance(p, ldir, dist, ps.water, ps.hero, sampler, r_l, r_u);
    if (is_black(T)) continue;
    L += ps.beta * E * T * f / average(ps.r_u * r_l);
  }
  // the sky, with MIS against phase sampling
  if (!m_s.sky.black()) {
    Vec3f w;
    float pdf_l;
    const float u1 = sampler.get1d(), u2 = sampler.get1d();
    const Rgb Le = m_s.sky.sample(u1, u2, w, pdf_l);
    const float f = mp.phase(dot(d, w));
    if (pdf_l > 0.0f && f > 0.0f && !is_black(Le)) {
      Rgb r_l(1.0f), r_u(1.0f);
      const Rgb T = transmittance(p, w, kInf, ps.water, ps.hero, sampler, r_l, r_u);
      if (!is_black(T)) {
        r_l = r_l * ps.r_u * pdf_l;
        r_u = r_u * ps.r_u * f;  // the phase function is its own sampling pdf
        L += ps.beta * Le * T * f / average(r_l + r_u);
      }
    }
  }
  return L;
}

Rgb VolpathWorker::direct_surface(const Vec3f& p, const Bsdf& bsdf, const PathState& ps, Sampler& sampler) {
  Rgb L{};
  for (const Light& l : m_s.lights) {
    Vec3f ldir;
    Rgb E;
    float dist;
    light_at(l, p, ldir, E, dist);
    const Rgb f = bsdf.eval(ldir);
    if (is_black(f)) continue;
    Rgb r_l(1.0f), r_u(1.0f);
    const Rgb T = transmittance(p, ldir, dist, ps.water, ps.hero, sampler, r_l, r_u);
    if (is_black(T)) continue;
    L += ps.beta * E * T * f / average(ps.r_u * r_l);
  }
  if (!m_s.sky.black()) {
    Vec3f w;
    float pdf_l;
    const float u1 = sampler.get1d(), u2 = sampler.get1d();
    const Rgb Le = m_s.sky.sample(u1, u2, w, pdf_l);
    const Rgb f = bsdf.eval(w);
    if (pdf_l > 0.0f && !is_black(f) && !is_black(Le)) {
      Rgb r_l(1.0f), r_u(1.0f);
      const Rgb T = transmittance(p, w, kInf, ps.water, ps.hero, sampler, r_l, r_u);
      if (!is_black(T)) {
        r_l = r_l * ps.r_u * pdf_l;
        r_u = r_u * ps.r_u * bsdf.pdf(w);
        L += ps.beta * Le * T * f / average(r_l + r_u);
      }
    }
  }
  return L;
}

Rgb VolpathWorker::sample(const Ray& camera_ray, Sampler& sampler) {
  ++m_camera;
  const auto& set = m_in.settings;
  const Media& media = m_in.media;
  PathState ps;
  if (media.chromatic()) ps.hero = int(std::min(sampler.get1d() * 3.0f, 2.0f));
  Rgb L{};
  Vec3f o = camera_ray.o, d = camera_ray.d;
  for (int guard = 0; guard < 1 << 20; ++guard) {
    const SurfaceInteraction si = find_surface(m_s, o, d, 0.0f, kInf, ps.water >= 0, media.filter());
    const float tmax = si.hit() ? si.t : kInf;

    // --- media along the segment: delta tracking ---
    if (m_tracker.any(o, d, tmax, ps.water)) {
      bool scattered = false, terminated = false;
      const int h = ps.hero;
      m_tracker.track(o, d, tmax, ps.water, sampler, [&](float, const Vec3f& p, float sigma_maj) {
        const MediumPoint mp = m_tracker.at(p, ps.water);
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
          L += direct_medium(p, d, mp, ps, sampler);
          const float g = mp.pick_g(sampler.get1d());
          float phase_pdf;
          const float u1 = sampler.get1d(), u2 = sampler.get1d();
          Vec3f wi = sample_henyey_greenstein(d, g, u1, u2, phase_pdf);
          // the mixture's pdf and value coincide: the weight stays 1
          phase_pdf = mp.phase(dot(d, wi));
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
        // Russian roulette (Mitsuba's rule: survive with min(max β, 0.95) past rr_depth)
        if (ps.segments > set.rr_depth) {
          const float q = std::min(max_channel(ps.beta / average(ps.r_u)), 0.95f);
          if (sampler.get1d() >= q) return L;
          ps.beta = ps.beta / q;
        }
        continue;
      }
    }

    // --- the ray escaped: the sky ---
    if (!si.hit()) {
      if (allowed(ps.segments) && !m_s.sky.black()) {
        const Rgb Le = m_s.sky.radiance(d);
        if (ps.specular) {
          L += ps.beta * Le / average(ps.r_u);
        } else {
          const Rgb r_l = ps.r_l * m_s.sky.pdf(d);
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
    if (bsdf.has_non_delta()) L += direct_surface(si.p + nf * si.offset, bsdf, ps, sampler);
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
    if (ps.segments > set.rr_depth) {
      const float q = std::min(max_channel(ps.beta / average(ps.r_u)), 0.95f);
      if (sampler.get1d() >= q) return L;
      ps.beta = ps.beta / q;
    }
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
