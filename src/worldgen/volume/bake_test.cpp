// The generic baker (volume/): terrain surfaces at the map's height, cumulus values at
// chosen distances, the insertion priority across two volumes, sparse storage, determinism
// with 1 and 2 threads, cancellation.
#include <worldgen/volume/volume.h>
#include <worldgen/volume/grids_impl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include <worldgen/core/error.h>
#include <worldgen/core/parallel.h>
#include <worldgen/model/cloud_layer.h>
#include <worldgen/model/constant.h>
#include <worldgen/model/cumulus.h>
#include <worldgen/model/terrain.h>
#include <worldgen/model/test_maps.h>

namespace wg::volume {
namespace {

using model::ElementType;

std::unique_ptr<BakedVolume> bake_one(const model::Field& f, const Box3d& box, double voxel,
                                      std::span<const BakedVolume* const> earlier = {}) {
  return bake(f, Lattice::fit(box, voxel), earlier, BakeOptions{"test", {}});
}

model::TerrainParams terrain_params(const model::HeightMap& m, double texel, double top) {
  model::TerrainParams p;
  p.box = {{0, 0, 0}, {m.width * texel, top, m.height * texel}};
  p.seed = 3;
  p.surface_depth = 6.0;
  p.datum = -10.0;  // the lowest ground 10 m above the box's floor
  return p;
}

TEST(Bake, TerrainTopSolidVoxelIsAtTheMapHeight) {
  const model::HeightMap map = model::testing::smooth_map(24, 20, 30.0);
  const model::Terrain t(map, terrain_params(map, 8.0, 120.0));
  constexpr double kVoxel = 2.0;
  const auto v = bake_one(t, t.params().box, kVoxel);
  const Lattice& l = v->lattice();
  int columns = 0;
  for (int i = 0; i < l.dims.x; ++i)
    for (int k = 0; k < l.dims.z; ++k, ++columns) {
      int top = -1;
      for (int j = l.dims.y - 1; j >= 0 && top < 0; --j)
        if (v->at_index({i, j, k}).density >= 0.5f) top = j;
      ASSERT_GE(top, 0);
      const Vec3d c = l.center(i, top, k);
      ASSERT_NEAR(c.y, t.map_height(c.x, c.z), kVoxel) << "column " << i << ", " << k;
      EXPECT_TRUE(model::occupies(v->at_index({i, top, k}).type));
    }
  EXPECT_EQ(columns, 96 * 80);
  // deep voxels are bedrock, stored as tiles: far fewer leaves than a dense solid
  EXPECT_EQ(v->at_index({10, 0, 10}).type, int32_t(ElementType::Rock));
  EXPECT_LT(v->stats().memory_bytes, uint64_t(l.voxel_count()) * 12 / 2);
}

TEST(Bake, TerrainWaterFillsBelowTheLevel) {
  const model::HeightMap map = model::testing::cliff_map(16, 8, 10.0);  // flat at 0 m, a ramp on the right
  auto p = terrain_params(map, 10.0, 100.0);
  p.water_level = 15.0;
  p.water_material = 4;
  const model::Terrain t(map, p);
  const auto v = bake_one(t, p.box, 1.0);
  // flat ground at 10 m (datum −10), water up to 15 m
  const auto w = v->at({20.0, 12.5, 40.0});
  EXPECT_EQ(w.type, int32_t(ElementType::Water));
  EXPECT_EQ(w.material, 4);
  EXPECT_FLOAT_EQ(w.density, 1.0f);
  EXPECT_EQ(v->at({20.0, 15.5, 40.0}).density, 0.0f);             // above the water: air
  EXPECT_NEAR(v->at({20.0, 14.5, 40.0}).density, 1.0f, 1e-6f);    // voxel [14, 15]
  EXPECT_TRUE(model::occupies(v->at({20.0, 9.5, 40.0}).type));    // the ground below it
}

TEST(Bake, SlopeRulesPutRockOnTheSteepestColumns) {
  const model::HeightMap map = model::testing::cliff_map(32, 8, 14.0);
  auto p = terrain_params(map, 10.0, 300.0);
  p.rules = {model::MaterialRule{.type = ElementType::Rock, .material = 2, .slope_min = 35, .slope_max = 90}};
  p.fallback = {.type = ElementType::Vegetation, .material = 1};
  const model::Terrain t(map, p);
  const auto v = bake_one(t, p.box, 2.0);
  const Lattice& l = v->lattice();
  // for each column, the type of its top voxel against the map's slope there
  int steep_rock = 0, steep = 0, flat_veg = 0, flat = 0;
  for (int i = 0; i < l.dims.x; ++i)
    for (int k = 0; k < l.dims.z; k += 3) {
      int top = -1;
      for (int j = l.dims.y - 1; j >= 0 && top < 0; --j)
        if (v->at_index({i, j, k}).density > 0.0f) top = j;
      const Vec3d c = l.center(i, top, k);
      const double s = t.slope_degrees(c.x, c.z);
      const int32_t type = v->at_index({i, top, k}).type;
      if (s > 40) steep++, steep_rock += type == int32_t(ElementType::Rock);
      if (s < 5) flat++, flat_veg += type == int32_t(ElementType::Vegetation);
    }
  ASSERT_GT(steep, 100);
  ASSERT_GT(flat, 100);
  EXPECT_EQ(steep_rock, steep);
  EXPECT_EQ(flat_veg, flat);
}

TEST(Bake, CumulusDensityIsMaxDensityTimesFAtChosenDistances) {
  model::CumulusParams p;
  p.box = {{0, 0, 0}, {96, 96, 96}};
  p.blobs = {{{48.5, 48.5, 48.5}, 36.0}};  // a voxel centre; b/3 = 12, b/2 = 18 voxels
  p.flat_base = false;
  p.B = 1.0;
  p.k = 1.0;
  p.max_density = 0.9;
  const model::Cumulus c(p);
  const auto v = bake_one(c, p.box, 1.0);
  for (double r : {0.0, 12.0, 18.0, 36.0}) {
    const float expect = float(0.9 * model::blob_field(r, 36.0));
    EXPECT_NEAR(v->at({48.5 + r, 48.5, 48.5}).density, expect, 1e-6f) << "r = " << r;
    EXPECT_NEAR(v->at({48.5, 48.5 - r, 48.5}).density, expect, 1e-6f) << "r = " << r;
  }
  EXPECT_FLOAT_EQ(v->at({48.5, 48.5, 48.5}).density, 0.9f);
  EXPECT_EQ(v->at({48.5 + 36.0, 48.5, 48.5}).type, int32_t(ElementType::Air)) << "F(b) = 0 is not stored";
  EXPECT_EQ(v->at({48.5 + 12.0, 48.5, 48.5}).type, int32_t(ElementType::Cloud));
}

TEST(Bake, CumulusFlatBaseExistsWhenAsked) {
  model::CumulusParams p;
  p.box = {{0, 100, 0}, {800, 600, 800}};
  p.blob_count = 60;
  p.radius_min = 30;
  p.radius_max = 90;
  p.base_height = 160.0;
  p.noise_amplitude = 10;
  p.seed = 4;
  const model::Cumulus c(p);
  const auto v = bake_one(c, p.box, 4.0);
  std::map<int, int> per_layer;
  v->for_each_active([&](const Vec3i& ijk, const model::VoxelSample&) { per_layer[ijk.y]++; });
  ASSERT_FALSE(per_layer.empty());
  const int lowest = per_layer.begin()->first;
  EXPECT_GE(v->lattice().center(0, lowest, 0).y, 160.0);
  EXPECT_LT(v->lattice().center(0, lowest, 0).y, 164.0);
  EXPECT_GT(per_layer.begin()->second, 300) << "a flat base: many voxels in the lowest layer";
}

// Priority (SPEC §1): the cloud deck is baked after the terrain, in another volume with
// another voxel size; no cloud voxel may hold density inside the rock.
TEST(Bake, CloudNeverOverwritesTerrainAcrossVolumes) {
  const model::HeightMap map = model::testing::smooth_map(40, 40, 50.0);  // ground 0 … ~200 m
  auto tp = terrain_params(map, 10.0, 250.0);
  const model::Terrain terrain(map, tp);
  const auto ground = bake_one(terrain, tp.box, 4.0);

  model::CloudLayerParams cp;
  cp.box = {{0, 40, 0}, {400, 240, 400}};
  cp.y0 = 40;
  cp.y1 = 240;
  cp.lower = 40;
  cp.upper = 40;
  cp.coverage = 0.8;  // dense: almost every voxel would be cloud
  cp.fbm.frequency = 1.0 / 80.0;
  const model::CloudLayer layer(cp);
  const BakedVolume* earlier[] = {ground.get()};
  const auto with_priority = bake_one(layer, cp.box, 5.0, earlier);
  const auto without = bake_one(layer, cp.box, 5.0);

  const Lattice& l = with_priority->lattice();
  int inside_rock = 0, would_have_been_cloud = 0;
  for (int i = 0; i < l.dims.x; ++i)
    for (int j = 0; j < l.dims.y; ++j)
      for (int k = 0; k < l.dims.z; ++k) {
        const Vec3d c = l.center(i, j, k);
        const bool in_rock = model::occupies(ground->at(c).type);
        const bool deep = c.y < terrain.height(c.x, c.z) - 4.0;  // analytically inside the ground
        if (!in_rock && !deep) continue;
        ++inside_rock;
        ASSERT_EQ(with_priority->at_index({i, j, k}).density, 0.0f) << "cloud inside rock at " << c.x << ", " << c.y << ", " << c.z;
        would_have_been_cloud += without->at_index({i, j, k}).density > 0.0f;
      }
  EXPECT_GT(inside_rock, 5000) << "the terrain must pierce the layer for this test to mean anything";
  EXPECT_GT(would_have_been_cloud, inside_rock / 2);
  EXPECT_LT(with_priority->stats().active_voxels, without->stats().active_voxels);
}

TEST(Bake, SameResultWithOneAndTwoThreads) {
  model::CloudLayerParams cp;
  cp.box = {{0, 0, 0}, {300, 100, 300}};
  cp.y0 = 0;
  cp.y1 = 100;
  cp.lower = 30;
  cp.upper = 30;
  cp.fbm.frequency = 1.0 / 60.0;
  const model::CloudLayer layer(cp);
  const auto collect = [&](int threads) {
    ThreadLimit limit(threads);
    const auto v = bake_one(layer, cp.box, 2.0);
    std::vector<std::pair<Vec3i, model::VoxelSample>> out;
    v->for_each_active([&](const Vec3i& c, const model::VoxelSample& s) { out.emplace_back(c, s); });
    return out;
  };
  const auto one = collect(1), two = collect(2);
  ASSERT_GT(one.size(), 100000u);
  ASSERT_EQ(one.size(), two.size());
  for (size_t n = 0; n < one.size(); ++n) {
    ASSERT_EQ(one[n].first, two[n].first);
    ASSERT_EQ(one[n].second, two[n].second);
  }
}

TEST(Bake, ConstantVolumeIsStoredAsTiles) {
  const model::Constant c({.density = 0.25, .type = ElementType::Cloud, .material = 3});
  const Box3d box{{-32, -32, -32}, {32, 32, 32}};
  const auto v = bake_one(c, box, 1.0);
  EXPECT_EQ(v->stats().active_voxels, uint64_t(64 * 64 * 64));
  EXPECT_EQ(v->stats().leaf_nodes, 0u);
  EXPECT_LT(double(v->stats().memory_bytes), 0.35 * 64 * 64 * 64 * 12) << "tiles, not 64³ dense voxels";
  EXPECT_EQ(v->at({0.3, -7.2, 30.9}), (model::VoxelSample{0.25f, int32_t(ElementType::Cloud), 3}));
  EXPECT_EQ(v->at({0.3, -32.5, 0.0}).density, 0.0f) << "outside the box";
}

TEST(Bake, EstimateBoundsTheMemoryAndEmptySpaceCostsNothing) {
  model::CumulusParams p;
  p.box = {{0, 0, 0}, {2000, 1000, 2000}};
  p.blobs = {{{1000, 500, 1000}, 100.0}};
  p.flat_base = false;
  const model::Cumulus c(p);
  const Lattice l = Lattice::fit(p.box, 2.0);
  const MemoryEstimate e = estimate_memory(c, l);
  const auto v = bake(c, l, {}, {"c", {}});
  EXPECT_GE(e.bytes, v->stats().memory_bytes);
  EXPECT_LT(e.bytes, 4 * v->stats().memory_bytes + (1u << 20));
  // a 200 m sphere in a 1000 × 500 × 1000 voxel box: only its blocks are stored
  EXPECT_LT(v->stats().active_voxels, uint64_t(4.2 / 3.0 * kPi * 100 * 100 * 100 / 8));
  EXPECT_LT(double(v->stats().memory_bytes), 0.02 * double(l.voxel_count()) * 12.0);
}

TEST(Bake, CancelStopsTheBake) {
  const model::Constant c({.density = 1.0});
  model::CloudLayerParams cp;
  cp.box = {{0, 0, 0}, {200, 100, 200}};
  cp.y0 = 0;
  cp.y1 = 100;
  const model::CloudLayer layer(cp);
  Progress progress;
  progress.cancelled = [] { return true; };
  EXPECT_THROW(bake(layer, Lattice::fit(cp.box, 1.0), {}, {"x", progress}), Cancelled);
}

// A field of many classes: voxel (i, j, k) of a lattice at the origin with 1 m voxels holds
// density (1 + (i + j + k) % 5) / 8 where (i + 2j + 3k) % 7 ≠ 0, else nothing; its type is
// cloud, rock or water by i % 3 and its material m(i, j, k) (`materials` distinct values).
class ManyClasses final : public model::Field {
 public:
  explicit ManyClasses(int materials) : m_materials(materials) {}
  static int32_t type_at(int i) { return std::array{int32_t(ElementType::Cloud), int32_t(ElementType::Rock), int32_t(ElementType::Water)}[size_t(i % 3)]; }
  int32_t material_at(int i, int j, int k) const { return int32_t((i + 64 * j + 4096 * k) % m_materials); }
  model::VoxelSample expected(int i, int j, int k) const {
    if ((i + 2 * j + 3 * k) % 7 == 0) return {};
    return {float(1 + (i + j + k) % 5) / 8.0f, type_at(i), material_at(i, j, k)};
  }
  model::BlockClass classify(const Box3d&, model::VoxelSample&) const override { return model::BlockClass::Mixed; }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < model::kBlockDim; ++i)
      for (int j = 0; j < model::kBlockDim; ++j)
        for (int k = 0; k < model::kBlockDim; ++k) {
          const Vec3d c = b.first + Vec3d(i, j, k) * b.voxel;
          out[model::block_index(i, j, k)] = expected(int(std::floor(c.x)), int(std::floor(c.y)), int(std::floor(c.z)));
        }
  }

 private:
  int m_materials;
};

// Type and material are one 16-bit code per voxel into the volume's table: every voxel reads
// back as the field gave it, the table is the same with 1 and 2 threads, and a stored voxel
// costs its 4 + 2 bytes plus the leaves' masks, not the 12 of float + two int32.
TEST(Bake, PackedClassesReadBackAsSampledInSixBytesAVoxel) {
  const ManyClasses f(300);
  const Box3d box{{0, 0, 0}, {72, 40, 56}};
  const auto bake_with = [&](int threads) {
    ThreadLimit limit(threads);
    return bake_one(f, box, 1.0);
  };
  const auto one = bake_with(1), two = bake_with(2);
  const Lattice& l = one->lattice();
  std::set<std::pair<int32_t, int32_t>> seen;
  for (int i = 0; i < l.dims.x; ++i)
    for (int j = 0; j < l.dims.y; ++j)
      for (int k = 0; k < l.dims.z; ++k) {
        const model::VoxelSample e = f.expected(i, j, k);
        ASSERT_EQ(one->at_index({i, j, k}), e) << i << "," << j << "," << k;
        ASSERT_EQ(two->at_index({i, j, k}), e) << i << "," << j << "," << k;
        if (e.density > 0.0f) seen.insert({e.type, e.material});
      }
  // code 0, then every (type, material) the voxels hold, sorted
  ASSERT_EQ(one->classes().size(), seen.size() + 1);
  EXPECT_EQ(one->classes()[0], (VoxelClass{0, 0}));
  size_t n = 1;
  for (const auto& [type, material] : seen) EXPECT_EQ(one->classes()[n++], (VoxelClass{type, material}));
  EXPECT_TRUE(std::ranges::equal(one->classes(), two->classes()));
  std::vector<int32_t> t1(size_t(l.voxel_count())), m1(t1.size());
  one->dense({0, 0, 0}, l.dims, nullptr, t1.data(), m1.data());
  for (int k = 0; k < l.dims.z; ++k)
    for (int j = 0; j < l.dims.y; ++j)
      for (int i = 0; i < l.dims.x; ++i) {
        const size_t at = (size_t(k) * size_t(l.dims.y) + size_t(j)) * size_t(l.dims.x) + size_t(i);
        const model::VoxelSample e = f.expected(i, j, k);
        ASSERT_EQ(t1[at], e.type);
        ASSERT_EQ(m1[at], e.material);
      }
  // every block is a leaf here: its voxels cost 4 + 2 bytes, and each leaf of the two grids
  // its header and active mask (OpenVDB's memUsage; the internal nodes above come on top)
  const Grids& g = one->grids();
  uint64_t leaf_bytes = 0, leaves = 0;
  for (auto it = g.density->tree().cbeginLeaf(); it; ++it, ++leaves) leaf_bytes += it->memUsage();
  for (auto it = g.code->tree().cbeginLeaf(); it; ++it) leaf_bytes += it->memUsage();
  const double per_voxel = double(leaf_bytes) / double(leaves * 512);
  std::printf("[ packed ] %llu leaves: %.3f bytes a leaf voxel; %.2f with the internal nodes\n", static_cast<unsigned long long>(leaves),
              per_voxel, double(one->stats().memory_bytes) / double(leaves * 512));
  EXPECT_EQ(leaves, uint64_t(9 * 5 * 7));
  EXPECT_EQ(one->stats().leaf_nodes, leaves);
  EXPECT_LT(per_voxel, 6.0 + 2.0 * 160.0 / 512.0) << "4 + 2 bytes, and at most 160 bytes of each leaf's header and mask";
}

// A brick (a box of whole blocks) bakes the voxels of the whole bake inside it, bit for
// bit and at the same indices, and nothing outside it — with the priority of an earlier
// volume applied, and where the lattice's last blocks are clipped.
TEST(Bake, BricksHoldTheWholeBakesVoxelsBitForBit) {
  const model::HeightMap map = model::testing::smooth_map(24, 20, 30.0);
  const model::Terrain terrain(map, terrain_params(map, 8.0, 120.0));
  model::CumulusParams cp;
  cp.box = terrain.params().box;
  cp.blob_count = 12;
  cp.radius_min = 10;
  cp.radius_max = 30;
  cp.base_height = 20;
  cp.noise_amplitude = 6;
  const model::Cumulus cumulus(cp);
  const Lattice lt = Lattice::fit(terrain.params().box, 2.5), lc = Lattice::fit(cp.box, 1.7);
  const auto ground = bake(terrain, lt, {}, {"ground", {}});
  const BakedVolume* earlier[] = {ground.get()};
  const auto cloud = bake(cumulus, lc, earlier, {"cloud", {}});
  ASSERT_GT(cloud->stats().active_voxels, 10000u);
  for (const auto& [field, lattice, whole, prior] :
       {std::tuple{static_cast<const model::Field*>(&terrain), lt, ground.get(), std::span<const BakedVolume* const>{}},
        std::tuple{static_cast<const model::Field*>(&cumulus), lc, cloud.get(), std::span<const BakedVolume* const>{earlier}}}) {
    const Vec3i nb = block_counts(lattice);
    const Vec3i step = (nb + Vec3i(2)) / 3;  // 3 × 3 × 3 bricks, the last ones clipped
    uint64_t active = 0;
    for (int bx = 0; bx < nb.x; bx += step.x)
      for (int by = 0; by < nb.y; by += step.y)
        for (int bz = 0; bz < nb.z; bz += step.z) {
          const BlockRange r{{bx, by, bz}, Vec3i(bx, by, bz) + step};
          BakeOptions o{"brick", {}};
          o.blocks = r;
          const auto brick = bake(*field, lattice, prior, o);
          active += brick->stats().active_voxels;
          // every voxel of the brick and a block's margin around it
          const Vec3i lo = max(r.lo * 8 - Vec3i(8), Vec3i(0)), hi = min(r.hi * 8 + Vec3i(8), lattice.dims);
          for (int i = lo.x; i < hi.x; ++i)
            for (int j = lo.y; j < hi.y; ++j)
              for (int k = lo.z; k < hi.z; ++k) {
                const bool inside = i >= r.lo.x * 8 && j >= r.lo.y * 8 && k >= r.lo.z * 8 && i < r.hi.x * 8 && j < r.hi.y * 8 && k < r.hi.z * 8;
                const model::VoxelSample got = brick->at_index({i, j, k});
                ASSERT_EQ(got, inside ? whole->at_index({i, j, k}) : model::VoxelSample{}) << whole->name() << " " << i << "," << j << "," << k;
              }
        }
    EXPECT_EQ(active, whole->stats().active_voxels) << whole->name();
  }
}

TEST(Bake, MoreClassesThanCodesAreRefusedNamingTheVolume) {
  const ManyClasses f(1 << 20);  // 56 × 40 × 56 voxels, every material distinct
  try {
    bake(f, Lattice::fit({{0, 0, 0}, {56, 40, 56}}, 1.0), {}, BakeOptions{"confetti", {}});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("volume 'confetti'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("32768"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wg::volume

namespace wg::volume {
namespace {

// Empty and Uniform are promises: sampling such a block must give exactly that.
TEST(Bake, ClassificationNeverContradictsTheSamples) {
  const model::HeightMap map = model::testing::smooth_map(32, 32, 40.0);
  auto tp = terrain_params(map, 10.0, 200.0);
  tp.amplitude = 4.0;
  tp.water_level = 30.0;
  const model::Terrain terrain(map, tp);
  model::CumulusParams cp;
  cp.box = {{0, 0, 0}, {320, 200, 320}};
  cp.blob_count = 30;
  cp.radius_min = 20;
  cp.radius_max = 50;
  cp.noise_amplitude = 8;
  cp.turbulence_amplitude = 5;
  const model::Cumulus cumulus(cp);
  model::CloudLayerParams lp;
  lp.box = {{0, 0, 0}, {320, 200, 320}};
  lp.y0 = 60;
  lp.y1 = 150;
  const model::CloudLayer layer(lp);
  for (const model::Field* f : std::initializer_list<const model::Field*>{&terrain, &cumulus, &layer}) {
    const Lattice l = Lattice::fit({{0, 0, 0}, {320, 200, 320}}, 1.5);  // blocks clipped at the far faces
    int decided = 0;
    for (int bx = 0; bx * 8 < l.dims.x; ++bx)
      for (int by = 0; by * 8 < l.dims.y; ++by)
        for (int bz = 0; bz * 8 < l.dims.z; ++bz) {
          const model::Block b{l.center(bx * 8, by * 8, bz * 8), l.voxel};
          const Vec3i count = min(Vec3i(8), l.dims - Vec3i(bx, by, bz) * 8);
          model::VoxelSample u;
          const model::BlockClass c = f->classify_block(b, count, u);
          if (c == model::BlockClass::Mixed) continue;
          ++decided;
          model::VoxelSample s[model::kBlockVoxels];
          f->sample_block(b, s);
          for (int i = 0; i < count.x; ++i)
            for (int j = 0; j < count.y; ++j)
              for (int k = 0; k < count.z; ++k) {
                const model::VoxelSample& v = s[model::block_index(i, j, k)];
                if (c == model::BlockClass::Empty) ASSERT_EQ(v.density, 0.0f) << bx << "," << by << "," << bz;
                else ASSERT_EQ(v, u) << bx << "," << by << "," << bz;
              }
        }
    EXPECT_GT(decided, 100);
  }
}

}  // namespace
}  // namespace wg::volume
