// Sampling warps and tabulated distributions (render/sampling.h) against closed forms:
// chi-square of the cosine-weighted hemisphere (P(cos θ ≤ x) = x², uniform in φ) and of the
// uniform sphere (uniform in z and φ), with negative controls; Frame's orthonormality;
// Distribution1D/2D: the returned pdf is the weight over the mean weight, pdf() agrees at
// the sample, the histogram (within bins too) fits by chi-square. The chi-square threshold
// itself is checked against tabulated quantiles.
#include <worldgen/render/sampling.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include <worldgen/render/test_chi_square.h>

#include <worldgen/core/rng.h>

namespace wg::render {
namespace {

using testing::chi_square;
using testing::chi_square_threshold;
using testing::ChiSquare;

TEST(Sampling, ChiSquareThresholdMatchesTheExactQuantiles) {
  // exact 1 − 1e-4 quantiles of χ²_k (mpmath: root of the regularised upper incomplete gamma
  // Q(k/2, x/2) = 1e-4). Wilson–Hilferty is 1.1 % high at 10 dof and within 0.2 % from the
  // 39 dof that the smallest test here has.
  const std::pair<int, double> exact[] = {
      {10, 35.5640139}, {39, 80.6461713}, {100, 161.3186570}, {800, 957.3813567}, {2592, 2868.3612201}};
  for (const auto& [k, x] : exact) EXPECT_NEAR(chi_square_threshold(k), x, (k < 20 ? 0.015 : 0.003) * x) << "dof " << k;
}

constexpr int kT = 20, kP = 40;  // cos θ (or z) × φ cells
constexpr size_t kN = 1000000;

/// Cells of (z, φ) for unit directions; z in [z_lo, 1].
template <typename Warp>
std::vector<double> histogram(Warp warp, double z_lo, uint64_t seed, double& max_len_err, double& min_z) {
  std::vector<double> h(size_t(kT * kP), 0.0);
  Pcg32 rng(seed);
  max_len_err = 0;
  min_z = 1;
  for (size_t k = 0; k < kN; ++k) {
    const float u1 = rng.next_float(), u2 = rng.next_float();
    const Vec3d v(warp(u1, u2));
    max_len_err = std::max(max_len_err, std::fabs(length(v) - 1.0));
    min_z = std::min(min_z, v.z);
    const double phi = std::atan2(v.y, v.x) + kPi;
    const int i = std::clamp(int((v.z - z_lo) / (1.0 - z_lo) * kT), 0, kT - 1);
    const int j = std::min(int(phi / (2.0 * kPi) * kP), kP - 1);
    h[size_t(i * kP + j)] += 1.0;
  }
  return h;
}

/// Expected counts from a CDF in z, uniform in φ.
template <typename Cdf>
std::vector<double> expected_from_cdf(Cdf cdf, double z_lo) {
  std::vector<double> e(size_t(kT * kP));
  for (int i = 0; i < kT; ++i) {
    const double z0 = z_lo + (1.0 - z_lo) * i / kT, z1 = z_lo + (1.0 - z_lo) * (i + 1) / kT;
    for (int j = 0; j < kP; ++j) e[size_t(i * kP + j)] = double(kN) * (cdf(z1) - cdf(z0)) / kP;
  }
  return e;
}

TEST(Sampling, CosineHemisphereFitsCosOverPiByChiSquare) {
  double len_err = 0, min_z = 0;
  const auto h = histogram(sample_cosine_hemisphere, 0.0, 21, len_err, min_z);
  // p(ω) = cos θ/π → p(cos θ) = 2 cos θ, P(cos θ ≤ x) = x²
  const ChiSquare c = chi_square(h, expected_from_cdf([](double x) { return x * x; }, 0.0));
  const double thr = chi_square_threshold(c.dof);
  std::printf("[chi2] cosine hemisphere: chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f\n", c.stat, c.dof, thr);
  EXPECT_LT(c.stat, thr);
  EXPECT_LT(len_err, 1e-6);
  EXPECT_GE(min_z, 0.0);
  // negative control: the same samples against the uniform hemisphere (P = x)
  const ChiSquare u = chi_square(h, expected_from_cdf([](double x) { return x; }, 0.0));
  std::printf("[chi2] cosine samples against the uniform hemisphere (negative control): chi2 = %.3g\n", u.stat);
  EXPECT_GT(u.stat, 100.0 * thr);
}

TEST(Sampling, UniformSphereFitsByChiSquare) {
  double len_err = 0, min_z = 0;
  const auto h = histogram(sample_uniform_sphere, -1.0, 22, len_err, min_z);
  const ChiSquare c = chi_square(h, expected_from_cdf([](double z) { return 0.5 * (1.0 + z); }, -1.0));
  const double thr = chi_square_threshold(c.dof);
  std::printf("[chi2] uniform sphere: chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f\n", c.stat, c.dof, thr);
  EXPECT_LT(c.stat, thr);
  EXPECT_LT(len_err, 1e-6);
  // negative control: the sphere's samples against a cosine-weighted upper hemisphere density
  // would put counts where 0 is expected
  const ChiSquare u = chi_square(h, expected_from_cdf([](double z) { return z > 0.0 ? z * z : 0.0; }, -1.0));
  EXPECT_TRUE(std::isinf(u.stat));
}

TEST(Sampling, FrameIsOrthonormalAndRoundTrips) {
  Pcg32 rng(4);
  // the poles (the branch on sign(n.z)), the equator, and next to the south pole
  std::vector<Vec3f> normals = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}, normalize(Vec3f(1e-4f, 0, -1))};
  for (int k = 0; k < 1000; ++k) normals.push_back(sample_uniform_sphere(rng.next_float(), rng.next_float()));
  for (const Vec3f& n : normals) {
    const Frame f(n);
    const Vec3d s(f.s), t(f.t), nn(f.n);
    ASSERT_NEAR(length(s), 1.0, 1e-5);
    ASSERT_NEAR(length(t), 1.0, 1e-5);
    ASSERT_NEAR(dot(s, t), 0.0, 1e-5);
    ASSERT_NEAR(dot(s, nn), 0.0, 1e-5);
    ASSERT_NEAR(dot(t, nn), 0.0, 1e-5);
    ASSERT_NEAR(dot(cross(s, t), nn), 1.0, 1e-5) << "right-handed";
    const Vec3f v(0.3f, -0.5f, 0.8f), back = f.to_local(f.to_world(v));
    ASSERT_NEAR(double(length(back - v)), 0.0, 1e-5);
  }
}

TEST(Sampling, Distribution1DPdfAndHistogram) {
  const std::vector<float> w = {1, 0, 3, 2, 0.5f, 0, 0, 4};
  const Distribution1D d(w);
  const double sum = std::accumulate(w.begin(), w.end(), 0.0), mean = sum / double(w.size());
  EXPECT_NEAR(double(d.integral()), mean, 1e-6);
  ASSERT_EQ(d.size(), w.size());
  constexpr int kSub = 8;  // cells within each bin: the sample is uniform inside its bin
  std::vector<double> obs(w.size() * kSub, 0.0), expected(w.size() * kSub, 0.0);
  for (size_t b = 0; b < w.size(); ++b)
    for (int s = 0; s < kSub; ++s) expected[b * kSub + size_t(s)] = double(kN) * double(w[b]) / sum / kSub;
  Pcg32 rng(31);
  for (size_t k = 0; k < kN; ++k) {
    float pdf = 0;
    size_t bin = 0;
    const float x = d.sample(rng.next_float(), pdf, bin);
    ASSERT_GE(x, 0.0f);
    ASSERT_LT(x, 1.0f);
    ASSERT_EQ(bin, size_t(double(x) * double(w.size())));
    ASSERT_NEAR(double(pdf), double(w[bin]) / mean, 1e-6);
    ASSERT_EQ(d.pdf(x), pdf);
    obs[size_t(double(x) * double(w.size() * kSub))] += 1.0;
  }
  const ChiSquare c = chi_square(obs, expected);
  const double thr = chi_square_threshold(c.dof);
  std::printf("[chi2] Distribution1D (8 bins x 8 sub-cells): chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f\n", c.stat,
              c.dof, thr);
  EXPECT_LT(c.stat, thr);
  // all zero → uniform
  const Distribution1D z(std::vector<float>(5, 0.0f));
  for (const float u : {0.0f, 0.3f, 0.99f}) {
    float pdf = 0;
    size_t bin = 0;
    EXPECT_NEAR(double(z.sample(u, pdf, bin)), double(u), 1e-6);
    EXPECT_EQ(pdf, 1.0f);
    EXPECT_EQ(z.pdf(u), 1.0f);
  }
}

// BUG (reported, not fixed here; this test fails today): Distribution1D::sample returns
// x = (float(bin) + du)/n, and float(bin) + du rounds up to bin + 1 when 1 − du is at most half
// an ulp of float(bin) (2^-24 for bin 1, 2^-18 for bin 64). The sample then lies on the upper
// edge of its bin, outside it, and pdf(x) reads the next bin. With weights
// {0, 1, 0, 0} and u = 1 − 2^-24 (Pcg32::next_float's largest value) sample() returns
// x = 0.5 with bin 1 and pdf 4, but pdf(0.5) = 0 and floor(0.5·4) = 2. The sky's sampler
// inherits this (Sky.SamplePdfAgreesWithPdfForEveryU2BelowOneEighth).
TEST(Sampling, Distribution1DSampleStaysInsideItsBin) {
  const Distribution1D d({0, 1, 0, 0});
  float pdf = 0;
  size_t bin = 0;
  const float x = d.sample(0x1.fffffep-1f, pdf, bin);
  EXPECT_EQ(bin, 1u);
  EXPECT_EQ(pdf, 4.0f);
  EXPECT_LT(x, 0.5f) << "x must lie in bin 1 = [0.25, 0.5)";
  EXPECT_EQ(d.pdf(x), pdf) << "pdf() at the sampled x";
}

TEST(Sampling, Distribution2DPdfAndHistogram) {
  constexpr size_t nu = 6, nv = 4;
  std::vector<float> w(nu * nv);
  for (size_t v = 0; v < nv; ++v)
    for (size_t u = 0; u < nu; ++u) w[v * nu + u] = float((u + 2 * v) % 5);  // some zero cells
  w[2 * nu + 0] = w[2 * nu + 1] = w[2 * nu + 2] = w[2 * nu + 3] = w[2 * nu + 4] = w[2 * nu + 5] = 0;  // an empty row
  const Distribution2D d(w, nu, nv);
  const double sum = std::accumulate(w.begin(), w.end(), 0.0), mean = sum / double(nu * nv);
  constexpr int kSub = 3;
  std::vector<double> obs(nu * nv * kSub * kSub, 0.0), expected(obs.size(), 0.0);
  for (size_t v = 0; v < nv * kSub; ++v)
    for (size_t u = 0; u < nu * kSub; ++u)
      expected[v * nu * kSub + u] = double(kN) * double(w[(v / kSub) * nu + u / kSub]) / sum / (kSub * kSub);
  Pcg32 rng(32);
  for (size_t k = 0; k < kN; ++k) {
    float u = 0, v = 0, pdf = 0;
    d.sample(rng.next_float(), rng.next_float(), u, v, pdf);
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    ASSERT_GE(v, 0.0f);
    ASSERT_LT(v, 1.0f);
    const size_t iu = size_t(double(u) * nu), iv = size_t(double(v) * nv);
    ASSERT_NEAR(double(pdf), double(w[iv * nu + iu]) / mean, 1e-5) << "weight over mean weight";
    ASSERT_EQ(d.pdf(u, v), pdf);
    obs[size_t(double(v) * nv * kSub) * nu * kSub + size_t(double(u) * nu * kSub)] += 1.0;
  }
  const ChiSquare c = chi_square(obs, expected);
  const double thr = chi_square_threshold(c.dof);
  std::printf("[chi2] Distribution2D (6x4 bins x 3x3 sub-cells): chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f\n", c.stat,
              c.dof, thr);
  EXPECT_LT(c.stat, thr);
  // ∫ pdf du dv = 1 (midpoint rule on a grid finer than and aligned with the bins: exact)
  double integral = 0;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 60; ++i) integral += double(d.pdf((float(i) + 0.5f) / 60.0f, (float(j) + 0.5f) / 40.0f));
  EXPECT_NEAR(integral / 2400.0, 1.0, 1e-5);
}

}  // namespace
}  // namespace wg::render

namespace wg::render {
namespace {
// The fast logarithm of free-flight sampling against libm over every exponent and a dense
// sweep of mantissas, and the exponential distances it gives (mean 1/σ, variance 1/σ²).
TEST(Sampling, FastLogMatchesLibmAndGivesExponentialDistances) {
  double worst = 0.0;
  for (uint32_t i = 0; i < (1u << 20); ++i) {
    const float x = std::ldexp(1.0f + float(i) * 0x1p-20f, int(i % 60) - 50);
    const double exact = std::log(double(x)), got = double(fast_log(x));
    worst = std::max(worst, std::fabs(got - exact) / std::max(std::fabs(exact), 1e-3));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_EQ(fast_log(1.0f), 0.0f);
  Pcg32 rng(3);
  double sum = 0, sum2 = 0;
  const int n = 1000000;
  const double sigma = 2.5;
  for (int i = 0; i < n; ++i) {
    const double t = sample_exponential(rng.next_float(), float(sigma));
    sum += t;
    sum2 += t * t;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 1.0 / sigma, 4.0 * (1.0 / sigma) / std::sqrt(double(n)));
  EXPECT_NEAR(var, 1.0 / (sigma * sigma), 0.01 / (sigma * sigma));
}
}  // namespace
}  // namespace wg::render
