// SPEC.md §2: improved Perlin noise — reference vectors, lattice zeros, range, moments,
// continuity, determinism per seed, branch-free gradients equal to Perlin's grad().
#include <worldgen/noise/perlin.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace wg::noise {
namespace {

// Perlin's grad() as printed in "Improving Noise" (2002).
double reference_grad(int hash, double x, double y, double z) {
  const int h = hash & 15;
  const double u = h < 8 ? x : y, v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
  return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
}

TEST(Perlin, GradientTableEqualsPerlinsGrad) {
  const double pts[3][3] = {{0.3, -0.7, 0.11}, {1.0, 2.0, 3.0}, {-0.25, 0.5, 0.875}};
  for (int h = 0; h < 256; ++h)
    for (const auto& p : pts)
      EXPECT_EQ(detail::grad3(unsigned(h), p[0], p[1], p[2]), reference_grad(h, p[0], p[1], p[2])) << "h = " << h;
}

TEST(Perlin, ReferenceVectorsSeedZeroDouble) {
  const Perlin n(0);
  EXPECT_NEAR(n.noise3(3.14, 42.0, 7.0), 0.136919958784, 1e-12);
  EXPECT_NEAR(n.noise3(0.5, 0.25, 0.125), -0.083585768938, 1e-12);
  EXPECT_NEAR(n.noise3(1.3, 2.7, -0.4), -0.110223782469, 1e-12);
}

TEST(Perlin, ReferenceVectorsSeedZeroFloat) {
  const Perlin n(0);
  EXPECT_NEAR(n.noise3(3.14f, 42.0f, 7.0f), 0.136919958784, 2e-6);
  EXPECT_NEAR(n.noise3(0.5f, 0.25f, 0.125f), -0.083585768938, 2e-6);
  EXPECT_NEAR(n.noise3(1.3f, 2.7f, -0.4f), -0.110223782469, 2e-6);
  // the batched entry point gives the scalar results
  const float x[3] = {3.14f, 0.5f, 1.3f}, y[3] = {42.0f, 0.25f, 2.7f}, z[3] = {7.0f, 0.125f, -0.4f};
  float out[3];
  n.noise3(x, y, z, out, 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(out[i], n.noise3(x[i], y[i], z[i]));
}

TEST(Perlin, ZeroAtLatticePoints) {
  for (uint64_t seed : {0ull, 1ull, 977ull}) {
    const Perlin n(seed);
    for (int x = -20; x <= 20; x += 3)
      for (int y = -20; y <= 20; y += 5)
        for (int z = -20; z <= 20; z += 7) {
          EXPECT_EQ(n.noise3(float(x), float(y), float(z)), 0.0f);
          EXPECT_EQ(n.noise2(float(x), float(z)), 0.0f);
        }
  }
}

TEST(Perlin, DeterministicPerSeedAndSeedsDiffer) {
  const Perlin a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const float x = 0.37f * i, y = 0.11f * i + 0.5f, z = -0.23f * i;
    EXPECT_EQ(a.noise3(x, y, z), b.noise3(x, y, z));
    differ += a.noise3(x, y, z) != c.noise3(x, y, z);
  }
  EXPECT_GT(differ, 950);
}

// Range, mean and variance over 10^6 samples. For improved Perlin 3D the variance of a sample
// at a uniformly random position is about 0.0625 (σ ≈ 0.25); we allow [0.04, 0.09].
TEST(Perlin, RangeMeanVariance) {
  for (uint64_t seed : {0ull, 5ull}) {
    const Perlin n(seed);
    double s = 0, s2 = 0, lo = 1, hi = -1;
    uint32_t state = 12345;
    const auto rnd = [&] { state = state * 1664525u + 1013904223u; return float(state >> 8) * 0x1p-24f; };
    constexpr int N = 1000000;
    for (int i = 0; i < N; ++i) {
      const double v = n.noise3(rnd() * 256.0f, rnd() * 256.0f, rnd() * 256.0f);
      s += v;
      s2 += v * v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    const double mean = s / N, var = s2 / N - mean * mean;
    EXPECT_LT(std::fabs(mean), 0.003) << "mean";  // standard error ≈ 0.00025; lattice correlation widens it
    EXPECT_GT(var, 0.04);
    EXPECT_LT(var, 0.09);
    EXPECT_GE(lo, -1.1);
    EXPECT_LE(hi, 1.1);
    EXPECT_LT(lo, -0.6);  // it does reach far from zero
    EXPECT_GT(hi, 0.6);
  }
}

// Lipschitz continuity: |∇noise| ≤ about 2.3 for improved Perlin, so nearby points differ little.
TEST(Perlin, ContinuityBoundedDifference) {
  const Perlin n(3);
  constexpr double h = 1e-3;
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = 0.0173 * i, y = 0.0311 * i + 0.3, z = 0.0071 * i - 4.0;
    worst = std::max(worst, std::fabs(n.noise3(x + h, y - h, z + h) - n.noise3(x, y, z)));
  }
  EXPECT_LT(worst, 4.0 * h * std::sqrt(3.0));
  EXPECT_GT(worst, 0.1 * h);  // and it is not constant
}

TEST(Perlin, TwoDRangeAndMean) {
  const Perlin n(11);
  double s = 0, s2 = 0, lo = 1, hi = -1;
  constexpr int N = 400000;
  for (int i = 0; i < N; ++i) {
    const double v = n.noise2(0.618034 * i, 0.381966 * i * 0.7 + 0.1);
    s += v;
    s2 += v * v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_LT(std::fabs(s / N), 0.01);
  EXPECT_GT(s2 / N, 0.03);
  EXPECT_GE(lo, -1.5);
  EXPECT_LE(hi, 1.5);
}

}  // namespace
}  // namespace wg::noise

namespace wg::noise {
namespace {

// The SIMD batch is the scalar algorithm lane by lane: equal up to FMA contraction.
TEST(Perlin, BatchedSimdEqualsScalar) {
  for (uint64_t seed : {0ull, 7ull}) {
    const Perlin n(seed);
    constexpr size_t N = 10007;  // not a multiple of the lane count: the scalar tail runs too
    std::vector<float> x(N), y(N), z(N), out3(N), out2(N);
    uint32_t s = 99;
    const auto rnd = [&] { s = s * 1664525u + 1013904223u; return (float(s >> 8) * 0x1p-24f - 0.5f) * 600.0f; };
    for (size_t i = 0; i < N; ++i) x[i] = rnd(), y[i] = rnd(), z[i] = rnd();
    n.noise3(x.data(), y.data(), z.data(), out3.data(), N);
    n.noise2(x.data(), z.data(), out2.data(), N);
    for (size_t i = 0; i < N; ++i) {
      ASSERT_NEAR(out3[i], n.noise3(x[i], y[i], z[i]), 2e-6f) << i;
      ASSERT_NEAR(out2[i], n.noise2(x[i], z[i]), 2e-6f) << i;
    }
  }
}

}  // namespace
}  // namespace wg::noise

namespace wg::noise {
namespace {

// Every batch length from 1 to past two of the widest vectors (AVX-512: 16 lanes): the
// vector body, the scalar tail and the masked row tail all run. Against the double-precision
// scalar noise at the same float coordinates.
TEST(Perlin, BatchesOfEveryTailLength) {
  const Perlin n(3);
  for (size_t len = 1; len <= 40; ++len) {
    std::vector<float> x(len), y(len), z(len), out(len);
    for (size_t i = 0; i < len; ++i) x[i] = -7.3f + 0.37f * float(i), y[i] = 2.1f - 0.11f * float(i), z[i] = 0.5f * float(i * i % 13);
    n.noise3(x.data(), y.data(), z.data(), out.data(), len);
    for (size_t i = 0; i < len; ++i) ASSERT_NEAR(out[i], n.noise3(double(x[i]), double(y[i]), double(z[i])), 2e-6) << len << " " << i;
  }
}

// Rows of a uniform grid (the per-cell table for steps below a quarter cell, the batched
// path above), negative and positive starts, every length up to 40: the noise at
// x0 + i·dx as the kernel computes it (one fused multiply-add), against double precision.
TEST(Perlin, GridRowsEqualTheNoise) {
  for (uint64_t seed : {0ull, 11ull}) {
    const Perlin n(seed);
    for (float dx : {0.001f, 0.03f, 0.2f, -0.07f, 0.3f, 1.7f})
      for (float x0 : {-300.25f, -0.5f, 0.0f, 17.75f})
        for (size_t len : {1, 2, 7, 15, 16, 17, 31, 33, 40, 1000}) {
          std::vector<float> out(len);
          const float y = 3.3f * x0 + 0.41f, z = -1.9f + 0.013f * float(len);
          n.noise3_row(x0, dx, y, z, out.data(), len);
          for (size_t i = 0; i < len; ++i) {
            const double x = double(std::fma(float(i), dx, x0));
            ASSERT_NEAR(out[i], n.noise3(x, double(y), double(z)), 2e-6) << "dx " << dx << " x0 " << x0 << " len " << len << " i " << i;
          }
        }
  }
}

TEST(Perlin, GridEqualsTheNoiseAndSpecVector) {
  const Perlin n(0);
  constexpr int nx = 37, ny = 5, nz = 4;
  const Vec3f p0(3.14f, 42.0f, 7.0f), step(0.03f, 0.5f, 0.25f);
  std::vector<float> out(size_t(nx) * ny * nz);
  n.noise3_grid(p0, step, nx, ny, nz, out.data());
  EXPECT_NEAR(out[0], 0.136919958784, 2e-6) << "SPEC §2's vector at the grid's first point";
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = std::fma(float(i), step.x, p0.x), y = std::fma(float(j), step.y, p0.y), z = std::fma(float(k), step.z, p0.z);
        ASSERT_NEAR(out[(size_t(k) * ny + size_t(j)) * nx + size_t(i)], n.noise3(x, y, z), 2e-6);
      }
}

// The dispatch honours WG_SIMD (ctest runs these tests with avx2 and with avx512 too).
TEST(Perlin, SimdTargetIsTheOneAsked) {
  const std::string target = simd_target();
  const char* env = std::getenv("WG_SIMD");
  const std::string want = env ? env : "";
  if (want == "avx2") EXPECT_EQ(target, "AVX2");
  else if (want == "avx512" && __builtin_cpu_supports("avx512f")) EXPECT_EQ(target, "AVX3");
  else if (__builtin_cpu_supports("avx512f")) EXPECT_TRUE(target == "AVX3" || target == "AVX3_DL") << target;
  else EXPECT_FALSE(target.empty());
  std::printf("[ simd ] %s\n", target.c_str());
}

}  // namespace
}  // namespace wg::noise
