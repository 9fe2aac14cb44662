// Surface BSDFs (SPEC.md §6a) against closed forms and quadrature derived here:
// - chi-square of sample() for the non-delta materials (Lambert, Phong n = 10 and 100, a
//   Lambert + Phong mixture, a Lambert + mirror mixture) over (θ, φ) cells of the hemisphere
//   with expected counts from Gauss–Legendre quadrature of pdf() over each cell, plus a cell
//   for "no sample" (a Phong direction drawn below the surface) and one for delta samples;
// - ∫ pdf dω over the hemisphere equals the non-delta probability mass, computed
//   independently in the Phong lobe's own frame; sample()'s weight = eval/pdf;
// - the directional albedo ∫ eval dω: kd·color for Lambert, ks at normal incidence for the
//   normalised Phong lobe ((n+2)/(2π) integrates cos^n θ cos θ to 1), ≤ kd·max(color) + ks;
// - Fresnel against the sin/tan form of Fresnel's equations, at normal incidence
//   ((n−1)/(n+1))², at Brewster's angle (r_∥ = 0, so F = r_⊥²/2 = cos²(2θ_B)/2), and under
//   total internal reflection; the dielectric's sampling frequencies (binomial z-test),
//   Snell's law and the 1/η² radiance weight; the mirror.
#include <worldgen/render/bsdf.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include <worldgen/render/test_chi_square.h>

#include <worldgen/core/rng.h>

namespace wg::render {
namespace {

using testing::chi_square;
using testing::chi_square_threshold;
using testing::ChiSquare;

constexpr double kZTwoSided = 3.890591886;  // |z| exceeded with probability 1e-4

/// An orthonormal basis around unit n (Gram–Schmidt), not render::Frame.
struct Basis {
  Vec3d s, t, n;
};
Basis basis_around(const Vec3d& n) {
  const Vec3d a = std::fabs(n.x) < 0.5 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
  const Vec3d s = normalize(a - n * dot(a, n));
  return {s, cross(n, s), n};
}
Vec3d spherical(const Basis& b, double theta, double phi) {
  return b.s * (std::sin(theta) * std::cos(phi)) + b.t * (std::sin(theta) * std::sin(phi)) + b.n * std::cos(theta);
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n, Numerical Recipes' gauleg).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) : x(size_t(n)), w(size_t(n)) {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), pp = 0;
      for (int it = 0; it < 100; ++it) {
        double p1 = 1, p2 = 0;
        for (int j = 1; j <= n; ++j) {
          const double p3 = p2;
          p2 = p1;
          p1 = ((2.0 * j - 1.0) * z * p2 - (j - 1.0) * p3) / j;
        }
        pp = n * (z * p1 - p2) / (z * z - 1.0);
        const double dz = p1 / pp;
        z -= dz;
        if (std::fabs(dz) < 1e-15) break;
      }
      x[size_t(i)] = z;
      w[size_t(i)] = 2.0 / ((1.0 - z * z) * pp * pp);
    }
  }
};

// The hemisphere about the facing normal in (θ, φ) cells: 2.5° × 5°.
constexpr int kT = 36, kP = 72;
constexpr size_t kCells = size_t(kT * kP), kNoSample = kCells, kDelta = kCells + 1, kBad = kCells + 2;

struct Quadrature {
  std::vector<double> pdf;  // ∫ pdf dω per cell
  double pdf_total = 0;
  Vec3d albedo;  // ∫ eval dω over the hemisphere
};

/// Integrates pdf() and eval() over each cell, 6 × 6 Gauss–Legendre points in (cos θ, φ).
Quadrature integrate(const Bsdf& bsdf, const Basis& b) {
  static const GaussLegendre gl(6);
  Quadrature q;
  q.pdf.assign(kCells, 0.0);
  for (int i = 0; i < kT; ++i) {
    const double c0 = std::cos(0.5 * kPi * (i + 1) / kT), c1 = std::cos(0.5 * kPi * i / kT);
    for (int j = 0; j < kP; ++j) {
      const double p0 = 2.0 * kPi * j / kP, p1 = 2.0 * kPi * (j + 1) / kP;
      double sum = 0;
      for (size_t a = 0; a < gl.x.size(); ++a)
        for (size_t k = 0; k < gl.x.size(); ++k) {
          const double c = 0.5 * (c0 + c1) + 0.5 * (c1 - c0) * gl.x[a];
          const double phi = 0.5 * (p0 + p1) + 0.5 * (p1 - p0) * gl.x[k] - kPi;
          const double w = gl.w[a] * gl.w[k] * 0.25 * (c1 - c0) * (p1 - p0);
          const Vec3f d(spherical(b, std::acos(c), phi));
          sum += w * double(bsdf.pdf(d));
          q.albedo += Vec3d(bsdf.eval(d)) * w;
        }
      q.pdf[size_t(i * kP + j)] = sum;
      q.pdf_total += sum;
    }
  }
  return q;
}

/// The fraction of a normalised Phong lobe of exponent n about an axis at θ_r from the
/// normal that lies above the surface, in the lobe's frame: cos α = c has density
/// (n + 1) c^n on [0, 1]; at a given c, the directions c·r + s·(cos φ e₁ + sin φ e₂) with
/// e₁ toward the normal are above the surface when cos φ > −c cos θ_r / (s sin θ_r).
double phong_mass_above(double n, double theta_r) {
  const int m = 200000;  // composite Simpson in c
  double sum = 0;
  for (int i = 0; i <= m; ++i) {
    const double c = double(i) / m, s = std::sqrt(std::max(0.0, 1.0 - c * c));
    double frac = 1.0;  // the whole circle is above the surface when the lobe axis is the normal
    if (s * std::sin(theta_r) > 0.0) {
      const double a = -c * std::cos(theta_r) / (s * std::sin(theta_r));
      frac = std::acos(std::clamp(a, -1.0, 1.0)) / kPi;
    }
    const double w = (i == 0 || i == m) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * (n + 1.0) * std::pow(c, n) * frac;
  }
  return sum / (3.0 * m);
}

struct LobeCase {
  const char* name;
  Material m;
  Vec3d normal;
  double theta_o_deg;
  bool back_side = false;  // wo on the side opposite to the normal (two-sided BSDF)
};

Material material(float kd, Rgb color, float ks, float shininess, float kr = 0) {
  Material m;
  m.kd = kd;
  m.color = color;
  m.ks = ks;
  m.shininess = shininess;
  m.kr = kr;
  return m;
}

std::vector<LobeCase> lobe_cases() {
  const Vec3d z(0, 0, 1), tilted = normalize(Vec3d(0.2, -0.3, 0.93));
  const Material lambert = material(0.9f, {0.8f, 0.5f, 0.2f}, 0, 32);
  const Material phong10 = material(0, {0.8f, 0.8f, 0.8f}, 1.0f, 10);
  const Material phong100 = material(0, {0.8f, 0.8f, 0.8f}, 0.8f, 100);
  const Material mix = material(0.5f, {0.8f, 0.8f, 0.8f}, 0.4f, 20);
  const Material mirror_mix = material(0.5f, {0.8f, 0.8f, 0.8f}, 0, 32, 0.3f);
  return {
      {"lambert", lambert, z, 0},         {"lambert", lambert, tilted, 50},   {"lambert", lambert, z, 85, true},
      {"phong10", phong10, z, 0},         {"phong10", phong10, tilted, 40},   {"phong10", phong10, z, 75},
      {"phong100", phong100, z, 0},       {"phong100", phong100, tilted, 40}, {"phong100", phong100, z, 80, true},
      {"kd.5+ks.4", mix, z, 0},           {"kd.5+ks.4", mix, tilted, 30},     {"kd.5+ks.4", mix, z, 65},
      {"kd.5+kr.3", mirror_mix, z, 45},
  };
}

TEST(Bsdf, SamplingFitsPdfByChiSquareAndWeightIsEvalOverPdf) {
  constexpr size_t kN = 400000;
  uint64_t seed = 1000;
  for (const LobeCase& lc : lobe_cases()) {
    SCOPED_TRACE(::testing::Message() << lc.name << " at θo = " << lc.theta_o_deg << "°" << (lc.back_side ? " (back)" : ""));
    const Vec3d nf = lc.back_side ? -lc.normal : lc.normal;
    const Basis b = basis_around(nf);
    const Vec3d wo = spherical(b, lc.theta_o_deg * kPi / 180.0, 0.7);
    const Bsdf bsdf(lc.m, Vec3f(lc.normal), Vec3f(wo));
    ASSERT_NEAR(dot(Vec3d(bsdf.facing_normal()), nf), 1.0, 1e-6);
    const Quadrature q = integrate(bsdf, b);

    // the probability masses, independently of the code under test
    const double wd = double(lc.m.kd) * double(max_channel(lc.m.color)), ws = double(lc.m.ks), wr = double(lc.m.kr);
    const double above = ws > 0.0 ? phong_mass_above(double(lc.m.shininess), lc.theta_o_deg * kPi / 180.0) : 1.0;
    const double mass = (wd + ws * above) / (wd + ws + wr);
    EXPECT_NEAR(q.pdf_total, mass, 2e-4) << "∫ pdf dω over the hemisphere";
    EXPECT_LE(q.pdf_total, 1.0 + 1e-4);

    std::vector<double> expected(kBad + 1, 0.0), observed(kBad + 1, 0.0);
    for (size_t i = 0; i < kCells; ++i) expected[i] = double(kN) * q.pdf[i];
    expected[kDelta] = double(kN) * wr / (wd + ws + wr);
    expected[kNoSample] = std::max(0.0, double(kN) - double(kN) * q.pdf_total - expected[kDelta]);
    // Where no mass is lost, "no sample" is still possible: a draw that lands exactly on the
    // horizon (Phong with u1 = 0 gives cos α = 0; the cosine warp on the unit circle) has
    // pdf 0. That has probability ~2^-24 per draw with 24-bit uniforms; bound it apart.
    const bool no_sample_in_chi2 = expected[kNoSample] >= 5.0;

    Pcg32 rng(++seed);
    double max_weight_err = 0, max_pdf_err = 0, max_lambert_err = 0;
    for (size_t k = 0; k < kN; ++k) {
      const float ul = rng.next_float(), u1 = rng.next_float(), u2 = rng.next_float();
      BsdfSample s;
      if (!bsdf.sample(ul, u1, u2, s)) {
        observed[kNoSample] += 1;
        continue;
      }
      if (s.delta) {
        observed[kDelta] += 1;
        continue;
      }
      const Vec3d wi(s.wi);
      const double c = dot(wi, nf);
      if (c <= 0.0 || s.transmission) {
        observed[kBad] += 1;
        continue;
      }
      const double phi = std::atan2(dot(wi, b.t), dot(wi, b.s)) + kPi;
      const int i = std::min(int(std::acos(std::min(c, 1.0)) / (0.5 * kPi) * kT), kT - 1);
      const int j = std::min(int(phi / (2.0 * kPi) * kP), kP - 1);
      observed[size_t(i * kP + j)] += 1;
      // weight = eval/pdf, pdf = pdf(wi)
      const float p = bsdf.pdf(s.wi);
      const Rgb f = bsdf.eval(s.wi);
      max_pdf_err = std::max(max_pdf_err, std::fabs(double(s.pdf) - double(p)) / double(p));
      for (int ch = 0; ch < 3; ++ch) {
        const double ref = double(f[ch]) / double(p);
        max_weight_err = std::max(max_weight_err, std::fabs(double(s.weight[ch]) - ref) / std::max(ref, 1e-30));
      }
      // pure Lambert: the weight is kd·color (closed form: cos/π cancels)
      if (ws == 0.0 && wr == 0.0)
        for (int ch = 0; ch < 3; ++ch)
          max_lambert_err = std::max(max_lambert_err, std::fabs(double(s.weight[ch]) - double(lc.m.kd * lc.m.color[ch])));
    }
    const double no_sample = observed[kNoSample];
    if (!no_sample_in_chi2) {
      EXPECT_LE(no_sample, 10.0 + 1e-5 * double(kN)) << "samples lost where ∫ pdf dω = 1";
      observed[kNoSample] = expected[kNoSample] = 0.0;
    }
    const ChiSquare cs = chi_square(observed, expected);
    const double thr = chi_square_threshold(cs.dof);
    std::printf("[chi2] BSDF %-9s θo=%2.0f°%s: chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f; ∫pdf = %.5f (expected %.5f), "
                "no-sample %.0f (expected %.0f)\n",
                lc.name, lc.theta_o_deg, lc.back_side ? " back" : "", cs.stat, cs.dof, thr, q.pdf_total, mass,
                no_sample, expected[kNoSample]);
    EXPECT_LT(cs.stat, thr) << "dof " << cs.dof;
    EXPECT_EQ(observed[kBad], 0.0) << "non-delta samples below the surface or marked transmission";
    EXPECT_LT(max_pdf_err, 1e-6);
    EXPECT_LT(max_weight_err, 1e-5);
    EXPECT_LT(max_lambert_err, 1e-6);
  }
}

TEST(Bsdf, DirectionalAlbedoConservesEnergy) {
  for (const LobeCase& lc : lobe_cases()) {
    SCOPED_TRACE(::testing::Message() << lc.name << " at θo = " << lc.theta_o_deg << "°");
    const Vec3d nf = lc.back_side ? -lc.normal : lc.normal;
    const Basis b = basis_around(nf);
    const Vec3d wo = spherical(b, lc.theta_o_deg * kPi / 180.0, 0.7);
    const Bsdf bsdf(lc.m, Vec3f(lc.normal), Vec3f(wo));
    const Vec3d albedo = integrate(bsdf, b).albedo;
    const double bound = double(lc.m.kd) * double(max_channel(lc.m.color)) + double(lc.m.ks);
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_LE(albedo[ch], bound + 1e-4) << "channel " << ch;
      const double lambert = double(lc.m.kd) * double(lc.m.color[ch]);
      if (lc.m.ks == 0.0f) {
        EXPECT_NEAR(albedo[ch], lambert, 1e-5) << "Lambert: kd·color, channel " << ch;
      }
      // normalised Phong at normal incidence: (n+2)/(2π) ∫ cos^n θ cos θ dω = 1, so ks + Lambert
      if (lc.m.ks > 0.0f && lc.theta_o_deg == 0.0) {
        EXPECT_NEAR(albedo[ch], lambert + double(lc.m.ks), 2e-4) << "normal incidence, channel " << ch;
      }
    }
  }
}

// ---- Fresnel, Snell, the dielectric and the mirror ----

/// Fresnel reflectance from the sin/tan form of Fresnel's equations (Born & Wolf):
/// r_⊥ = −sin(θi − θt)/sin(θi + θt), r_∥ = tan(θi − θt)/tan(θi + θt); eta = n_t/n_i.
double fresnel_ref(double theta_i, double eta) {
  if (theta_i == 0.0) return ((eta - 1.0) / (eta + 1.0)) * ((eta - 1.0) / (eta + 1.0));
  const double st = std::sin(theta_i) / eta;
  if (st >= 1.0) return 1.0;
  const double tt = std::asin(st);
  const double rs = -std::sin(theta_i - tt) / std::sin(theta_i + tt), rp = std::tan(theta_i - tt) / std::tan(theta_i + tt);
  return 0.5 * (rs * rs + rp * rp);
}

double rad(double deg) { return deg * kPi / 180.0; }

TEST(Bsdf, FresnelAtNormalIncidenceBrewsterAndGeneralAngles) {
  for (const double n : {1.333, 1.5}) {
    SCOPED_TRACE(::testing::Message() << "n = " << n);
    const double f0 = ((n - 1.0) / (n + 1.0)) * ((n - 1.0) / (n + 1.0));  // 0.02037 / 0.04
    EXPECT_NEAR(double(fresnel_dielectric(1.0f, float(n))), f0, 1e-6);
    EXPECT_NEAR(double(fresnel_dielectric(1.0f, float(1.0 / n))), f0, 1e-6) << "from the dense side";
    // Brewster: tan θ_B = n_t/n_i, θi + θt = 90°, r_∥ = 0 and r_⊥ = cos 2θ_B = (1 − η²)/(1 + η²)
    for (const double eta : {n, 1.0 / n}) {
      const double tb = std::atan(eta), rperp = (1.0 - eta * eta) / (1.0 + eta * eta);
      EXPECT_NEAR(double(fresnel_dielectric(float(std::cos(tb)), float(eta))), 0.5 * rperp * rperp, 2e-6)
          << "Brewster θ_B = " << tb * 180.0 / kPi << "°, η = " << eta;
    }
    for (const double deg : {5.0, 20.0, 45.0, 60.0, 80.0, 89.0}) {
      EXPECT_NEAR(double(fresnel_dielectric(float(std::cos(rad(deg))), float(n))), fresnel_ref(rad(deg), n), 2e-6)
          << "outside, θi = " << deg;
      const double inside = deg * 0.45;  // below the critical angle (≥ 41.8°) from the dense side
      EXPECT_NEAR(double(fresnel_dielectric(float(std::cos(rad(inside))), float(1.0 / n))), fresnel_ref(rad(inside), 1.0 / n),
                  2e-6)
          << "inside, θi = " << inside;
    }
  }
}

TEST(Bsdf, TotalInternalReflectionPastTheCriticalAngle) {
  for (const double n : {1.333, 1.5}) {
    const double crit = std::asin(1.0 / n);  // 48.6° / 41.8°
    SCOPED_TRACE(::testing::Message() << "n = " << n << ", θc = " << crit * 180.0 / kPi << "°");
    for (const double extra_deg : {0.05, 1.0, 10.0, 30.0, 47.0}) {
      const double th = crit + rad(extra_deg);
      if (th >= 0.5 * kPi) continue;
      EXPECT_EQ(fresnel_dielectric(float(std::cos(th)), float(1.0 / n)), 1.0f) << "θ = " << th * 180.0 / kPi;
      Vec3f wt;
      EXPECT_FALSE(refract(Vec3f(float(std::sin(th)), 0, float(std::cos(th))), {0, 0, 1}, float(1.0 / n), wt));
    }
    EXPECT_LT(fresnel_dielectric(float(std::cos(crit - rad(0.5))), float(1.0 / n)), 1.0f);
    // a glass surface seen from inside past the critical angle reflects everything
    Material m = material(0, {0.8f, 0.8f, 0.8f}, 0, 32);
    m.kt = 1;
    m.ior = float(n);
    const double th = crit + rad(5.0);
    const Bsdf bsdf(m, {0, 0, 1}, Vec3f(float(std::sin(th)), 0, float(-std::cos(th))));
    EXPECT_FALSE(bsdf.entering());
    Pcg32 rng(5);
    for (int k = 0; k < 1000; ++k) {
      BsdfSample s;
      ASSERT_TRUE(bsdf.sample(rng.next_float(), rng.next_float(), rng.next_float(), s));
      ASSERT_TRUE(s.delta);
      ASSERT_FALSE(s.transmission);
      ASSERT_NEAR(double(s.weight.x), 1.0, 1e-6);
    }
    Vec3f rd, td;
    Rgb rw, tw;
    bsdf.specular_lobes(rd, rw, td, tw);
    EXPECT_NEAR(double(rw.x), 1.0, 1e-6);
    EXPECT_TRUE(is_black(tw));
  }
}

struct DielectricCase {
  double theta_deg;
  bool inside;  // wo on the side opposite to the normal: η = 1/ior
  float kd;
};

TEST(Bsdf, DielectricChoosesReflectionWithProbabilityFresnelAndObeysSnell) {
  // Convention (bsdf.cpp, pbrt-v4's radiance mode): η = n on wi's side / n on wo's side
  // (ior entering, 1/ior leaving); a refracted sample carries kt·(1 − F)/η² over its choice
  // probability, because radiance (not importance) is what crosses the surface.
  constexpr size_t kN = 200000;
  const double ior = 1.5;
  uint64_t seed = 77;
  for (const DielectricCase dc : {DielectricCase{60, false, 0}, DielectricCase{30, true, 0}, DielectricCase{45, false, 0.3f},
                                  DielectricCase{10, true, 0.3f}}) {
    SCOPED_TRACE(::testing::Message() << "θo = " << dc.theta_deg << (dc.inside ? " inside" : " outside") << ", kd = " << dc.kd);
    Material m = material(dc.kd, {0.8f, 0.8f, 0.8f}, 0, 32);
    m.kt = 0.6f;
    m.ior = float(ior);
    const Vec3d n(0, 0, 1), nf = dc.inside ? -n : n;
    const double th = rad(dc.theta_deg), eta = dc.inside ? 1.0 / ior : ior;
    const Vec3d wo = normalize(Vec3d(std::sin(th) * std::cos(0.4), std::sin(th) * std::sin(0.4), 0) + nf * std::cos(th));
    const Bsdf bsdf(m, Vec3f(n), Vec3f(wo));
    ASSERT_EQ(bsdf.entering(), !dc.inside);
    ASSERT_NEAR(double(bsdf.eta()), eta, 1e-6);

    const double F = fresnel_ref(th, eta), kt = double(m.kt), wd = double(m.kd) * 0.8, w = wd + kt;
    // the mirror direction and the refracted one by Snell (sin θt = sin θi/η, opposite side,
    // tangential part reversed), in double
    const Vec3d mirror = nf * (2.0 * dot(wo, nf)) - wo;
    const double cos_t = std::sqrt(1.0 - std::sin(th) * std::sin(th) / (eta * eta));
    const Vec3d tangent = wo - nf * std::cos(th), refracted = -tangent / eta - nf * cos_t;

    Pcg32 rng(++seed);
    double n_refl = 0, n_trans = 0, n_diffuse = 0, sum_wr = 0, sum_wt = 0, max_dir_err = 0, max_snell_err = 0;
    double max_wt_err = 0, max_pt_err = 0, max_wr_err = 0, max_pr_err = 0;  // weights and pdfs against the closed forms
    for (size_t k = 0; k < kN; ++k) {
      BsdfSample s;
      ASSERT_TRUE(bsdf.sample(rng.next_float(), rng.next_float(), rng.next_float(), s));
      if (!s.delta) {
        n_diffuse += 1;
        continue;
      }
      const Vec3d wi(s.wi);
      if (s.transmission) {
        n_trans += 1;
        sum_wt += double(s.weight.x);
        max_dir_err = std::max(max_dir_err, length(wi - refracted));
        // n_i sin θi = n_t sin θt with sin from the cross products
        max_snell_err = std::max(max_snell_err, std::fabs(length(cross(wo, nf)) - eta * length(cross(wi, nf))));
        max_wt_err = std::max(max_wt_err, std::fabs(double(s.weight.x) - w / (eta * eta)));
        max_pt_err = std::max(max_pt_err, std::fabs(double(s.pdf) - kt / w * (1.0 - F)));
      } else {
        n_refl += 1;
        sum_wr += double(s.weight.x);
        max_dir_err = std::max(max_dir_err, length(wi - mirror));
        max_wr_err = std::max(max_wr_err, std::fabs(double(s.weight.x) - w));
        max_pr_err = std::max(max_pr_err, std::fabs(double(s.pdf) - kt / w * F));
      }
    }
    // frequencies: P(reflect) = (kt/w)·F, P(refract) = (kt/w)·(1 − F), binomial z-tests
    const double N = double(kN), pr = kt / w * F, pt = kt / w * (1.0 - F);
    const double zr = (n_refl - N * pr) / std::sqrt(N * pr * (1.0 - pr));
    const double zt = (n_trans - N * pt) / std::sqrt(N * pt * (1.0 - pt));
    std::printf("[z] dielectric θo=%2.0f° %s kd=%.1f: F = %.5f, reflected %.0f (expected %.0f, z = %+.2f), refracted %.0f "
                "(expected %.0f, z = %+.2f)\n",
                dc.theta_deg, dc.inside ? "inside " : "outside", double(dc.kd), F, n_refl, N * pr, zr, n_trans, N * pt, zt);
    EXPECT_LT(std::fabs(zr), kZTwoSided);
    EXPECT_LT(std::fabs(zt), kZTwoSided);
    EXPECT_NEAR(n_diffuse / N, wd / w, kZTwoSided * std::sqrt(wd / w * (1.0 - wd / w) / N) + 1e-12);
    EXPECT_LT(max_dir_err, 2e-6);
    EXPECT_LT(max_snell_err, 2e-6);
    EXPECT_LT(max_wt_err, 1e-5) << "refracted weight: w/η² = " << w / (eta * eta);
    EXPECT_LT(max_pt_err, 1e-5) << "refraction choice probability (kt/w)(1 − F)";
    EXPECT_LT(max_wr_err, 1e-5) << "reflected weight: w = " << w;
    EXPECT_LT(max_pr_err, 1e-5) << "reflection choice probability (kt/w)·F";
    // the estimators of the two lobes: E[weight·1_R] = kt·F, E[weight·1_T] = kt·(1 − F)/η²
    const double se_r = w * std::sqrt(pr * (1.0 - pr) / N), se_t = w / (eta * eta) * std::sqrt(pt * (1.0 - pt) / N);
    EXPECT_NEAR(sum_wr / N, kt * F, kZTwoSided * se_r);
    EXPECT_NEAR(sum_wt / N, kt * (1.0 - F) / (eta * eta), kZTwoSided * se_t);
    // Whitted's lobes say the same
    Vec3f rd, td;
    Rgb rw, tw;
    bsdf.specular_lobes(rd, rw, td, tw);
    EXPECT_NEAR(double(rw.x), kt * F, 1e-5);
    EXPECT_NEAR(double(tw.x), kt * (1.0 - F) / (eta * eta), 1e-5);
    EXPECT_LT(length(Vec3d(rd) - mirror), 2e-6);
    EXPECT_LT(length(Vec3d(td) - refracted), 2e-6);
  }
}

TEST(Bsdf, MirrorReflectsWo) {
  Material m = material(0, {0.8f, 0.8f, 0.8f}, 0, 32, 1.0f);
  Pcg32 rng(3);
  for (int k = 0; k < 200; ++k) {
    const Vec3d n = normalize(Vec3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    Vec3d wo = normalize(Vec3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    if (std::fabs(dot(wo, n)) < 1e-3) continue;
    const Bsdf bsdf(m, Vec3f(n), Vec3f(wo));
    EXPECT_FALSE(bsdf.has_non_delta());
    BsdfSample s;
    ASSERT_TRUE(bsdf.sample(rng.next_float(), rng.next_float(), rng.next_float(), s));
    const Vec3d mirror = n * (2.0 * dot(wo, n)) - wo;  // the same on either side of the surface
    EXPECT_LT(length(Vec3d(s.wi) - mirror), 2e-6);
    EXPECT_TRUE(s.delta);
    EXPECT_FALSE(s.transmission);
    EXPECT_NEAR(double(s.weight.x), 1.0, 1e-6);
    EXPECT_NEAR(double(s.pdf), 1.0, 1e-6);
    EXPECT_TRUE(is_black(bsdf.eval(s.wi)));
    EXPECT_EQ(bsdf.pdf(s.wi), 0.0f);
  }
}

}  // namespace
}  // namespace wg::render
