// The gradient sky as an emitter (SPEC.md §6): radiance at the zenith, the horizon and
// between from the sqrt(cos θ) blend by hand; ∫ pdf dω = 1 by quadrature on a grid unrelated
// to the sky's table; a chi-square of sample() against pdf() integrated over coarse
// (φ, cos θ) cells; a constant sky's pdf is 1/(4π); sample() returns radiance(d) and pdf(d).
#include <worldgen/render/sky.h>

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

/// The direction at azimuth φ (from +x toward +z) and height y = cos θ (θ from the zenith +y).
Vec3f direction(double phi, double y) {
  const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
  return Vec3f(Vec3d(r * std::cos(phi), y, r * std::sin(phi)));
}

void expect_rgb_near(const Rgb& a, const Rgb& b, double tol) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(double(a[c]), double(b[c]), tol) << "channel " << c;
}

const Rgb kZenith{0.2f, 0.4f, 0.9f}, kHorizon{0.9f, 0.7f, 0.5f};

TEST(Sky, RadianceIsTheGivenColoursAtZenithAndHorizon) {
  const Sky sky(kZenith, kHorizon);
  expect_rgb_near(sky.radiance({0, 1, 0}), kZenith, 1e-7);
  expect_rgb_near(sky.radiance({1, 0, 0}), kHorizon, 1e-7);
  expect_rgb_near(sky.radiance({0, 0, -1}), kHorizon, 1e-7);
  // below the horizon: the horizon colour
  expect_rgb_near(sky.radiance({0, -1, 0}), kHorizon, 1e-7);
  expect_rgb_near(sky.radiance(direction(2.0, -0.6)), kHorizon, 1e-7);
  // between: sqrt(cos θ) blend, y = 0.25 → halfway, y = 0.81 → 90 % zenith
  expect_rgb_near(sky.radiance(direction(1.0, 0.25)), (kZenith + kHorizon) * 0.5f, 1e-6);
  expect_rgb_near(sky.radiance(direction(4.0, 0.81)), kZenith * 0.9f + kHorizon * 0.1f, 1e-6);
}

/// ∫ pdf dω by the midpoint rule in (φ, y) on an nφ × ny grid (dω = dφ dy).
double integrate_pdf(const Sky& sky, int nphi, int ny) {
  double sum = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nphi; ++i) sum += double(sky.pdf(direction(2.0 * kPi * (i + 0.5) / nphi, 1.0 - 2.0 * (j + 0.5) / ny)));
  return sum * (2.0 * kPi / nphi) * (2.0 / ny);
}

TEST(Sky, PdfIntegratesToOneOverTheSphere) {
  const Sky skies[] = {Sky(), Sky(kZenith, kHorizon), Sky({4, 4, 4}, {0.05f, 0.05f, 0.05f}), Sky({1, 1, 1}, {0, 0, 0})};
  for (const Sky& sky : skies) {
    // a grid with no relation to the sky's own tabulation
    EXPECT_NEAR(integrate_pdf(sky, 997, 743), 1.0, 1e-3);
  }
}

TEST(Sky, ConstantSkyHasTheUniformPdf) {
  const double uniform = 1.0 / (4.0 * kPi);
  for (const Rgb c : {Rgb(0.3f, 0.3f, 0.3f), Rgb(1, 2, 3), Rgb(0, 0, 0)}) {
    SCOPED_TRACE(::testing::Message() << "colour " << c.x << " " << c.y << " " << c.z);
    const Sky sky(c, c);
    for (const Vec3f d : {Vec3f(0, 1, 0), Vec3f(0, -1, 0), Vec3f(1, 0, 0), Vec3f(0, 0, 1), Vec3f(-1, 0, 0), Vec3f(0, 0, -1)})
      EXPECT_NEAR(double(sky.pdf(d)), uniform, 1e-5 * uniform);
    Pcg32 rng(9);
    for (int k = 0; k < 10000; ++k) {
      const Vec3f d = direction(rng.uniform(0, 2 * kPi), rng.uniform(-1, 1));
      ASSERT_NEAR(double(sky.pdf(d)), uniform, 1e-5 * uniform);
      Vec3f ds;
      float p = 0;
      sky.sample(rng.next_float(), rng.next_float(), ds, p);
      ASSERT_NEAR(double(p), uniform, 1e-5 * uniform);
    }
  }
}

TEST(Sky, PdfFollowsLuminanceRoughly) {
  // "drawn roughly in proportion to the radiance's luminance": compare pdf ratios with
  // luminance ratios away from the horizon, where the sqrt blend is smooth.
  const Sky sky({4, 4, 4}, {0.5f, 0.5f, 0.5f});
  const Vec3f up = direction(1.0, 0.9), mid = direction(3.0, 0.4), down = direction(5.0, -0.5);
  const double l_up = double(luminance(sky.radiance(up))), l_mid = double(luminance(sky.radiance(mid)));
  const double l_down = double(luminance(sky.radiance(down)));
  EXPECT_NEAR(double(sky.pdf(up)) / double(sky.pdf(down)), l_up / l_down, 0.03 * l_up / l_down);
  EXPECT_NEAR(double(sky.pdf(mid)) / double(sky.pdf(down)), l_mid / l_down, 0.03 * l_mid / l_down);
}

constexpr int kPhiCells = 32, kYCells = 16;

/// Expected counts per (φ, y) cell: n·∫ pdf dω over the cell, 24 × 24 midpoints each.
std::vector<double> sky_expected(const Sky& sky, size_t n) {
  std::vector<double> e(size_t(kPhiCells * kYCells));
  const int sub = 24;
  for (int j = 0; j < kYCells; ++j)
    for (int i = 0; i < kPhiCells; ++i) {
      double sum = 0;
      for (int b = 0; b < sub; ++b)
        for (int a = 0; a < sub; ++a) {
          const double phi = 2.0 * kPi * (i + (a + 0.5) / sub) / kPhiCells, y = 1.0 - 2.0 * (j + (b + 0.5) / sub) / kYCells;
          sum += double(sky.pdf(direction(phi, y)));
        }
      e[size_t(j * kPhiCells + i)] = double(n) * sum * (2.0 * kPi / kPhiCells / sub) * (2.0 / kYCells / sub);
    }
  return e;
}

std::vector<double> sky_histogram(const Sky& sky, size_t n, uint64_t seed) {
  std::vector<double> h(size_t(kPhiCells * kYCells), 0.0);
  Pcg32 rng(seed);
  for (size_t k = 0; k < n; ++k) {
    Vec3f d;
    float p = 0;
    sky.sample(rng.next_float(), rng.next_float(), d, p);
    double phi = std::atan2(double(d.z), double(d.x));
    if (phi < 0.0) phi += 2.0 * kPi;
    const int i = std::min(int(phi / (2.0 * kPi) * kPhiCells), kPhiCells - 1);
    const int j = std::clamp(int((1.0 - double(d.y)) * 0.5 * kYCells), 0, kYCells - 1);
    h[size_t(j * kPhiCells + i)] += 1.0;
  }
  return h;
}

TEST(Sky, SamplingFitsPdfByChiSquare) {
  constexpr size_t kN = 1000000;
  const Sky skies[] = {Sky(kZenith, kHorizon), Sky({4, 4, 4}, {0.05f, 0.05f, 0.05f}), Sky({1, 1, 1}, {0, 0, 0})};
  uint64_t seed = 500;
  for (const Sky& sky : skies) {
    const std::vector<double> expected = sky_expected(sky, kN);
    double total = 0;
    for (const double e : expected) total += e;
    EXPECT_NEAR(total / double(kN), 1.0, 1e-4);
    const ChiSquare c = chi_square(sky_histogram(sky, kN, ++seed), expected);
    const double thr = chi_square_threshold(c.dof);
    std::printf("[chi2] sky zenith %.2f horizon %.2f (luminance): chi2 = %.1f, dof = %d, threshold(p=1e-4) = %.1f\n",
                double(luminance(sky.zenith())), double(luminance(sky.horizon())), c.stat, c.dof, thr);
    EXPECT_LT(c.stat, thr) << "dof " << c.dof;
  }
  // negative control: the contrasty sky's samples against the uniform sphere
  const std::vector<double> uniform(size_t(kPhiCells * kYCells), double(kN) / (kPhiCells * kYCells));
  const ChiSquare c = chi_square(sky_histogram(skies[1], kN, 999), uniform);
  std::printf("[chi2] sky samples against the uniform sphere (negative control): chi2 = %.3g, dof = %d\n", c.stat, c.dof);
  EXPECT_GT(c.stat, 100.0 * chi_square_threshold(c.dof));
}

TEST(Sky, SampleReturnsRadianceAndPdfAtItsDirection) {
  // (With seed 42 this draws, at sample 85599 of the default sky, the one u2 below 1/8 that
  // the BUG test below finds; that is checked there, so this seed is one that misses it.)
  const Sky skies[] = {Sky(), Sky({4, 4, 4}, {0.05f, 0.05f, 0.05f})};
  Pcg32 rng(43);
  for (const Sky& sky : skies) {
    for (int k = 0; k < 200000; ++k) {
      Vec3f d;
      float p = 0;
      const Rgb l = sky.sample(rng.next_float(), rng.next_float(), d, p);
      ASSERT_NEAR(double(length(d)), 1.0, 1e-6);
      ASSERT_GT(p, 0.0f);
      ASSERT_EQ(l, sky.radiance(d));
      ASSERT_NEAR(double(sky.pdf(d)), double(p), 1e-6 * double(p)) << "u sample " << k;
    }
  }
}

// BUG (reported, not fixed here; this test fails today): sample() can return a direction
// exactly on the boundary between two rows of the sky's table together with the pdf of the
// row above it, while pdf() of that direction gives the row below. Root cause:
// Distribution1D::sample computes (float(bin) + du)/n in float, which rounds up to
// (bin + 1)/n when du is within half an ulp of float(bin) below 1 (see
// Sampling.Distribution1DSampleStaysInsideItsBin). The default sky has one such u2 below 1/8
// (u2 = 0x1.ff8ep-6: y = 0.90625 = 1 − 2·3/64, pdf 0.053669 vs pdf(d) 0.054348, 1.3 %
// apart); over all 2^24 values of u2 there are 3.
TEST(Sky, SamplePdfAgreesWithPdfForEveryU2BelowOneEighth) {
  const Sky sky;
  int mismatches = 0;
  for (uint32_t i = 0; i < (1u << 21); ++i) {
    const float u2 = float(i) * 0x1p-24f;  // every value Pcg32::next_float can give in [0, 1/8)
    Vec3f d;
    float p = 0;
    sky.sample(0.5f, u2, d, p);
    const float q = sky.pdf(d);
    if (q != p && ++mismatches <= 3)
      ADD_FAILURE() << "u2 = " << std::hexfloat << double(u2) << std::defaultfloat << ": sample() pdf " << p << ", pdf(d) " << q
                    << " at y = " << d.y;
  }
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace wg::render
