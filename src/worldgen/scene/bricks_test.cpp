// Bricked builds: the bricks of every volume, read back with OpenVDB, are the in-memory
// build's voxels exactly (the insertion priority across bricked volumes included); the
// manifest reads back and every wrong field in it is named.
#include <worldgen/scene/bricks.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <unistd.h>

#include <worldgen/core/error.h>
#include <worldgen/scene/build.h>

namespace wg::scene {
namespace {

namespace fs = std::filesystem;

// a procedural terrain, a cloud deck whose lower part the ground pierces, and a cumulus in
// it, on three different lattices: 2 × 1 × 2 bricks of 256 voxels for the terrain
const char* kScene = R"(
[world]
seed = 11
memory_budget_mib = 4096
[[material]]
name = "cloud"
sigma_s = 0.05
[[material]]
name = "ground"
color = [0.3, 0.3, 0.2]
[[volume]]
name = "ground"
kind = "terrain"
min = [0, 0, 0]
max = [3000, 500, 2600]
voxel_size = 10
texel_size = 150
base_height = 200
material = "ground"
detail = {amplitude = 90}
[[volume]]
name = "deck"
kind = "cloud_layer"
min = [-100, 150, -100]
max = [3100, 420, 2700]
voxel_size = 13
material = "cloud"
[[volume]]
name = "puff"
kind = "cumulus"
min = [800, 200, 800]
max = [1800, 700, 1800]
voxel_size = 7
blob_count = 8
radius = [60, 140]
base_height = 250
material = "cloud"
)";

struct VdbGrids {
  openvdb::FloatGrid::Ptr density;
  openvdb::Int32Grid::Ptr type, material;
};

VdbGrids read_grids(const fs::path& path) {
  openvdb::initialize();
  openvdb::io::File f(path.string());
  f.open();
  VdbGrids g{openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("density")), openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("type")),
             openvdb::gridPtrCast<openvdb::Int32Grid>(f.readGrid("material"))};
  f.close();
  return g;
}

class BrickedBuild : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir = fs::temp_directory_path() / fmt::format("wg_bricks_{}", ::getpid());
    fs::remove_all(dir);  // what an aborted run of an earlier process with this pid left
    fs::create_directories(dir);
    scene = std::make_unique<Scene>(parse_scene(kScene, dir / "bricks.toml"));
    BuildOptions whole, bricks;
    whole.out_dir = dir / "whole";
    whole.bricks = false;
    bricks.out_dir = dir / "bricks";
    bricks.bricks = true;
    whole_report = build(*scene, whole);
    bricks_report = build(*scene, bricks);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir);
    scene.reset();
  }
  static inline fs::path dir;
  static inline std::unique_ptr<Scene> scene;
  static inline BuildReport whole_report, bricks_report;
};

TEST_F(BrickedBuild, BricksHoldTheInMemoryVoxelsExactly) {
  ASSERT_EQ(bricks_report.volumes.size(), 3u);
  for (size_t v = 0; v < 3; ++v) {
    const std::string name = whole_report.volumes[v].name;
    const VdbGrids whole = read_grids(dir / "whole" / (name + ".vdb"));
    ASSERT_TRUE(whole.density && whole.type && whole.material) << name;
    const BrickManifest m = read_brick_manifest(dir / "bricks" / name / "bricks.toml");
    EXPECT_EQ(m.volume, name);
    EXPECT_EQ(m.active_voxels, uint64_t(whole.density->activeVoxelCount())) << name;
    EXPECT_EQ(m.leaf_nodes, whole_report.volumes[v].leaf_nodes) << name;
    EXPECT_EQ(bricks_report.volumes[v].bricks, m.bricks.size());
    if (name == "ground") {
      EXPECT_EQ(m.bricks.size(), 4u) << "2 × 1 × 2 bricks of 256 voxels";
    }
    const auto d = whole.density->getConstAccessor();
    const auto t = whole.type->getConstAccessor();
    const auto mat = whole.material->getConstAccessor();
    uint64_t seen = 0, occupying = 0;
    for (const BrickEntry& b : m.bricks) {
      const VdbGrids g = read_grids(dir / "bricks" / name / b.file);
      ASSERT_TRUE(g.density && g.type && g.material) << b.file;
      EXPECT_EQ(uint64_t(g.density->activeVoxelCount()), b.active_voxels) << b.file;
      EXPECT_EQ(g.density->transform(), whole.density->transform()) << b.file;
      const Vec3i lo = b.blocks.lo * 8, hi = b.blocks.hi * 8 - Vec3i(1);
      const openvdb::CoordBBox box(openvdb::Coord(lo.x, lo.y, lo.z), openvdb::Coord(hi.x, hi.y, hi.z));
      const auto bt = g.type->getConstAccessor();
      const auto bm = g.material->getConstAccessor();
      for (auto it = g.density->cbeginValueOn(); it; ++it) {
        openvdb::CoordBBox vb;
        it.getBoundingBox(vb);
        for (auto c = vb.begin(); c; ++c) {
          const openvdb::Coord ijk = *c;
          ASSERT_TRUE(box.isInside(ijk)) << b.file << " " << ijk << " outside its blocks";
          ASSERT_TRUE(d.isValueOn(ijk)) << b.file << " " << ijk;
          ASSERT_EQ(*it, d.getValue(ijk)) << b.file << " " << ijk;
          ASSERT_EQ(bt.getValue(ijk), t.getValue(ijk)) << b.file << " " << ijk;
          ASSERT_EQ(bm.getValue(ijk), mat.getValue(ijk)) << b.file << " " << ijk;
          ASSERT_TRUE(bt.isValueOn(ijk) && bm.isValueOn(ijk)) << b.file << " " << ijk;
          occupying += model::occupies(bt.getValue(ijk));
          ++seen;
        }
      }
    }
    // disjoint bricks holding as many voxels as the whole, each equal to it: the whole
    EXPECT_EQ(seen, uint64_t(whole.density->activeVoxelCount())) << name;
    if (name == "ground") {
      EXPECT_GT(occupying, seen / 2);
    }
  }
}

TEST_F(BrickedBuild, ThePriorityOfTheGroundHoldsAcrossBricks) {
  // the deck's lower part lies in the ground: without the ground's parts baked beside each
  // deck brick, the bricked deck would hold voxels there; it holds as many as the whole one
  ASSERT_EQ(bricks_report.volumes[1].name, "deck");
  EXPECT_EQ(bricks_report.volumes[1].active_voxels, whole_report.volumes[1].active_voxels);
  BuildOptions alone;
  alone.out_dir = dir / "deck_alone";
  Scene s = *scene;
  s.volumes.erase(s.volumes.begin());  // no ground
  const BuildReport r = build(s, alone);
  ASSERT_EQ(r.volumes[0].name, "deck");
  EXPECT_GT(r.volumes[0].active_voxels, whole_report.volumes[1].active_voxels + 1000) << "the ground does displace the deck here";
}

TEST_F(BrickedBuild, InfoDescribesTheVolumeAndNamesMissingBricks) {
  const fs::path manifest = dir / "bricks" / "ground" / "bricks.toml";
  const std::string info = describe_bricks(manifest);
  EXPECT_NE(info.find(fmt::format("{} active voxels", bricks_report.volumes[0].active_voxels)), std::string::npos) << info;
  EXPECT_NE(info.find("4 of 4 bricks (2 × 1 × 2, 256 voxels a side)"), std::string::npos) << info;
  const fs::path copy = dir / "ground_copy";
  fs::copy(manifest.parent_path(), copy);
  fs::remove(copy / "ground_1_0_0.vdb");
  try {
    describe_bricks(copy / "bricks.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brick [1, 0, 0]: ground_1_0_0.vdb is missing"), std::string::npos) << e.what();
  }
}

// every field of a manifest is checked: the message names the file, the key and the range
TEST_F(BrickedBuild, AWrongManifestFieldIsNamed) {
  const fs::path manifest = dir / "bricks" / "ground" / "bricks.toml";
  std::stringstream ss;
  ss << std::ifstream(manifest).rdbuf();
  const std::string text = ss.str();
  const fs::path bad = dir / "bad.toml";
  const auto message = [&](const std::string& from, const std::string& to, const std::string& append = {}) {
    std::string t = text;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    std::ofstream(bad) << t << append;
    try {
      read_brick_manifest(bad);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("version = 1", "version = 1"), "accepted");
  EXPECT_NE(message("version = 1", "version = 2").find("version: must be an integer in [1, 1], got 2"), std::string::npos);
  EXPECT_NE(message("format = \"worldgen-bricks\"", "format = \"bricks\"").find("format"), std::string::npos);
  EXPECT_NE(message("brick_blocks = 32", "brick_blocks = 0").find("brick_blocks: must be an integer in [1, 4096], got 0"), std::string::npos);
  EXPECT_NE(message("blocks_lo = [0, 0, 32]", "blocks_lo = [0, 0, 31]").find("brick[1].blocks_lo: must be [0, 0, 32] for brick [0, 0, 1]"),
            std::string::npos);
  EXPECT_NE(message("file = \"ground_0_0_0.vdb\"", "file = \"../ground_0_0_0.vdb\"").find("brick[0].file: must name a file in the manifest's folder"),
            std::string::npos);
  EXPECT_NE(message("index = [1, 0, 1]", "index = [2, 0, 1]").find("brick[3].index: brick [2, 0, 1] outside the volume's [2, 1, 2] bricks"),
            std::string::npos);
  // the first brick listed again at the end
  const size_t first = text.find("[[brick]]"), second = text.find("[[brick]]", first + 1);
  const std::string again = text.substr(first, second - first);
  EXPECT_NE(message("format = ", "format = ", "\n" + again).find("bricks are listed once each"), std::string::npos);
  const std::string total = fmt::format("active_voxels = {}\n", bricks_report.volumes[0].active_voxels);
  EXPECT_NE(message(total, "active_voxels = 5\n").find("active_voxels: 5, but the bricks hold"), std::string::npos);
  EXPECT_NE(message("voxel_size = 10", "voxel_sise = 10").find("did you mean \"voxel_size\""), std::string::npos);
  EXPECT_NE(message("dims = [", "dims = [0.5, ").find("dims"), std::string::npos);
  const std::string m = message("leaf_nodes = ", "leaf_notes = ");
  EXPECT_NE(m.find(bad.string()), std::string::npos) << m;
}

// A scene's `kind = "vdb"` volume given a bricks.toml reads the bricks as one grid (what lets
// `render` and `build` take a bricked build as input): its bake is the bake of the in-memory
// build's .vdb of the same volume, voxel for voxel. (Reading four bricks in turn also caught
// delay-loaded grids reading each other's temporary files.)
TEST_F(BrickedBuild, AVdbVolumeReadsABrickManifestAsOneVolume) {
  const auto reread = [&](const fs::path& file, const std::string& out) {
    const Scene s = parse_scene(fmt::format(R"(
[world]
memory_budget_mib = 4096
[[material]]
name = "cloud"
sigma_s = 0.05
[[volume]]
name = "again"
kind = "vdb"
file = "{}"
min = [0, 0, 0]
max = [3000, 500, 2600]
voxel_size = 10
material = "cloud"
)", file.string()), dir / (out + ".toml"));
    BuildOptions o;
    o.out_dir = dir / out;
    o.bricks = false;
    build(s, o);
    return read_grids(dir / out / "again.vdb");
  };
  const VdbGrids from_bricks = reread(dir / "bricks" / "ground" / "bricks.toml", "from_bricks");
  const VdbGrids from_whole = reread(dir / "whole" / "ground.vdb", "from_whole");
  ASSERT_TRUE(from_bricks.density && from_whole.density);
  const BrickManifest m = read_brick_manifest(dir / "bricks" / "ground" / "bricks.toml");
  ASSERT_EQ(m.bricks.size(), 4u) << "the ground's 2 × 1 × 2 bricks";
  EXPECT_EQ(uint64_t(from_whole.density->activeVoxelCount()), m.active_voxels) << "the .vdb read back holds its own voxels";
  EXPECT_EQ(from_bricks.density->activeVoxelCount(), from_whole.density->activeVoxelCount());
  const auto w = from_whole.density->getConstAccessor();
  for (auto it = from_bricks.density->cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox vb;
    it.getBoundingBox(vb);
    for (auto c = vb.begin(); c; ++c) {
      ASSERT_TRUE(w.isValueOn(*c)) << *c;
      ASSERT_EQ(*it, w.getValue(*c)) << *c;
    }
  }
  // a manifest whose brick is gone is refused, naming the volume's key and the brick
  const fs::path copy = dir / "broken";
  fs::copy(dir / "bricks" / "ground", copy, fs::copy_options::recursive);
  fs::remove(copy / m.bricks.front().file);
  try {
    reread(copy / "bricks.toml", "from_broken");
    ADD_FAILURE() << "a missing brick must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("volume[0].file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(m.bricks.front().file), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wg::scene
