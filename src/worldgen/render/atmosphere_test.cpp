// The air medium (SPEC.md §6b) against closed forms and published values, never against
// atmosphere.h itself: the SPEC's check values (Rayleigh only, 10 km at sea level:
// T = 0.944 / 0.873 / 0.718), vertical optical depth β·H and β·H / cos θ on slant paths from
// the published coefficients, any segment against a midpoint quadrature of e^{−h/H};
// delta and ratio tracking through the air equal exp(−τ) within three standard errors;
// Rayleigh phase sampling by chi-square against its closed-form CDF; and both integrators'
// camera-ray transmittance (max_depth 1, a uniform sky of 1) and the transmittance AOV equal
// the closed form within 0.5 %.
#include <worldgen/render/atmosphere.h>

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <worldgen/core/rng.h>
#include <worldgen/render/integrator.h>
#include <worldgen/render/media.h>
#include <worldgen/render/test_chi_square.h>
#include <worldgen/render/test_scenes.h>

namespace wg::render {
namespace {

// the published coefficients (SPEC §6b, Bruneton 2017), written out here
constexpr double kRayleigh[3] = {5.802e-6, 13.558e-6, 33.1e-6};
constexpr double kMieScattering = 3.996e-6, kMieExtinction = 4.44e-6;
constexpr double kHr = 8000.0, kHm = 1200.0;

Atmosphere air(bool rayleigh = true, bool mie = true) {
  Atmosphere a;
  a.enabled = true;
  if (!rayleigh) a.rayleigh = {};
  if (!mie) a.mie_scattering = a.mie_extinction = 0.0f;
  return a;
}

// τ per channel by midpoint quadrature of the published densities along o + t·d, y < top
std::array<double, 3> quadrature(const Vec3d& o, const Vec3d& d, double t0, double t1, double top, bool rayleigh, bool mie) {
  std::array<double, 3> tau{};
  const int n = 400000;
  const double dt = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) {
    const double y = o.y + d.y * (t0 + (i + 0.5) * dt);
    if (y >= top) continue;
    for (int c = 0; c < 3; ++c)
      tau[size_t(c)] += dt * ((rayleigh ? kRayleigh[c] * std::exp(-y / kHr) : 0.0) + (mie ? kMieExtinction * std::exp(-y / kHm) : 0.0));
  }
  return tau;
}

TEST(Atmosphere, TenKilometresAtSeaLevelGiveThePublishedTransmittance) {
  const Atmosphere a = air(true, false);
  const Rgb T = a.transmittance({0, 0, 0}, {1, 0, 0}, 0.0f, 10000.0f);
  EXPECT_NEAR(T.x, 0.944, 5e-4);
  EXPECT_NEAR(T.y, 0.873, 5e-4);
  EXPECT_NEAR(T.z, 0.718, 5e-4);
}

TEST(Atmosphere, VerticalOpticalDepthIsBetaTimesScaleHeight) {
  const Atmosphere a = air();
  for (const double el : {90.0, 60.0, 30.0, 10.0}) {
    const double r = el * M_PI / 180.0;
    const Vec3f d(float(std::cos(r)), float(std::sin(r)), 0.0f);
    const Rgb tau = a.optical_depth({0, 0, 0}, d, 0.0f, 1e30f);
    for (int c = 0; c < 3; ++c) {
      const double expected = (kRayleigh[c] * kHr + kMieExtinction * kHm) / std::sin(r);
      EXPECT_NEAR(tau[c], expected, 2e-6 * expected + 1e-9) << "elevation " << el << " channel " << c;
    }
  }
  // from altitude h: β·H·e^{−h/H}
  const Rgb tau = a.optical_depth({0, 1500, 0}, {0, 1, 0}, 0.0f, 1e30f);
  EXPECT_NEAR(tau.y, kRayleigh[1] * kHr * std::exp(-1500 / kHr) + kMieExtinction * kHm * std::exp(-1500 / kHm), 1e-7);
}

TEST(Atmosphere, AnySegmentMatchesQuadrature) {
  Atmosphere a = air();
  a.top = 3000.0f;
  struct Case {
    Vec3d o, d;
    double t0, t1;
  } cases[] = {
      {{0, 200, 0}, {1, 0, 0}, 0, 30000},                  // horizontal
      {{0, 200, 0}, {1, 1e-7, 0}, 0, 30000},               // nearly horizontal: the stable branch
      {{0, 2500, 0}, {0.8, -0.6, 0}, 100, 4000},           // downward
      {{0, -300, 0}, {0.6, 0.8, 0}, 0, 20000},             // from below sea level through the ceiling
      {{5, 3500, 2}, {0.2, -0.9797959, 0}, 0, 4000},       // from above the ceiling, down into the air
      {{0, 100, 0}, {0.99, 0.141067, 0}, 0, 50000},        // slanted, clipped at the ceiling
  };
  for (const auto& k : cases) {
    const Vec3d d = normalize(k.d);
    const Rgb tau = a.optical_depth(Vec3f(k.o), Vec3f(d), float(k.t0), float(k.t1));
    const auto ref = quadrature(k.o, d, k.t0, k.t1, 3000.0, true, true);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(tau[c], ref[size_t(c)], 1e-4 * ref[size_t(c)] + 1e-9) << "origin y " << k.o.y << " channel " << c;
  }
}

TEST(Atmosphere, DeltaAndRatioTrackingMatchExpMinusTau) {
  RenderScene s = testing::empty_scene(4, 4, {0, 0, -10}, {0, 0, 0}, 30, {0, 0, 0});
  s.atmosphere = air();
  s.atmosphere.rayleigh = s.atmosphere.rayleigh * 20.0f;  // a thick day: τ of order 1 over the rays
  s.atmosphere.mie_scattering *= 20.0f;
  s.atmosphere.mie_extinction *= 20.0f;
  s.atmosphere.top = 4000.0f;
  s.geometry->commit();
  MemoryBudget budget(0, 0, "");
  const Media media(s, volume::Filter::Nearest, budget);
  MediaTracker tr(media);
  struct Ray {
    Vec3f o, d;
    float L;
  } rays[] = {{{0, 100, 0}, {1, 0, 0}, 4000}, {{0, 0, 0}, normalize(Vec3f(1, 0.3f, 0)), 1e30f}, {{0, 3000, 0}, normalize(Vec3f(1, -0.2f, 0.1f)), 14000}};
  for (const auto& r : rays) {
    const double L = std::min(double(r.L), 30000.0);  // past the ceiling nothing counts
    const auto ref = quadrature(Vec3d(r.o), Vec3d(r.d), 0.0, L, 4000.0, true, true);
    for (int c = 0; c < 3; ++c) {
      const double tau = ref[size_t(c)] * 20.0, T = std::exp(-tau);
      const int n = 20000;
      int escaped = 0;
      double sum = 0, sum2 = 0;
      for (int i = 0; i < n; ++i) {
        Sampler sa(3, uint64_t(i), uint32_t(c));
        bool hit = false;
        tr.track(r.o, r.d, r.L, -1, sa, [&](float, const Vec3f& p, float maj) {
          const float st = tr.at(p, -1).sigma_t()[c];
          EXPECT_LE(st, maj * (1 + 1e-5f));
          if (sa.get1d() < st / maj) {
            hit = true;
            return false;
          }
          return true;
        });
        escaped += hit ? 0 : 1;
        Sampler sb(5, uint64_t(i), uint32_t(c));
        double Tr = 1.0;
        tr.track(r.o, r.d, r.L, -1, sb, [&](float, const Vec3f& p, float maj) {
          Tr *= 1.0 - double(tr.at(p, -1).sigma_t()[c]) / double(maj);
          return true;
        });
        sum += Tr;
        sum2 += Tr * Tr;
      }
      const double pe = double(escaped) / n, se_e = std::sqrt(std::max(pe * (1 - pe), 1e-12) / n);
      const double mr = sum / n, se_r = std::sqrt(std::max(sum2 / n - mr * mr, 0.0) / n);
      EXPECT_NEAR(pe, T, 3 * se_e + 1e-4) << "delta tracking, channel " << c << " τ " << tau;
      EXPECT_NEAR(mr, T, 3 * se_r + 1e-4) << "ratio tracking, channel " << c << " τ " << tau;
    }
  }
}

TEST(Atmosphere, RayleighSamplingFitsItsPhaseFunction) {
  // p(μ) = (3/8)(1 + μ²) over μ = cos θ: CDF (3μ + μ³ + 4) / 8; bins of μ
  constexpr int kBins = 40;
  constexpr size_t kN = 400000;
  std::vector<double> obs(kBins, 0.0), exp_(kBins, 0.0);
  Pcg32 rng(17);
  double m2 = 0;
  for (size_t i = 0; i < kN; ++i) {
    const double mu = sample_rayleigh_cos(rng.next_float());
    m2 += mu * mu;
    obs[size_t(std::min(int((mu + 1.0) * 0.5 * kBins), kBins - 1))] += 1.0;
  }
  const auto cdf = [](double x) { return (3.0 * x + x * x * x + 4.0) / 8.0; };
  for (int b = 0; b < kBins; ++b) exp_[size_t(b)] = double(kN) * (cdf(-1.0 + 2.0 * (b + 1) / kBins) - cdf(-1.0 + 2.0 * b / kBins));
  const auto chi = testing::chi_square(obs, exp_);
  EXPECT_LT(chi.stat, testing::chi_square_threshold(chi.dof));
  // E[μ²] = ∫ μ² (3/8)(1 + μ²) dμ = 2/5
  EXPECT_NEAR(m2 / double(kN), 0.4, 4 * std::sqrt(0.2 / double(kN)));
  // the density integrates to 1 over the sphere and equals (3/16π)(1 + μ²)
  double integral = 0;
  for (int i = 0; i < 2000; ++i) {
    const double mu = -1.0 + (i + 0.5) / 1000.0;
    integral += 2.0 * M_PI * double(rayleigh_phase(float(mu))) / 1000.0;
  }
  EXPECT_NEAR(integral, 1.0, 1e-5);
  EXPECT_NEAR(rayleigh_phase(0.5f), 3.0 / (16.0 * M_PI) * 1.25, 1e-7);
}

TEST(Atmosphere, MixturePhaseIsPerChannel) {
  // at sea level red scatters by Rayleigh and Mie almost equally, blue mostly by Rayleigh
  RenderScene s = testing::empty_scene(4, 4, {0, 0, -10}, {0, 0, 0}, 30, {0, 0, 0});
  s.atmosphere = air();
  s.geometry->commit();
  MemoryBudget budget(0, 0, "");
  const Media media(s, volume::Filter::Nearest, budget);
  MediaTracker tr(media);
  const MediumPoint mp = tr.at({0, 0, 0}, -1);
  const double c = 0.3;
  const double pr = 3.0 / (16.0 * M_PI) * (1 + c * c), g = 0.8, pm = (1 - g * g) / (4 * M_PI * std::pow(1 + g * g - 2 * g * c, 1.5));
  const Rgb p = mp.phase(float(c));
  for (int ch = 0; ch < 3; ++ch) {
    const double expected = (kRayleigh[ch] * pr + kMieScattering * pm) / (kRayleigh[ch] + kMieScattering);
    EXPECT_NEAR(p[ch], expected, 1e-5 * expected) << ch;
  }
  EXPECT_NEAR(mp.sigma_a.y, kMieExtinction - kMieScattering, 1e-10);
}

// both integrators at max_depth 1 (nothing scattered into the ray), a uniform sky of 1: each
// pixel is the air's transmittance along its ray to the ceiling (here at infinity)
TEST(Atmosphere, BothIntegratorsAndTheAovSeeTheClosedFormTransmittance) {
  for (const double el : {75.0, 30.0}) {
    const double r = el * M_PI / 180.0;
    const Vec3f look(float(std::cos(r)), float(std::sin(r)), 0.0f);
    RenderScene s = testing::empty_scene(8, 8, {0, 0, 0}, look * 100.0f, 0.05f, {1, 1, 1});
    s.atmosphere = air();
    s.geometry->commit();
    double expected[3], mean_T = 0;
    for (int c = 0; c < 3; ++c) {
      expected[c] = std::exp(-(kRayleigh[c] * kHr + kMieExtinction * kHm) / std::sin(r));
      mean_T += expected[c] / 3.0;
    }
    for (const char* integrator : {"raycast", "volpath"}) {
      RenderStats st;
      const int spp = std::string(integrator) == "volpath" ? 1024 : 1;
      const Film f = render(s, {.integrator = integrator, .spp = spp, .max_depth = 1, .aov_transmittance = true}, st);
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (int i = 0; i < 64; ++i) sum += double(f.rgb[size_t(i) * 3 + size_t(c)]);
        const double m = sum / 64.0;
        // volpath: an escape probability over 65 536 paths
        const double se = spp > 1 ? std::sqrt(expected[c] * (1 - expected[c]) / (64.0 * spp)) : 0.0;
        EXPECT_NEAR(m, expected[c], 0.005 * expected[c] + 3 * se) << integrator << " elevation " << el << " channel " << c;
      }
      double aov = 0;
      for (float v : f.transmittance) aov += double(v) / 64.0;
      EXPECT_NEAR(aov, mean_T, 0.005 * mean_T) << integrator << " AOV, elevation " << el;
    }
  }
}

}  // namespace
}  // namespace wg::render
