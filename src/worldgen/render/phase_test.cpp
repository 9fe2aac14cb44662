// Henyey–Greenstein (SPEC.md §6a) against closed forms derived here, not against phase.h:
// chi-square goodness of fit of sampled directions binned in (θ, φ) around the propagation
// direction, with expected counts from the closed-form CDF in cos θ
//   P(cos θ ≤ x) = (1 − g²)/(2g) · (1/sqrt(1 + g² − 2g x) − 1/(1 + g))     ((1 + x)/2 for g = 0)
// (the derivative of this is 2π·p(x), it is 0 at x = −1 and 1 at x = 1) and uniform in φ;
// normalisation and mean cosine by quadrature; sampled mean cosine g within 4 standard
// errors; returned pdf = p at the sample; and a negative control: samples drawn with −g fail
// the test against +g's density, so the test can tell the sign convention apart.
#include <worldgen/render/phase.h>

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

constexpr int kThetaBins = 36, kPhiBins = 24;  // 5° × 15° cells around d
constexpr size_t kSamples = 1000000;

/// HG density per steradian, written out here in double.
double hg_density(double c, double g) { return (1.0 - g * g) / (4.0 * kPi * std::pow(1.0 + g * g - 2.0 * g * c, 1.5)); }

/// P(cos θ ≤ x), the closed form above.
double hg_cdf(double x, double g) {
  if (g == 0.0) return 0.5 * (1.0 + x);
  return (1.0 - g * g) / (2.0 * g) * (1.0 / std::sqrt(1.0 + g * g - 2.0 * g * x) - 1.0 / (1.0 + g));
}

/// An orthonormal basis (s, t, n) around unit n by Gram–Schmidt from the axis least aligned
/// with it: deliberately not render::Frame, which the sampler under test uses.
struct Basis {
  Vec3d s, t, n;
};
Basis basis_around(const Vec3d& n) {
  const Vec3d a = std::fabs(n.x) < 0.5 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
  const Vec3d s = normalize(a - n * dot(a, n));
  return {s, cross(n, s), n};
}

/// Expected counts of the (θ, φ) cells for `n` samples of HG(g) about d.
std::vector<double> hg_expected(double g, size_t n) {
  std::vector<double> e(size_t(kThetaBins * kPhiBins));
  for (int i = 0; i < kThetaBins; ++i) {
    const double c_hi = std::cos(kPi * i / kThetaBins), c_lo = std::cos(kPi * (i + 1) / kThetaBins);
    const double p = i + 1 == kThetaBins ? hg_cdf(c_hi, g) : hg_cdf(c_hi, g) - hg_cdf(c_lo, g);
    for (int j = 0; j < kPhiBins; ++j) e[size_t(i * kPhiBins + j)] = double(n) * p / kPhiBins;
  }
  return e;
}

struct HgRun {
  std::vector<double> counts;
  double mean_cos = 0, se_cos = 0;
  double max_pdf_err = 0;     // |pdf − p(double)| / p over the samples
  double max_pdf_hg_err = 0;  // |pdf − henyey_greenstein(cos, g)| / pdf
  double max_len_err = 0;     // | |wi| − 1 |
};

/// Draws `n` samples of sample_henyey_greenstein(d, g) and bins them in (θ, φ) about d.
HgRun run_hg(const Vec3d& d, float g, size_t n, uint64_t seed) {
  HgRun r;
  r.counts.assign(size_t(kThetaBins * kPhiBins), 0.0);
  const Basis b = basis_around(d);
  const Vec3f df(d);
  Pcg32 rng(seed);
  double sum = 0, sum2 = 0;
  for (size_t k = 0; k < n; ++k) {
    const float u1 = rng.next_float(), u2 = rng.next_float();
    float pdf = 0;
    const Vec3d w(sample_henyey_greenstein(df, g, u1, u2, pdf));
    const double c = std::clamp(dot(w, b.n), -1.0, 1.0);
    const double phi = std::atan2(dot(w, b.t), dot(w, b.s)) + kPi;
    const int i = std::min(int(std::acos(c) / kPi * kThetaBins), kThetaBins - 1);
    const int j = std::min(int(phi / (2.0 * kPi) * kPhiBins), kPhiBins - 1);
    r.counts[size_t(i * kPhiBins + j)] += 1.0;
    sum += c;
    sum2 += c * c;
    const double p = hg_density(c, double(g));
    r.max_pdf_err = std::max(r.max_pdf_err, std::fabs(double(pdf) - p) / p);
    const double p_hg = double(henyey_greenstein(float(c), g));
    r.max_pdf_hg_err = std::max(r.max_pdf_hg_err, std::fabs(double(pdf) - p_hg) / double(pdf));
    r.max_len_err = std::max(r.max_len_err, std::fabs(length(w) - 1.0));
  }
  r.mean_cos = sum / double(n);
  r.se_cos = std::sqrt(std::max(0.0, sum2 / double(n) - r.mean_cos * r.mean_cos) / double(n));
  return r;
}

struct Case {
  float g;
  Vec3d d;  // propagation direction; the poles and oblique ones exercise the frame
};
const Case kCases[] = {
    {0.0f, {0, 0, 1}},
    {0.3f, {0, 0, -1}},
    {0.85f, normalize(Vec3d(0.3, -0.5, 0.81))},
    {-0.5f, normalize(Vec3d(-1.0, 2.0, 0.1))},
};

TEST(Phase, ClosedFormCdfIsTheIntegralOfTheDensity) {
  // The expected counts rest on hg_cdf: check its ends and its derivative (2π·p) here, so the
  // chi-square below compares the sampler with the SPEC's density and nothing else.
  for (const double g : {0.0, 0.3, 0.85, -0.5}) {
    SCOPED_TRACE(::testing::Message() << "g = " << g);
    EXPECT_NEAR(hg_cdf(-1.0, g), 0.0, 1e-12);
    EXPECT_NEAR(hg_cdf(1.0, g), 1.0, 1e-12);
    for (const double x : {-0.9, -0.3, 0.0, 0.5, 0.95}) {
      const double h = 1e-5, deriv = (hg_cdf(x + h, g) - hg_cdf(x - h, g)) / (2.0 * h);
      EXPECT_NEAR(deriv, 2.0 * kPi * hg_density(x, g), 1e-6 * deriv);
    }
  }
}

TEST(Phase, HenyeyGreensteinMatchesTheSpecFormulaAndIsNormalised) {
  for (const Case& cs : kCases) {
    const double g = double(cs.g);
    SCOPED_TRACE(::testing::Message() << "g = " << g);
    // hand-checked points: forward (1 + g)/(4π(1 − g)²), backward (1 − g)/(4π(1 + g)²)
    EXPECT_NEAR(double(henyey_greenstein(1.0f, cs.g)), (1.0 + g) / (4.0 * kPi * (1.0 - g) * (1.0 - g)),
                1e-5 * hg_density(1.0, g));
    EXPECT_NEAR(double(henyey_greenstein(-1.0f, cs.g)), (1.0 - g) / (4.0 * kPi * (1.0 + g) * (1.0 + g)),
                1e-5 * hg_density(-1.0, g));
    // ∫ p dω = 2π ∫ p(x) dx = 1 and ∫ cos θ p dω = g, composite Simpson over cos θ
    const int n = 20000;
    double norm = 0, mean = 0;
    for (int i = 0; i <= n; ++i) {
      const double x = -1.0 + 2.0 * i / n, w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      const double p = double(henyey_greenstein(float(x), cs.g));
      norm += w * p;
      mean += w * x * p;
    }
    norm *= 2.0 * kPi * (2.0 / n) / 3.0;
    mean *= 2.0 * kPi * (2.0 / n) / 3.0;
    EXPECT_NEAR(norm, 1.0, 1e-5);
    EXPECT_NEAR(mean, g, 1e-5);
  }
}

TEST(Phase, SamplingFitsTheDensityByChiSquare) {
  uint64_t seed = 11;
  for (const Case& cs : kCases) {
    SCOPED_TRACE(::testing::Message() << "g = " << cs.g);
    const HgRun r = run_hg(cs.d, cs.g, kSamples, ++seed);
    const ChiSquare c = chi_square(r.counts, hg_expected(double(cs.g), kSamples));
    const double thr = chi_square_threshold(c.dof);
    std::printf("[chi2] HG g=%5.2f: chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f; mean cos = %.5f +- %.5f\n",
                double(cs.g), c.stat, c.dof, thr, r.mean_cos, r.se_cos);
    EXPECT_LT(c.stat, thr) << "dof " << c.dof;
    EXPECT_GT(c.dof, 300);  // the cells resolve the lobe (most are not pooled)
    // mean cosine = g (the sign convention: g > 0 scatters along d)
    EXPECT_NEAR(r.mean_cos, double(cs.g), 4.0 * r.se_cos);
    // the returned pdf is the density at the sample, and the sample is a unit vector
    EXPECT_LT(r.max_pdf_err, 2e-4);
    EXPECT_LT(r.max_pdf_hg_err, 2e-4);
    EXPECT_LT(r.max_len_err, 1e-5);
  }
}

TEST(Phase, ChiSquareRejectsTheOppositeSignConvention) {
  // Negative control: samples drawn with −g against +g's density. A sampler that measured θ
  // from −d (pbrt-v4's wo convention) would look exactly like this.
  uint64_t seed = 101;
  for (const Case& cs : kCases) {
    if (cs.g == 0.0f) continue;
    SCOPED_TRACE(::testing::Message() << "g = " << cs.g);
    const size_t n = 200000;
    const HgRun r = run_hg(cs.d, -cs.g, n, ++seed);
    const ChiSquare c = chi_square(r.counts, hg_expected(double(cs.g), n));
    const double thr = chi_square_threshold(c.dof);
    std::printf("[chi2] HG sampled with -g=%5.2f against +g: chi2 = %.3g, dof = %d, threshold = %.1f\n", double(-cs.g),
                c.stat, c.dof, thr);
    EXPECT_GT(c.stat, 100.0 * thr);
  }
}

TEST(Phase, SmallAsymmetryIsContinuousWithTheIsotropicBranch) {
  // sample_henyey_greenstein_cos switches to 1 − 2u below |g| = 1e-3: the inverse CDF just
  // above the switch must agree with it to O(g).
  for (const float u : {0.05f, 0.3f, 0.5f, 0.77f, 0.99f}) {
    const double iso = 1.0 - 2.0 * double(u);
    EXPECT_NEAR(double(sample_henyey_greenstein_cos(0.0011f, u)), iso, 5e-3) << "u " << u;
    EXPECT_NEAR(double(sample_henyey_greenstein_cos(-0.0011f, u)), iso, 5e-3) << "u " << u;
    // and the branch above the switch inverts the closed-form CDF (u or 1 − u: both uniform)
    for (const float g : {0.3f, 0.85f, -0.5f}) {
      const double c = double(sample_henyey_greenstein_cos(g, u));
      const double p = hg_cdf(c, double(g));
      EXPECT_TRUE(std::fabs(p - double(u)) < 1e-4 || std::fabs(p - (1.0 - double(u))) < 1e-4)
          << "g " << g << " u " << u << " cdf(sample) " << p;
    }
  }
}

}  // namespace
}  // namespace wg::render
