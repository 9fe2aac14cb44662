// SPEC.md §2–§3: turbulence, fBm and the Musgrave functions equal their defining sums at
// chosen points; the limiting-factor table is validated; bounds hold; vector noise components
// are decorrelated.
#include <worldgen/noise/fractal.h>

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include <worldgen/core/param_error.h>

namespace wg::noise {
namespace {

const Vec3f kPoints[] = {{0.37f, 1.91f, -2.23f}, {10.5f, 3.25f, 7.75f}, {-4.1f, 0.3f, 12.9f}, {101.7f, -33.3f, 5.05f}};

TEST(Fractal, TurbulenceEqualsDefiningSum) {
  const Perlin n(9);
  for (const Vec3f& p : kPoints) {
    double expected = 0;
    for (int i = 0; i < 5; ++i) {
      const float s = float(1 << i);
      expected += std::fabs(double(n.noise3(p.x * s, p.y * s, p.z * s))) / double(s);
    }
    EXPECT_NEAR(turbulence(n, p, 5), expected, 1e-6);
  }
}

TEST(Fractal, FbmEqualsDefiningSumWithDefaultWeights) {
  FractalParams fp{.kind = FractalKind::Fbm, .octaves = 6, .lacunarity = 2.17, .H = 0.8, .frequency = 0.5};
  const Fractal f(fp, 21);
  for (const Vec3f& p : kPoints) {
    double expected = 0;
    for (int i = 0; i < 6; ++i) {
      const double w = std::pow(2.17, -0.8 * i), s = 0.5 * std::pow(2.17, i);
      expected += w * f.perlin().noise3(double(p.x) * s, double(p.y) * s, double(p.z) * s);
    }
    EXPECT_NEAR(f.eval3(p), expected, 2e-5);
  }
}

TEST(Fractal, FbmUsesTheLimitingFactorTable) {
  // the paper's increasing table: a user may pass it
  FractalParams fp{.kind = FractalKind::Fbm, .octaves = 4, .lacunarity = 2.0, .weights = {0.1, 0.4, 0.7, 1.0}};
  const Fractal f(fp, 3);
  for (const Vec3f& p : kPoints) {
    double expected = 0;
    for (int i = 0; i < 4; ++i) {
      const double s = std::pow(2.0, i);
      expected += fp.weights[size_t(i)] * f.perlin().noise3(double(p.x) * s, double(p.y) * s, double(p.z) * s);
    }
    EXPECT_NEAR(f.eval3(p), expected, 2e-5);
  }
}

TEST(Fractal, WeightsOutsideUnitIntervalRejected) {
  for (double bad : {-0.01, 1.5, std::nan("")}) {
    FractalParams fp{.octaves = 3, .weights = {0.5, bad, 0.2}};
    try {
      Fractal f(fp, 0);
      FAIL() << "accepted weight " << bad;
    } catch (const ParamError& e) {
      EXPECT_EQ(e.field(), "weights[1]");
      EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
    }
  }
  FractalParams wrong_count{.octaves = 3, .weights = {0.5, 0.2}};
  EXPECT_THROW(Fractal(wrong_count, 0), ParamError);
  FractalParams octaves{.octaves = 0};
  EXPECT_THROW(Fractal(octaves, 0), ParamError);
}

// SPEC §3's loop, written out independently in double precision.
double hybrid_reference(const Perlin& n, double x, double y, double H, double lac, int oct, double offset, double g) {
  double signal = (n.noise2(x, y) + offset + g) * 1.0;
  double result = signal, weight = signal;
  for (int i = 1; i < oct; ++i) {
    x *= lac;
    y *= lac;
    weight = std::min(weight, 1.0);
    signal = (n.noise2(x, y) + offset + g) * std::pow(lac, -H * i);
    result += weight * signal;
    weight *= signal;
  }
  return result;
}

TEST(Fractal, HybridMultifractalIsSpecLoopWithSteepness) {
  FractalParams fp{.kind = FractalKind::HybridMultifractal, .octaves = 6, .lacunarity = 2.0, .H = 0.25, .offset = 0.7};
  const Fractal f(fp, 17);
  for (const Vec3f& p : kPoints)
    for (double g : {0.0, 0.3, 0.9}) {
      const double ref = hybrid_reference(f.perlin(), p.x, p.z, 0.25, 2.0, 6, 0.7, g);
      EXPECT_NEAR(f.eval2(p.x, p.z, float(g)), ref, 1e-4 * std::max(1.0, std::fabs(ref)));
    }
  // g = 0 is Musgrave's hybrid multifractal; g > 0 raises it (steep ground gets more detail)
  double lifted = 0;
  for (const Vec3f& p : kPoints) lifted += double(f.eval2(p.x, p.z, 0.5f) - f.eval2(p.x, p.z, 0.0f));
  EXPECT_GT(lifted, 0.0);
}

TEST(Fractal, OtherMusgraveFunctionsAtPoints) {
  const Perlin ref(4);
  for (const Vec3f& p : kPoints) {
    const double x = p.x, y = p.y, z = p.z;
    const auto nz = [&](double s) { return ref.noise3(x * s, y * s, z * s); };
    {  // ridged: signal = (offset − |n|)², weight = clamp(signal·gain, 0, 1)
      FractalParams fp{.kind = FractalKind::RidgedMultifractal, .octaves = 4, .lacunarity = 2.0, .H = 1.0, .offset = 1.0, .gain = 2.0};
      double s = 1.0 - std::fabs(nz(1)), result;
      s *= s;
      result = s;
      for (int i = 1; i < 4; ++i) {
        const double w = std::clamp(s * 2.0, 0.0, 1.0);
        s = 1.0 - std::fabs(nz(std::pow(2.0, i)));
        s = s * s * w;
        result += s * std::pow(2.0, -1.0 * i);
      }
      EXPECT_NEAR(Fractal(fp, 4).eval3(p), result, 1e-4);
    }
    {  // heterogeneous terrain
      FractalParams fp{.kind = FractalKind::HeteroTerrain, .octaves = 4, .lacunarity = 2.0, .H = 0.9, .offset = 0.8};
      double v = 0.8 + nz(1);
      for (int i = 1; i < 4; ++i) v += (nz(std::pow(2.0, i)) + 0.8) * std::pow(2.0, -0.9 * i) * v;
      EXPECT_NEAR(Fractal(fp, 4).eval3(p), v, 1e-4);
    }
    {  // multifractal
      FractalParams fp{.kind = FractalKind::Multifractal, .octaves = 4, .lacunarity = 2.0, .H = 0.5, .offset = 1.0};
      double v = 1.0;
      for (int i = 0; i < 4; ++i) v *= (nz(std::pow(2.0, i)) + 1.0) * std::pow(2.0, -0.5 * i);
      EXPECT_NEAR(Fractal(fp, 4).eval3(p), v, 1e-4);
    }
  }
}

TEST(Fractal, BoundContainsEveryValue) {
  for (auto kind : {FractalKind::Fbm, FractalKind::Multifractal, FractalKind::HybridMultifractal,
                    FractalKind::RidgedMultifractal, FractalKind::HeteroTerrain}) {
    FractalParams fp{.kind = kind, .octaves = 6, .lacunarity = 2.0, .H = 0.5, .offset = 0.7};
    const Fractal f(fp, 8);
    const Interval b = fractal_bound(fp, f.weights(), {0.0, 1.0}, kNoiseBound);
    for (int i = 0; i < 20000; ++i) {
      const float x = 0.731f * i, y = 0.377f * i;
      const float v = f.eval2(x, y, float(i % 7) / 6.0f);
      ASSERT_GE(v, b.lo) << fractal_kind_name(kind);
      ASSERT_LE(v, b.hi) << fractal_kind_name(kind);
    }
  }
}

TEST(Fractal, VectorNoiseComponentsDecorrelated) {
  const Perlin n(2);
  double sxy = 0, sxz = 0, sxx = 0, syy = 0, szz = 0;
  constexpr int N = 100000;
  for (int i = 0; i < N; ++i) {
    const Vec3f v = vector_noise(n, {0.173f * i, 0.0917f * i + 1.0f, 0.0511f * i});
    sxy += double(v.x) * double(v.y);
    sxz += double(v.x) * double(v.z);
    sxx += double(v.x) * double(v.x);
    syy += double(v.y) * double(v.y);
    szz += double(v.z) * double(v.z);
  }
  EXPECT_LT(std::fabs(sxy / std::sqrt(sxx * syy)), 0.05);
  EXPECT_LT(std::fabs(sxz / std::sqrt(sxx * szz)), 0.05);
}

TEST(Fractal, DeterministicPerSeed) {
  FractalParams fp{.kind = FractalKind::HybridMultifractal};
  const Fractal a(fp, 99), b(fp, 99), c(fp, 100);
  for (const Vec3f& p : kPoints) {
    EXPECT_EQ(a.eval3(p), b.eval3(p));
    EXPECT_NE(a.eval3(p), c.eval3(p));
  }
}

}  // namespace
}  // namespace wg::noise

namespace wg::noise {
namespace {

TEST(Fractal, BatchedEvaluationEqualsScalarForEveryKind) {
  constexpr size_t N = 777;
  std::vector<float> x(N), y(N), z(N), g(N), out(N);
  for (size_t i = 0; i < N; ++i) {
    x[i] = 0.913f * float(i) - 200.0f;
    y[i] = 0.377f * float(i);
    z[i] = -0.271f * float(i) + 9.0f;
    g[i] = float(i % 11) / 10.0f;
  }
  for (auto kind : {FractalKind::Fbm, FractalKind::Multifractal, FractalKind::HybridMultifractal,
                    FractalKind::RidgedMultifractal, FractalKind::HeteroTerrain}) {
    const Fractal f({.kind = kind, .octaves = 7, .lacunarity = 1.9, .H = 0.6, .offset = 0.8, .frequency = 0.11}, 5);
    f.eval3(x.data(), y.data(), z.data(), g.data(), out.data(), N);
    for (size_t i = 0; i < N; ++i) {
      const float ref = f.eval3({x[i], y[i], z[i]}, g[i]);
      ASSERT_NEAR(out[i], ref, 1e-4f * std::max(1.0f, std::fabs(ref))) << fractal_kind_name(kind) << " 3D at " << i;
    }
    f.eval2(x.data(), z.data(), g.data(), out.data(), N);
    for (size_t i = 0; i < N; ++i) {
      const float ref = f.eval2(x[i], z[i], g[i]);
      ASSERT_NEAR(out[i], ref, 1e-4f * std::max(1.0f, std::fabs(ref))) << fractal_kind_name(kind) << " 2D at " << i;
    }
  }
}

}  // namespace
}  // namespace wg::noise

namespace wg::noise {
namespace {

// A fractal over a uniform grid equals the point-wise batched fractal at the same points:
// every octave's rows (per-cell table on the low octaves, batched on the high ones).
TEST(Fractal, GridEqualsPointwise) {
  for (FractalKind kind : {FractalKind::Fbm, FractalKind::RidgedMultifractal, FractalKind::HybridMultifractal}) {
    FractalParams p;
    p.kind = kind;
    p.octaves = 6;
    p.frequency = 0.03;
    const Fractal f(p, 5);
    constexpr int nx = 45, ny = 3, nz = 2;
    const Vec3f p0(-20.0f, 3.0f, 11.0f), step(1.0f, 1.0f, 1.0f);
    std::vector<float> grid(size_t(nx) * ny * nz), x, y, z, pts;
    f.grid3(p0, step, nx, ny, nz, grid.data());
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) x.push_back(p0.x + float(i)), y.push_back(p0.y + float(j)), z.push_back(p0.z + float(k));
    pts.resize(x.size());
    f.eval3(x.data(), y.data(), z.data(), nullptr, pts.data(), x.size());
    for (size_t n = 0; n < pts.size(); ++n) ASSERT_NEAR(grid[n], pts[n], 2e-5) << fractal_kind_name(kind) << " " << n;
  }
}

}  // namespace
}  // namespace wg::noise
