// SPEC.md §5: Ebert's field function at hand-computed points, seeded placement with larger
// blobs low and a flat base, determinism.
#include <worldgen/model/cumulus.h>

#include <cmath>

#include <gtest/gtest.h>

namespace wg::model {
namespace {

TEST(Cumulus, FieldFunctionAtChosenRadii) {
  const double b = 30.0;
  EXPECT_DOUBLE_EQ(blob_field(0.0, b), 1.0);
  EXPECT_NEAR(blob_field(b / 3, b), 2.0 / 3.0, 1e-12);  // both branches: 1 − 3/9 = (3/2)(2/3)²
  EXPECT_NEAR(blob_field(b / 2, b), 0.375, 1e-12);       // (3/2)(1/2)²
  EXPECT_DOUBLE_EQ(blob_field(b, b), 0.0);
  EXPECT_DOUBLE_EQ(blob_field(2 * b, b), 0.0);
  EXPECT_NEAR(blob_field(0.1 * b, b), 1.0 - 3.0 * 0.01, 1e-12);
  // continuous at b/3
  EXPECT_NEAR(blob_field(b / 3 - 1e-9, b), blob_field(b / 3 + 1e-9, b), 1e-7);
}

TEST(Cumulus, UnperturbedDensityIsMaxDensityTimesF) {
  CumulusParams p;
  p.box = {{-100, -100, -100}, {100, 100, 100}};
  p.blobs = {{{0, 0, 0}, 60.0}};
  p.flat_base = false;
  p.B = 1.0;
  p.k = 1.0;
  p.max_density = 0.8;
  const Cumulus c(p);
  for (double r : {0.0, 20.0, 30.0, 45.0, 60.0})
    EXPECT_NEAR(c.density({r, 0, 0}), 0.8 * std::min(1.0, blob_field(r, 60.0)), 1e-6) << r;
}

CumulusParams random_cloud(uint64_t seed) {
  CumulusParams p;
  p.box = {{0, 1000, 0}, {3000, 2500, 3000}};
  p.blob_count = 200;
  p.radius_min = 60;
  p.radius_max = 240;
  p.base_height = 1200.0;
  p.noise_amplitude = 30;
  p.turbulence_amplitude = 20;
  p.seed = seed;
  return p;
}

TEST(Cumulus, RandomPlacementIsSeededWithLargerBlobsLow) {
  const Cumulus a(random_cloud(5)), b(random_cloud(5)), c(random_cloud(6));
  ASSERT_EQ(a.blobs().size(), 200u);
  double sy = 0, sr = 0, syy = 0, srr = 0, syr = 0;
  for (size_t i = 0; i < a.blobs().size(); ++i) {
    const Blob& x = a.blobs()[i];
    EXPECT_EQ(x.center, b.blobs()[i].center);
    EXPECT_TRUE(random_cloud(5).box.contains(x.center));
    EXPECT_GE(x.center.y, 1200.0);
    sy += x.center.y;
    sr += x.radius;
    syy += x.center.y * x.center.y;
    srr += x.radius * x.radius;
    syr += x.center.y * x.radius;
  }
  EXPECT_NE(a.blobs()[0].center, c.blobs()[0].center);
  const double n = double(a.blobs().size());
  const double corr = (n * syr - sy * sr) / std::sqrt((n * syy - sy * sy) * (n * srr - sr * sr));
  EXPECT_LT(corr, -0.5) << "radius must fall with height";
}

TEST(Cumulus, FlatBase) {
  const Cumulus c(random_cloud(9));
  ASSERT_DOUBLE_EQ(c.base_height(), 1200.0);
  int below = 0, just_above = 0;
  for (double x = 0; x < 3000; x += 10)
    for (double z = 0; z < 3000; z += 10) {
      below += c.density({x, 1199.0, z}) > 0.0f;
      just_above += c.density({x, 1201.0, z}) > 0.0f;
    }
  EXPECT_EQ(below, 0);
  EXPECT_GT(just_above, 500) << "the cloud is cut flat: a wide area of density right above the base";
}

}  // namespace
}  // namespace wg::model

namespace wg::model {
namespace {

// The block path batches its noise (SIMD); it must agree with the scalar density(p).
TEST(Cumulus, BatchedBlockEqualsScalarDensity) {
  CumulusParams p = random_cloud(3);
  p.B = 0.7;
  const Cumulus c(p);
  int nonzero = 0;
  for (const Vec3d& first : {Vec3d(1200, 1180, 1300), Vec3d(1500, 1300, 1500), Vec3d(900, 1250, 1600)}) {
    const Block b{first, 6.0};
    VoxelSample out[kBlockVoxels];
    c.sample_block(b, out);
    for (int i = 0; i < kBlockDim; ++i)
      for (int j = 0; j < kBlockDim; ++j)
        for (int k = 0; k < kBlockDim; ++k) {
          const float ref = c.density(first + Vec3d(i, j, k) * 6.0);
          ASSERT_NEAR(out[block_index(i, j, k)].density, ref, 1e-4f * std::max(1.0f, ref));
          nonzero += ref > 0.0f;
        }
  }
  EXPECT_GT(nonzero, 200);
}

}  // namespace
}  // namespace wg::model
