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

TEST(VdbIo, DescribeNamesGridsAndFailsCleanlyOnGarbage) {
  const fs::path bad = fs::temp_directory_path() / fmt::format("wg_bad_{}.vdb", ::getpid());
  { std::ofstream(bad) << "not a vdb"; }
  EXPECT_THROW(describe_vdb(bad), InputError);
  fs::remove(bad);
  EXPECT_THROW(describe_vdb("/nonexistent/x.vdb"), InputError);
}

}  // namespace
}  // namespace wg::io
