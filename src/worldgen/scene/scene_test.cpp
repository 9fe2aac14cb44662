// Scene files: stages, defaults, the insertion order, and every kind of mistake named by
// its key path (SCENE-FORMAT.md). The command-line tests repeat the mistakes end to end.
#include <worldgen/scene/scene.h>

#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>
#include <worldgen/scene/build.h>

namespace wg::scene {
namespace {

const std::string kBase = R"(
[world]
seed = 3
[[material]]
name = "fog"
sigma_s = 0.1
)";

std::string message_of(const std::string& text) {
  try {
    parse_scene(kBase + text, WG_SOURCE_DIR "/scenes/test.toml");
  } catch (const KeyError& e) {
    return e.key() + " | " + e.what();
  } catch (const InputError& e) {
    return std::string("(input) | ") + e.what();
  }
  return "accepted";
}

TEST(Scene, ParsesVolumesWithDefaultsAndBuiltinMaterials) {
  const Scene s = parse_scene(kBase + R"(
[[volume]]
name = "a"
kind = "constant"
min = [0, 0, 0]
max = [10, 10, 10]
voxel_size = 1.0
material = "fog"

[[volume]]
name = "b"
kind = "cloud_layer"
min = [0, 0, 0]
max = [100, 50, 100]
voxel_size = 2
priority = 5
)", "mem.toml");
  ASSERT_EQ(s.volumes.size(), 2u);
  EXPECT_EQ(s.world.seed, 3u);
  EXPECT_EQ(s.world.memory_budget_mib, 8192u);
  EXPECT_EQ(s.render.integrator, "raycast");
  EXPECT_EQ(s.camera.width, 640);
  const auto& cl = std::get<model::CloudLayerParams>(s.volumes[1].params);
  EXPECT_EQ(cl.y0, 0.0);
  EXPECT_EQ(cl.y1, 50.0);
  // clouds default to a material named "cloud", added when the file lacks it
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[size_t(cl.material)].name, "cloud");
  EXPECT_TRUE(s.materials[1].builtin);
  // higher priority is inserted first, ties keep file order
  const auto order = s.insertion_order();
  EXPECT_EQ(order[0]->name, "b");
  EXPECT_EQ(order[1]->name, "a");
  // seeds derive from world.seed and the volume's name
  EXPECT_NE(s.volumes[0].seed, s.volumes[1].seed);
}

struct BadCase {
  const char* what;
  const char* text;
  const char* key;  // the key path the message must name
};

const BadCase kBad[] = {
    {"unknown table", "[wrold]\nseed = 1\n", "wrold"},
    {"misspelled key", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_sise=0.1\n", "volume[0].voxel_sise"},
    {"wrong type", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size='0.1'\n", "volume[0].voxel_size"},
    {"negative voxel", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=-1\n", "volume[0].voxel_size"},
    {"missing voxel", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\n", "volume[0].voxel_size"},
    {"empty box", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,0,1]\nvoxel_size=0.1\n", "volume[0].max[1]"},
    {"unknown kind", "[[volume]]\nname='v'\nkind='smoke'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n", "volume[0].kind"},
    {"octaves range", "[[volume]]\nname='v'\nkind='cloud_layer'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n[volume.fbm]\noctaves=40\n", "volume[0].fbm.octaves"},
    {"weights range", "[[volume]]\nname='v'\nkind='cloud_layer'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n[volume.fbm]\noctaves=3\nweights=[0.5,1.5,0.2]\n", "volume[0].fbm.weights[1]"},
    {"zones too thick", "[[volume]]\nname='v'\nkind='cloud_layer'\nmin=[0,0,0]\nmax=[1,10,1]\nvoxel_size=0.1\nlower=6\nupper=6\n", "volume[0].upper"},
    {"missing heightmap", "[[volume]]\nname='v'\nkind='terrain'\nheightmap='nope.png'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n", "volume[0].heightmap"},
    {"unknown material", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\nmaterial='lava'\n", "volume[0].material"},
    {"duplicate name", "[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n[[volume]]\nname='v'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n", "volume[1].name"},
    {"bad rule slope", "[[volume]]\nname='v'\nkind='terrain'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n[[volume.rule]]\nmaterial='fog'\nslope=[50,10]\n", "volume[0].rule[0].slope"},
    {"zero fov", "[camera]\nfov=0\n", "camera.fov"},
    {"negative spp", "[render]\nspp=-1\n", "render.spp"},
    {"phase g", "[[material]]\nname='x'\nphase_g=1.0\n", "material[1].phase_g"},
    {"object without material", "[[object]]\nshape='sphere'\ncenter=[0,0,0]\nradius=1\n", "object[0].material"},
    {"unreadable mesh", "[[object]]\nshape='mesh'\nfile='missing.ply'\nmaterial='fog'\n", "object[0].file"},
    {"bad name", "[[volume]]\nname='../x'\nkind='constant'\nmin=[0,0,0]\nmax=[1,1,1]\nvoxel_size=0.1\n", "volume[0].name"},
};

TEST(Scene, EveryMistakeNamesItsKey) {
  for (const BadCase& c : kBad) {
    const std::string m = message_of(c.text);
    EXPECT_EQ(m.substr(0, m.find(" | ")), c.key) << c.what << ": " << m;
    EXPECT_NE(m.find("test.toml"), std::string::npos) << c.what << ": the message names the file: " << m;
  }
}

TEST(Scene, SyntaxErrorsGiveLineAndColumn) {
  const std::string m = message_of("[world\nseed = 1\n");
  EXPECT_NE(m.find("test.toml:7:7"), std::string::npos) << m;  // kBase has six lines
}

TEST(Scene, MemoryBudgetRefusedBeforeBaking) {
  const Scene s = parse_scene(kBase + R"(
[[volume]]
name = "big"
kind = "cloud_layer"
min = [0, 0, 0]
max = [4000, 400, 4000]
voxel_size = 1.0
)" + "\n", "budget.toml");
  Scene small = s;
  small.world.memory_budget_mib = 1024;
  try {
    instantiate(small);
    FAIL() << "a 6.4 G-voxel layer fit in 1 GiB";
  } catch (const BudgetError& e) {
    EXPECT_NE(std::string(e.what()).find("world.memory_budget_mib"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("big"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wg::scene

namespace wg::scene {
namespace {

// kind = "vdb": a grid written by one build is read back, fitted into another box, and baked
// onto the new lattice by the generic baker.
TEST(Scene, VdbVolumeImportsAGridFittedIntoItsBox) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_vdbimport_{}", ::getpid());
  fs::create_directories(dir);
  const Scene first = parse_scene(R"(
[[volume]]
name = "ball"
kind = "cumulus"
min = [0, 0, 0]
max = [40, 40, 40]
voxel_size = 1.0
flat_base = false
blobs = [{center = [20, 20, 20], radius = 15}]
B = 1.0
)", dir / "a.toml");
  BuildOptions opt;
  opt.out_dir = dir / "a";
  build(first, opt);
  const Scene second = parse_scene(R"(
[[volume]]
name = "copy"
kind = "vdb"
file = "a/ball.vdb"
fit = true
min = [100, 0, 100]
max = [180, 80, 180]
voxel_size = 2.0
)", dir / "b.toml");
  const World w = bake_world(second, {});
  ASSERT_EQ(w.volumes.size(), 1u);
  const auto& v = *w.volumes[0];
  // the ball's active voxels span [5, 35] m; fitted onto 80 m the scale is 8/3 and the
  // ball's centre maps to the new box's centre, its value F(≈0) = 1
  EXPECT_NEAR(v.at({140.0, 40.0, 140.0}).density, 1.0f, 0.01f);
  EXPECT_EQ(v.at({140.0, 40.0, 140.0}).type, int32_t(model::ElementType::Cloud));
  // the voxel centred at x = 167 m samples the source at 20 + 27·3/8 = 30.125 m: F(10.125/15)
  EXPECT_NEAR(v.at({167.0, 41.0, 141.0}).density, model::blob_field(std::sqrt(10.125 * 10.125 + 2 * 0.375 * 0.375), 15.0), 0.01);
  EXPECT_LT(v.at({179.0, 41.0, 141.0}).density, 0.01f);  // source r = 14.6 m: the edge of the ball
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wg::scene

namespace wg::scene {
namespace {

TEST(Scene, ProceduralTerrainStandsAtItsBaseHeight) {
  const Scene s = parse_scene(R"(
[[volume]]
name = "plain"
kind = "terrain"
min = [0, 100, 0]
max = [1000, 600, 1000]
voxel_size = 10
texel_size = 250
base_height = 220
)", "procedural.toml");
  const World w = bake_world(s, {});
  const auto* t = w.instances[0].terrain;
  ASSERT_NE(t, nullptr);
  EXPECT_DOUBLE_EQ(t->map_height(500.0, 500.0), 320.0);  // min.y + base_height
  // density = clamp(0.5 + d / (2 voxels)), d the depth below the surface at the voxel centre
  EXPECT_EQ(w.volumes[0]->at({500.0, 300.0, 500.0}).density, 1.0f);    // centre 305: d = 15
  EXPECT_FLOAT_EQ(w.volumes[0]->at({500.0, 310.0, 500.0}).density, 0.75f);  // centre 315: d = 5
  EXPECT_EQ(w.volumes[0]->at({500.0, 335.0, 500.0}).density, 0.0f);    // centre 335: d = −15
}

}  // namespace
}  // namespace wg::scene
