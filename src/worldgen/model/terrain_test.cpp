// SPEC.md §3: steepness coefficient, centred detail, the anti-aliasing claim measured, rules,
// the voxel density's iso-surface on slopes.
#include <worldgen/model/terrain.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>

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

// --- the voxel density's iso-surface --------------------------------------------------

// Voxel densities over blocks × 8 voxels from `first`, value (a, b, c) at first + (a, b, c)·voxel,
// either from Terrain::sample_block or from a rule of (H at the column, voxel centre y).
struct DenseField {
  Vec3d first;
  double voxel = 1;
  Vec3i n;
  std::vector<double> d;
  double at(int a, int b, int c) const { return d[(size_t(a) * size_t(n.y) + size_t(b)) * size_t(n.z) + size_t(c)]; }
  double& at(int a, int b, int c) { return d[(size_t(a) * size_t(n.y) + size_t(b)) * size_t(n.z) + size_t(c)]; }
  /// trilinear between voxel centres, p in voxels from the first centre, inside [0, n − 1]
  double trilinear(const Vec3d& p) const {
    const auto cell = [](double x, int n_, int& i) { i = std::clamp(int(std::floor(x)), 0, n_ - 2); return x - i; };
    int i, j, k;
    const double fx = cell(p.x, n.x, i), fy = cell(p.y, n.y, j), fz = cell(p.z, n.z, k);
    double r = 0;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 2; ++c)
          r += (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (c ? fz : 1 - fz) * at(i + a, j + b, k + c);
    return r;
  }
  /// The 0.5 crossings along the lattice axis `axis` through p (its `axis` coordinate ignored):
  /// the trilinear field is linear between consecutive voxel centres along such a line.
  std::vector<double> crossings(int axis, Vec3d p) const {
    std::vector<double> out;
    const int len = axis == 0 ? n.x : axis == 1 ? n.y : n.z;
    double prev = 0;
    for (int s = 0; s < len; ++s) {
      (axis == 0 ? p.x : axis == 1 ? p.y : p.z) = s;
      const double f = trilinear(p);
      if (s > 0 && (prev - 0.5) * (f - 0.5) <= 0 && prev != f) {
        const double x = s - 1 + (prev - 0.5) / (prev - f);
        if (out.empty() || x != out.back()) out.push_back(x);  // one crossing at a centre at 0.5
      }
      prev = f;
    }
    return out;
  }
};

DenseField sampled_field(const Terrain& t, const Vec3d& first, double voxel, const Vec3i& blocks) {
  DenseField f{first, voxel, blocks * kBlockDim, {}};
  f.d.resize(size_t(f.n.x) * size_t(f.n.y) * size_t(f.n.z));
  VoxelSample s[kBlockVoxels];
  for (int bx = 0; bx < blocks.x; ++bx)
    for (int by = 0; by < blocks.y; ++by)
      for (int bz = 0; bz < blocks.z; ++bz) {
        t.sample_block({first + Vec3d(bx, by, bz) * (kBlockDim * voxel), voxel}, s);
        for (int i = 0; i < kBlockDim; ++i)
          for (int j = 0; j < kBlockDim; ++j)
            for (int k = 0; k < kBlockDim; ++k)
              f.at(bx * kBlockDim + i, by * kBlockDim + j, bz * kBlockDim + k) = s[block_index(i, j, k)].density;
      }
  return f;
}

// The rule this change replaced: vertical coverage clamp((H − y_bottom)/voxel, 0, 1).
DenseField vertical_coverage_field(const Terrain& t, const Vec3d& first, double voxel, const Vec3i& blocks) {
  DenseField f{first, voxel, blocks * kBlockDim, {}};
  f.d.resize(size_t(f.n.x) * size_t(f.n.y) * size_t(f.n.z));
  for (int a = 0; a < f.n.x; ++a)
    for (int c = 0; c < f.n.z; ++c) {
      const double h = t.height(first.x + a * voxel, first.z + c * voxel);
      for (int b = 0; b < f.n.y; ++b) f.at(a, b, c) = std::clamp((h - (first.y + b * voxel - 0.5 * voxel)) / voxel, 0.0, 1.0);
    }
  return f;
}

struct IsoError {
  double vertical = 0, horizontal = 0;  // largest distance to the plane, voxels
  int crossings = 0;
  double max() const { return std::max(vertical, horizontal); }
};

// The field's 0.5 crossings along vertical lines and horizontal lines (x and z) on a grid of
// a quarter voxel, against the surface y = H(x, z): each crossing's distance to it along the
// normal |y − H|/sqrt(1 + |∇H|²), for the plane H(x, z) = h0 + gx·x + gz·z. A line whose
// analytic crossing lies inside the field must cross it.
IsoError iso_error(const DenseField& f, double h0, double gx, double gz) {
  const double norm = std::sqrt(1 + gx * gx + gz * gz);
  const auto world = [&](const Vec3d& p) { return f.first + p * f.voxel; };
  const auto distance = [&](const Vec3d& p) {
    const Vec3d w = world(p);
    return std::fabs(w.y - (h0 + gx * w.x + gz * w.z)) / norm / f.voxel;
  };
  IsoError e;
  const auto line = [&](int axis, Vec3d p, double expect, double& worst) {
    const int len = axis == 0 ? f.n.x : axis == 1 ? f.n.y : f.n.z;
    const std::vector<double> xs = f.crossings(axis, p);
    if (xs.empty() && expect > 0.5 && expect < len - 1.5) worst = 1e9;  // a crossing went missing
    for (double s : xs) {
      (axis == 0 ? p.x : axis == 1 ? p.y : p.z) = s;
      worst = std::max(worst, distance(p));
      ++e.crossings;
    }
  };
  constexpr double kStep = 0.25;
  for (double u = 0; u <= f.n.x - 1; u += kStep)
    for (double w = 0; w <= f.n.z - 1; w += kStep) {
      const Vec3d p(u, 0, w), q = world(p);
      line(1, p, (h0 + gx * q.x + gz * q.z - f.first.y) / f.voxel, e.vertical);
    }
  for (double y = 0; y <= f.n.y - 1; y += kStep) {
    const double wy = f.first.y + y * f.voxel;
    for (double w = 0; w <= f.n.z - 1; w += kStep)  // along x
      line(0, {0, y, w}, ((wy - h0 - gz * (f.first.z + w * f.voxel)) / gx - f.first.x) / f.voxel, e.horizontal);
    for (double u = 0; u <= f.n.x - 1; u += kStep)  // along z
      line(2, {u, y, 0}, ((wy - h0 - gx * (f.first.x + u * f.voxel)) / gz - f.first.z) / f.voxel, e.horizontal);
  }
  return e;
}

// A planar slope rising at `slope_deg` toward azimuth 30° from +x (so ∂H/∂x and ∂H/∂z both
// matter): texel (i, j) holds H at its centre, which the bilinear map reproduces exactly.
HeightMap planar_map(int n, double texel, double slope_deg, double& gx, double& gz) {
  const double g = std::tan(radians(slope_deg));
  gx = g * std::cos(radians(30.0));
  gz = g * std::sin(radians(30.0));
  HeightMap m;
  m.width = m.height = n;
  m.metres = true;
  m.source = "planar_map";
  m.texels.resize(size_t(n) * size_t(n));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.texels[size_t(j) * size_t(n) + size_t(i)] = float(gx * (i + 0.5) * texel + gz * (j + 0.5) * texel);
  return m;
}

// The distance along the normal is linear across a plane, so the trilinear 0.5 iso-surface is
// the plane at any slope: within 0.05 voxel (0.004–0.005 measured) over 2 × 2 blocks of
// columns, block seams included. The vertical coverage it replaced is linear only along y;
// its iso-surface measured the same way is 0.074 voxel off at 30°, 0.134 at 60° and 0.289
// at 75° (terraces). A ramp of one voxel, clamp(0.5 + d/voxel), is 0.064, 0.053 and 0.063
// voxel off: the clamp cuts one of the centres that bracket the surface.
TEST(Terrain, DensityIsoSurfaceIsThePlaneOnSteepSlopes) {
  constexpr double kTexel = 4.0, kVoxel = 1.0;
  for (double slope : {30.0, 60.0, 75.0}) {
    double gx, gz;
    const HeightMap m = planar_map(24, kTexel, slope, gx, gz);
    TerrainParams p = params_for(m, kTexel, 0.0);  // no detail: H is the plane
    p.datum = 0.0;
    const Terrain t(m, p);
    // 16 × 16 columns well inside the map (the bilinear map is flat past its border texels),
    // and enough blocks in y to hold the plane and its ramp over them
    const Vec3d lo(40.5, 0.0, 40.5);
    const double y_lo = gx * lo.x + gz * lo.z, y_hi = y_lo + (gx + gz) * 16 * kVoxel;
    const double margin = Terrain::kRampVoxels * kVoxel * std::sqrt(1 + gx * gx + gz * gz) + 2 * kVoxel;
    const Vec3d first(lo.x, std::floor(y_lo - margin) + 0.5, lo.z);
    const Vec3i blocks(2, int(std::ceil((y_hi + margin - first.y) / (kBlockDim * kVoxel))), 2);
    const IsoError now = iso_error(sampled_field(t, first, kVoxel, blocks), 0.0, gx, gz);
    const IsoError old = iso_error(vertical_coverage_field(t, first, kVoxel, blocks), 0.0, gx, gz);
    std::printf("iso-surface at %2.0f°: %d crossings, distance to the plane ≤ %.4f voxel (vertical lines %.4f, "
                "horizontal %.4f); vertical coverage %.3f\n",
                slope, now.crossings, now.max(), now.vertical, now.horizontal, old.max());
    EXPECT_GT(now.crossings, 5000);
    EXPECT_LT(now.vertical, 0.05) << slope << "°";
    EXPECT_LT(now.horizontal, 0.05) << slope << "°";
    EXPECT_GT(old.max(), 0.05) << "the vertical coverage stair-steps at " << slope << "°";
    if (slope >= 60) {
      EXPECT_GT(old.max(), 0.1) << slope << "°";
    }
  }
}

// Flat ground: the ramp reaches a voxel past the surface, so the centres either side of it
// are never clamped and the crossing is H exactly, wherever H falls in the voxel. (Vertical
// coverage's crossing, like a one-voxel ramp's, is exact only with H at a voxel centre or
// face, and up to 0.086 voxel off between: 0.075 at the heights tried here.)
TEST(Terrain, DensityIsoSurfaceIsExactlyHOnFlatGround) {
  constexpr double kVoxel = 0.5;
  const HeightMap m = testing::cliff_map(16, 16, 0.0);
  double old_worst = 0;
  for (double h : {10.0, 10.1, 10.25, 10.3, 10.5, 10.73, 10.9}) {
    TerrainParams p = params_for(m, 4.0, 0.0);
    p.datum = 0.0;
    p.box.lo.y = h;  // every texel at the box's floor
    const Terrain t(m, p);
    const Vec3d first(20.25, 8.25, 20.25);  // voxel centres at odd multiples of a quarter metre
    const DenseField f = sampled_field(t, first, kVoxel, {1, 1, 1});
    for (int j = 0; j < kBlockDim; ++j) {
      const double y = first.y + j * kVoxel;
      EXPECT_FLOAT_EQ(float(f.at(3, j, 5)), float(std::clamp(0.5 + (h - y) / (Terrain::kRampVoxels * kVoxel), 0.0, 1.0)));
    }
    const DenseField old = vertical_coverage_field(t, first, kVoxel, {1, 1, 1});
    for (double u : {0.0, 2.0, 3.3, 6.75})
      for (double w : {0.0, 1.5, 7.0}) {
        const std::vector<double> xs = f.crossings(1, {u, 0, w});
        ASSERT_EQ(xs.size(), 1u) << "H = " << h;
        EXPECT_NEAR(first.y + xs[0] * kVoxel, h, 1e-6 * kVoxel) << "H = " << h;  // densities are floats
        for (double s : old.crossings(1, {u, 0, w})) old_worst = std::max(old_worst, std::fabs(first.y + s * kVoxel - h) / kVoxel);
      }
  }
  std::printf("flat ground: vertical coverage's iso-surface up to %.3f voxel off H\n", old_worst);
}

// No seams: a voxel's density depends on its position only, not on the block that samples it.
// Blocks overlapping by half share 4 × 4 × 4 voxels: the edge columns of one (whose gradient
// reads the one-column border) are inner columns of the other.
TEST(Terrain, DensityIsTheSameFromNeighbouringBlocks) {
  const HeightMap m = testing::smooth_map(32, 32, 40.0);
  TerrainParams p = params_for(m, 10.0, 4.0);  // with detail, evaluated in batches
  p.water_level = 45.0;
  const Terrain t(m, p);
  for (double voxel : {1.0, 0.5, 0.3}) {  // 0.3: world positions may differ by an ulp
    int partial = 0;
    for (const Vec3d& xz : {Vec3d(100.5, 0, 100.5), Vec3d(181.5, 0, 57.5), Vec3d(40.5, 0, 250.5)}) {
      const double y = std::floor(t.height(xz.x + 5 * voxel, xz.z + 5 * voxel) / voxel) * voxel - 4.5 * voxel;
      const Block a{{xz.x, y, xz.z}, voxel};
      const Block b{a.first + Vec3d(4 * voxel), voxel};
      VoxelSample sa[kBlockVoxels], sb[kBlockVoxels];
      t.sample_block(a, sa);
      t.sample_block(b, sb);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          for (int k = 0; k < 4; ++k) {
            const VoxelSample& va = sa[block_index(i + 4, j + 4, k + 4)];
            const VoxelSample& vb = sb[block_index(i, j, k)];
            if (voxel == 0.3) {
              ASSERT_NEAR(va.density, vb.density, 1e-6f);
            } else {
              ASSERT_EQ(va, vb) << voxel << " m voxel at " << i << ", " << j << ", " << k;
            }
            partial += va.density > 0.0f && va.density < 1.0f && va.type != int32_t(ElementType::Water);
          }
    }
    EXPECT_GT(partial, 8) << "the overlaps must hold the surface";
  }
}

// Empty and Uniform are promises, also where the ramp's reach grows with the slope: on a
// 72° ramp with detail and water, every decided block samples as promised.
TEST(Terrain, ClassificationHoldsOnSteepGround) {
  const HeightMap m = testing::cliff_map(24, 8, 30.0);  // 30 m per 10 m texel
  TerrainParams p = params_for(m, 10.0, 2.0);
  p.box.hi.y = 400.0;
  p.datum = -20.0;
  p.water_level = 35.0;
  p.surface_depth = 4.0;
  const Terrain t(m, p);
  for (double voxel : {0.75, 2.0}) {
    int empty = 0, uniform = 0;
    for (double x = 0.5 * voxel; x < 240.0; x += kBlockDim * voxel)
      for (double y = 0.5 * voxel; y < 400.0; y += kBlockDim * voxel)
        for (double z = 0.5 * voxel; z < 80.0; z += 2 * kBlockDim * voxel) {
          const Block b{{x, y, z}, voxel};
          VoxelSample u;
          const BlockClass c = t.classify_block(b, Vec3i(kBlockDim), u);
          if (c == BlockClass::Mixed) continue;
          VoxelSample s[kBlockVoxels];
          t.sample_block(b, s);
          for (const VoxelSample& v : s) {
            if (c == BlockClass::Empty) {
              ASSERT_EQ(v.density, 0.0f) << x << ", " << y << ", " << z;
            } else {
              ASSERT_EQ(v, u) << x << ", " << y << ", " << z;
            }
          }
          (c == BlockClass::Empty ? empty : uniform)++;
        }
    EXPECT_GT(empty, 50);
    EXPECT_GT(uniform, 50);
  }
}

}  // namespace
}  // namespace wg::model
