// .vdb files read back with OpenVDB itself: grid names, types, classes, transforms, values
// and the file metadata (material names) as written.
#include <worldgen/io/vdb_io.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <worldgen/core/error.h>
#include <worldgen/model/cumulus.h>
#include <worldgen/model/field.h>

namespace wg::io {
namespace {

namespace fs = std::filesystem;

TEST(VdbIo, WrittenGridsTransformsAndMetadataReadBack) {
  model::CumulusParams p;
  p.box = {{100, 200, -50}, {164, 264, 14}};
  p.blobs = {{{132, 232, -18}, 20.0}};
  p.flat_base = false;
  p.material = 1;
  p.B = 1.0;
  const model::Cumulus c(p);
  const auto v = volume::bake(c, volume::Lattice::fit(p.box, 0.5), {}, {"puff", {}});
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_vdb_test_{}", ::getpid());
  fs::create_directories(dir);
  const fs::path file = dir / "puff.vdb";
  write_vdb(file, *v, {{"air_glow", "cloud"}, {{"kind", "cumulus"}}});
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1) << "no temporary left behind";
  {
    // the header's UUID is the content's, from two offset bases, as 32 hex digits in
    // 8-4-4-4-12 groups: the 21 bytes before it by FNV-1a (64-bit, prime 0x100000001b3), the
    // bytes after it as little-endian 64-bit words, x = rotl((x ^ w) · prime, 27), the bytes
    // of a last partial word by FNV-1a
    std::ifstream f(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), {});
    ASSERT_GT(bytes.size(), 57u);
    ASSERT_NE((bytes.size() - 57) % 8, 0u) << "a file that ends in a partial word tests the tail too";
    uint64_t h[2] = {0xcbf29ce484222325ull, 0x84222325cbf29ce4ull};
    for (size_t i = 0; i < 21; ++i)
      for (auto& x : h) x = (x ^ uint8_t(bytes[i])) * 0x100000001b3ull;
    size_t i = 57;
    for (; i + 8 <= bytes.size(); i += 8) {
      uint64_t w = 0;
      for (int b = 7; b >= 0; --b) w = (w << 8) | uint8_t(bytes[i + size_t(b)]);
      for (auto& x : h) x = (x ^ w) * 0x100000001b3ull, x = (x << 27) | (x >> 37);
    }
    for (; i < bytes.size(); ++i)
      for (auto& x : h) x = (x ^ uint8_t(bytes[i])) * 0x100000001b3ull;
    const std::string hex = fmt::format("{:016x}{:016x}", h[0], h[1]);
    EXPECT_EQ(bytes.substr(21, 36),
              hex.substr(0, 8) + "-" + hex.substr(8, 4) + "-" + hex.substr(12, 4) + "-" + hex.substr(16, 4) + "-" + hex.substr(20, 12));
  }

  openvdb::initialize();
  openvdb::io::File in(file.string());
  in.open();
  const auto meta = in.getMetadata();
  EXPECT_EQ(meta->metaValue<std::string>("worldgen:materials"), "air_glow\ncloud");
  EXPECT_EQ(meta->metaValue<std::string>("worldgen:kind"), "cumulus");
  EXPECT_EQ(meta->metaValue<std::string>("worldgen:volume"), "puff");
  auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid("density"));
  auto type = openvdb::gridPtrCast<openvdb::Int32Grid>(in.readGrid("type"));
  auto material = openvdb::gridPtrCast<openvdb::Int32Grid>(in.readGrid("material"));
  in.close();
  ASSERT_TRUE(density && type && material);
  EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
  EXPECT_EQ(density->activeVoxelCount(), v->stats().active_voxels);
  EXPECT_EQ(type->activeVoxelCount(), v->stats().active_voxels);
  for (const auto* g : std::initializer_list<const openvdb::GridBase*>{density.get(), type.get(), material.get()}) {
    EXPECT_DOUBLE_EQ(g->voxelSize()[0], 0.5);
    // voxel (0, 0, 0)'s centre is half a voxel inside the box's min corner
    const openvdb::Vec3d o = g->transform().indexToWorld(openvdb::Vec3d(0, 0, 0));
    EXPECT_DOUBLE_EQ(o.x(), 100.25);
    EXPECT_DOUBLE_EQ(o.y(), 200.25);
    EXPECT_DOUBLE_EQ(o.z(), -49.75);
  }
  // the blob's centre voxel: world (132, 232, −18) is the corner of voxels 63 and 64
  const openvdb::Coord centre = density->transform().worldToIndexCellCentered(openvdb::Vec3d(132.25, 232.25, -17.75));
  EXPECT_EQ(centre, openvdb::Coord(64, 64, 64));
  EXPECT_NEAR(density->tree().getValue(centre), v->at_index({64, 64, 64}).density, 0.0f);
  EXPECT_NEAR(density->tree().getValue(centre), model::blob_field(std::sqrt(3 * 0.25 * 0.25), 20.0), 1e-6);
  EXPECT_EQ(type->tree().getValue(centre), int32_t(model::ElementType::Cloud));
  EXPECT_EQ(material->tree().getValue(centre), 1);
  fs::remove_all(dir);
}

// A terrain stand-in with a class per voxel column band: (type, material) vary along x, a
// uniform cloud box on top (tiles): what the int32 `type` and `material` grids of the file hold.
class Bands final : public model::Field {
 public:
  model::BlockClass classify(const Box3d& box, model::VoxelSample& u) const override {
    if (box.lo.y >= 32.0) {
      u = {0.5f, int32_t(model::ElementType::Cloud), 3};
      return model::BlockClass::Uniform;
    }
    return model::BlockClass::Mixed;
  }
  static model::VoxelSample at(const Vec3d& c) {
    if (c.y >= 32.0) return {0.5f, int32_t(model::ElementType::Cloud), 3};
    if (c.y > 4.0 + 0.25 * c.x) return {};
    const int band = int(c.x) / 5;
    return {c.y < 2.0 ? 1.0f : 0.75f, int32_t(band % 2 ? model::ElementType::Rock : model::ElementType::Soil), 10 + band};
  }
  void sample_block(const model::Block& b, model::VoxelSample* out) const override {
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 8; ++j)
        for (int k = 0; k < 8; ++k) out[model::block_index(i, j, k)] = at(b.first + Vec3d(i, j, k) * b.voxel);
  }
};

TEST(VdbIo, TypeAndMaterialGridsHoldEachVoxelsClass) {
  const Bands f;
  const auto v = volume::bake(f, volume::Lattice::fit({{0, 0, 0}, {64, 64, 32}}, 1.0), {}, {"bands", {}});
  ASSERT_GT(v->classes().size(), 10u);
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_vdb_bands_{}", ::getpid());
  fs::create_directories(dir);
  write_vdb(dir / "bands.vdb", *v, {{}, {}});
  openvdb::initialize();
  openvdb::io::File in((dir / "bands.vdb").string());
  in.open();
  auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid("density"));
  auto type = openvdb::gridPtrCast<openvdb::Int32Grid>(in.readGrid("type"));
  auto material = openvdb::gridPtrCast<openvdb::Int32Grid>(in.readGrid("material"));
  in.close();
  fs::remove_all(dir);
  ASSERT_TRUE(density && type && material);
  EXPECT_EQ(type->activeVoxelCount(), density->activeVoxelCount());
  EXPECT_EQ(material->activeVoxelCount(), density->activeVoxelCount());
  const auto d = density->getConstAccessor();
  const auto t = type->getConstAccessor();
  const auto m = material->getConstAccessor();
  int stored = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j)
      for (int k = 0; k < 32; ++k) {
        const openvdb::Coord c(i, j, k);
        const model::VoxelSample e = Bands::at({i + 0.5, j + 0.5, k + 0.5});
        ASSERT_EQ(d.isValueOn(c), e.density > 0.0f) << c;
        ASSERT_EQ(t.isValueOn(c), e.density > 0.0f) << c;
        ASSERT_EQ(m.isValueOn(c), e.density > 0.0f) << c;
        if (e.density <= 0.0f) {
          ASSERT_EQ(t.getValue(c), 0) << c;
          ASSERT_EQ(m.getValue(c), 0) << c;
          continue;
        }
        ++stored;
        ASSERT_EQ(d.getValue(c), e.density) << c;
        ASSERT_EQ(t.getValue(c), e.type) << c;
        ASSERT_EQ(m.getValue(c), e.material) << c;
      }
  EXPECT_GT(stored, 64 * 32 * 32);
  // the cloud box on top is tiles in all three grids, as before the codes
  EXPECT_FALSE(t.probeConstLeaf(openvdb::Coord(8, 40, 8)));
  EXPECT_FALSE(m.probeConstLeaf(openvdb::Coord(8, 40, 8)));
}

TEST(VdbIo, DescribeNamesGridsAndFailsCleanlyOnGarbage) {
  const fs::path bad = fs::temp_directory_path() / fmt::format("wg_bad_{}.vdb", ::getpid());
  { std::ofstream(bad) << "not a vdb"; }
  EXPECT_THROW(describe_vdb(bad), InputError);
  fs::remove(bad);
  EXPECT_THROW(describe_vdb("/nonexistent/x.vdb"), InputError);
}

}  // namespace
}  // namespace wg::io
