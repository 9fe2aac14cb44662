// SPEC.md §3: steepness coefficient, centred detail, the anti-aliasing claim measured, rules.
#include <worldgen/model/terrain.h>

#include <cmath>
#include <complex>
#include <cstdio>

#include <gtest/gtest.h>

#include <worldgen/core/param_error.h>
#include <worldgen/model/test_maps.h>

namespace wg::model {
namespace {

TerrainParams params_for(const HeightMap& m, double texel, double amplitude) {
  TerrainParams p;
  p.box = {{0.0, 0.0, 0.0}, {m.width * texel, 400.0, m.height * texel}};
  p.amplitude = amplitude;
  p.seed = 1234;
  return p;
}

TEST(Terrain, TexelHeightsFollowScaleAndDatum) {
  HeightMap m = testing::smooth_map(8, 8);
  TerrainParams p = params_for(m, 10.0, 0.0);
  p.box.lo.y = 100.0;
  p.height_scale = 2.0;
  p.datum = 5.0;
  const Terrain t(m, p);
  EXPECT_DOUBLE_EQ(t.texel_height(3, 4), 100.0 + 2.0 * (double(m.at(3, 4)) - 5.0));
  // bilinear between texel centres: the centre of texel (3, 4) is at ((3.5)·10, (4.5)·10)
  EXPECT_NEAR(t.map_height(35.0, 45.0), t.texel_height(3, 4), 1e-9);
  EXPECT_NEAR(t.map_height(40.0, 45.0), 0.5 * (t.texel_height(3, 4) + t.texel_height(4, 4)), 1e-9);
}

TEST(Terrain, SteepnessIsOneMinusNyOverN) {
  // unit texel spacing: N = (2·Dx, −4, 2·Dy) exactly as SPEC §3 writes it
  HeightMap m;
  m.width = m.height = 3;
  m.metres = true;
  m.texels = {0, 0, 0, 1, 2, 4, 3, 3, 3};  // rows along +z
  TerrainParams p;
  p.box = {{0, 0, 0}, {3, 10, 3}};
  p.datum = 0.0;
  p.gradient_weight = 1.0;
  const Terrain t(m, p);
  const double dx = 4.0 - 1.0, dy = 3.0 - 0.0;  // h[i+1,j] − h[i−1,j], h[i,j+1] − h[i,j−1] at (1, 1)
  const double nx = 2 * dx, ny = -4, nz = 2 * dy;
  const double g = 1.0 - std::fabs(ny) / std::sqrt(nx * nx + ny * ny + nz * nz);
  EXPECT_NEAR(t.steepness(1.5, 1.5), g, 1e-6);
  EXPECT_NEAR(t.slope_degrees(1.5, 1.5), degrees(std::acos(1.0 - g)), 1e-4);
  // flat ground: g = 0
  HeightMap flat = testing::cliff_map(8, 4, 0.0);
  EXPECT_EQ(Terrain(flat, params_for(flat, 1.0, 0.0)).steepness(2.0, 2.0), 0.0);
}

TEST(Terrain, DetailIsCentred) {
  HeightMap m = testing::cliff_map(64, 64, 0.0);
  const Terrain t(m, params_for(m, 10.0, 3.0));
  double sum = 0, sum2 = 0;
  int n = 0;
  for (double x = 5; x < 640; x += 1.7)
    for (double z = 5; z < 640; z += 9.3, ++n) {
      const double d = t.height(x, z) - t.map_height(x, z);
      sum += d;
      sum2 += d * d;
    }
  const double mean = sum / n, rms = std::sqrt(sum2 / n);
  EXPECT_LT(std::fabs(mean), 0.15 * 3.0) << "the detail must not lift or sink the ground";
  EXPECT_NEAR(rms, 3.0, 0.6) << "amplitude is the RMS relief on flat ground";
}

// The paper's anti-aliasing claim, measured: box-filtered back to the map's texels the
// detailed terrain reproduces the map, while its spectrum above the map's Nyquist frequency
// (0.5 cycles per texel) carries real energy, unlike the bilinear map itself.
TEST(Terrain, DetailKeepsTheMapAtItsResolutionAndAddsHighFrequencies) {
  const HeightMap m = testing::smooth_map(48, 48, 60.0);
  constexpr double kTexel = 10.0, kAmp = 2.0;
  const Terrain t(m, params_for(m, kTexel, kAmp));
  constexpr int kSub = 16;  // samples per texel and axis

  // box filter over interior texel footprints
  double err2 = 0;
  int cells = 0;
  for (int j = 4; j < 44; ++j)
    for (int i = 4; i < 44; ++i, ++cells) {
      double sh = 0, sm = 0;
      for (int b = 0; b < kSub; ++b)
        for (int a = 0; a < kSub; ++a) {
          const double x = (i + (a + 0.5) / kSub) * kTexel, z = (j + (b + 0.5) / kSub) * kTexel;
          sh += t.height(x, z);
          sm += t.map_height(x, z);
        }
      const double e = (sh - sm) / (kSub * kSub);
      err2 += e * e;
    }
  const double box_rms = std::sqrt(err2 / cells);
  EXPECT_LT(box_rms, 0.3 * kAmp) << "box-filtered detail RMS " << box_rms << " m";

  // spectrum along x rows: fraction of power above the map's Nyquist frequency
  constexpr int kN = 512;  // 32 texels × 16
  double high_detail = 0, total_detail = 0, high_map = 0;
  for (int row = 0; row < 8; ++row) {
    const double z = (8 + 4 * row + 0.37) * kTexel;
    std::vector<double> d(kN), h(kN);
    for (int s = 0; s < kN; ++s) {
      const double x = 8 * kTexel + (s + 0.5) * kTexel / kSub;
      h[size_t(s)] = t.map_height(x, z);
      d[size_t(s)] = t.height(x, z) - h[size_t(s)];
    }
    // remove each signal's linear trend before the DFT (no leakage from the slope)
    for (auto* v : {&d, &h}) {
      const double a = (*v)[0], b = (*v)[kN - 1];
      for (int s = 0; s < kN; ++s) (*v)[size_t(s)] -= a + (b - a) * s / (kN - 1);
    }
    for (int k = 1; k < kN / 2; ++k) {
      std::complex<double> cd = 0, ch = 0;
      for (int s = 0; s < kN; ++s) {
        const auto e = std::polar(1.0, -2.0 * kPi * k * s / kN);
        cd += d[size_t(s)] * e;
        ch += h[size_t(s)] * e;
      }
      const double cycles_per_texel = double(k) * kSub / kN;
      total_detail += std::norm(cd);
      if (cycles_per_texel > 0.5) {
        high_detail += std::norm(cd);
        high_map += std::norm(ch);
      }
    }
  }
  std::printf("anti-aliasing: box-filtered detail RMS %.3f m (amplitude %.1f m), %.1f %% of the detail's power above "
              "the map's Nyquist frequency, %.0f× the bilinear map's power there\n",
              box_rms, kAmp, 100.0 * high_detail / total_detail, high_detail / std::max(high_map, 1e-30));
  EXPECT_GT(high_detail, 0.3 * total_detail) << "detail energy above the map's Nyquist frequency";
  EXPECT_GT(high_detail, 20.0 * high_map) << "the bilinear map alone has little energy there";
}

TEST(Terrain, RulesPickRockOnTheSteepestTexels) {
  HeightMap m = testing::cliff_map(32, 8, 12.0);  // 12 m per 10 m texel on the right: 50°
  TerrainParams p = params_for(m, 10.0, 0.0);
  p.box.hi.y = 1000;
  p.rules = {MaterialRule{.type = ElementType::Rock, .material = 2, .slope_min = 35.0, .slope_max = 90.0}};
  p.fallback = {.type = ElementType::Vegetation, .material = 1};
  const Terrain t(m, p);
  const double steep = t.slope_degrees(250.0, 40.0), flat = t.slope_degrees(50.0, 40.0);
  EXPECT_NEAR(steep, degrees(std::atan(1.2)), 0.5);
  EXPECT_NEAR(flat, 0.0, 1e-9);
  EXPECT_EQ(t.rule_at(t.height(250.0, 40.0), steep).type, ElementType::Rock);
  EXPECT_EQ(t.rule_at(t.height(50.0, 40.0), flat).type, ElementType::Vegetation);
}

TEST(Terrain, BadParametersNameTheField) {
  HeightMap m = testing::smooth_map(8, 8);
  TerrainParams p = params_for(m, 10.0, 0.0);
  p.detail.weights = {0.5, 0.5, 2.0, 0.5, 0.5, 0.5};
  try {
    Terrain t(m, p);
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.field(), "detail.weights[2]");
  }
  p.detail.weights.clear();
  p.rules = {MaterialRule{.slope_min = 50, .slope_max = 10}};
  EXPECT_THROW(Terrain(m, p), ParamError);
}

TEST(Terrain, MeshFollowsTheSurface) {
  HeightMap m = testing::smooth_map(16, 16);
  const Terrain t(m, params_for(m, 10.0, 1.0));
  const TriangleMesh mesh = t.mesh(5.0);
  ASSERT_EQ(mesh.positions.size(), size_t(33 * 33));
  EXPECT_EQ(mesh.indices.size(), size_t(32 * 32 * 6));
  for (size_t i = 0; i < mesh.positions.size(); i += 37) {
    const Vec3f p = mesh.positions[i];
    EXPECT_NEAR(p.y, t.height(p.x, p.z), 1e-3);
    EXPECT_GT(mesh.normals[i].y, 0.0f);
  }
  // triangles face up
  for (size_t f = 0; f < mesh.indices.size(); f += 3 * 101) {
    const Vec3f a = mesh.positions[mesh.indices[f]], b = mesh.positions[mesh.indices[f + 1]], c = mesh.positions[mesh.indices[f + 2]];
    EXPECT_GT(cross(b - a, c - a).y, 0.0f);
  }
}

}  // namespace
}  // namespace wg::model
