// Render jobs in windows: a render session's windows hold exactly the pixels of the one-call
// render (what worldgen.dask's tiles rely on), and the EXR it writes carries the scene's date,
// not the wall clock's.
#include <worldgen/scene/render_job.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg::scene {
namespace {

namespace fs = std::filesystem;

// a small cumulus over a plane under the physical sky on a given date, with air
const char* kScene = R"(
[world]
seed = 5
[camera]
position = [0, 300, -900]
look_at = [0, 300, 0]
fov = 40
width = 37
height = 21
[render]
spp = 3
[sky]
model = "physical"
latitude = 45.0
longitude = 7.0
date = 2026-06-21
time = 16:00:00
[[light]]
kind = "sun"
[atmosphere]
[[material]]
name = "cloud"
sigma_s = 0.05
[[material]]
name = "ground"
color = [0.3, 0.3, 0.2]
[[object]]
shape = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "ground"
[[volume]]
name = "puff"
kind = "cumulus"
min = [-200, 150, -200]
max = [200, 500, 200]
voxel_size = 10
blob_count = 6
radius = [60, 120]
material = "cloud"
)";

TEST(RenderJob, SessionWindowsAreTheWholeRendersPixels) {
  const Scene scene = parse_scene(kScene, WG_SOURCE_DIR "/scenes/window_test.toml");
  render::Film whole;
  RenderOptions o;
  o.film_out = &whole;
  render(scene, o);
  ASSERT_EQ(whole.width, 37);
  const RenderSession session(scene, {});
  ASSERT_EQ(session.width(), 37);
  ASSERT_EQ(session.height(), 21);
  std::vector<float> rgb(whole.rgb.size(), -1.0f);
  for (const render::PixelWindow w : {render::PixelWindow{0, 0, 16, 21}, render::PixelWindow{16, 0, 37, 9}, render::PixelWindow{16, 9, 37, 21}}) {
    render::RenderStats st;
    const render::Film f = session.render(w, st);
    ASSERT_EQ(f.width, w.width());
    ASSERT_EQ(f.height, w.height());
    EXPECT_EQ(f.spp, 3);
    for (int y = 0; y < f.height; ++y)
      std::memcpy(&rgb[(size_t(w.y0 + y) * 37 + size_t(w.x0)) * 3], &f.rgb[size_t(y) * size_t(f.width) * 3], size_t(f.width) * 3 * sizeof(float));
  }
  EXPECT_EQ(0, std::memcmp(rgb.data(), whole.rgb.data(), rgb.size() * sizeof(float)));
  double sum = 0;
  for (float v : whole.rgb) sum += double(v);
  EXPECT_GT(sum, 0.0) << "a lit image, not a black one";
  render::RenderStats st;
  EXPECT_THROW(session.render({30, 0, 38, 5}, st), InputError);
  // a time limit would stop each window at its own count of samples
  RenderOptions timed;
  timed.time = 2.0;
  EXPECT_THROW(RenderSession(scene, timed), InputError);
}

TEST(RenderJob, TheExrsCaptureDateIsTheScenes) {
  const Scene scene = parse_scene(kScene, WG_SOURCE_DIR "/scenes/window_test.toml");
  EXPECT_EQ(scene_datetime(scene), "2026:06:21 16:00:00");
  EXPECT_EQ(scene_datetime(scene, 9.0 * 3600.0 + 61.0), "2026:06:22 01:01:01");  // across midnight
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_render_job_{}", ::getpid());
  fs::create_directories(dir);
  render::Film f;
  f.width = 2;
  f.height = 1;
  f.rgb = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};
  write_render_outputs(scene, dir / "a.exr", f);
  std::ifstream in(dir / "a.exr", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("2026:06:21 16:00:00"), std::string::npos) << "the EXR's capDate attribute";
  f.rgb.pop_back();
  EXPECT_THROW(write_render_outputs(scene, dir / "b.exr", f), InputError);
  EXPECT_FALSE(fs::exists(dir / "b.exr"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wg::scene
