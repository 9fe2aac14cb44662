// Height maps in and out: 16-bit PNG (normalised), float EXR and TIFF (metres) round trips,
// the GeoTIFF DEM of the default scene through GDAL with its texel size in metres.
#include <worldgen/io/heightmap_io.h>

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg::io {
namespace {

namespace fs = std::filesystem;

std::vector<float> ramp(int nx, int nz) {
  std::vector<float> h(size_t(nx) * size_t(nz));
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) h[size_t(j) * size_t(nx) + size_t(i)] = float(100.0 + 3.0 * i + 0.5 * j * j);
  return h;
}

TEST(HeightmapIo, RoundTripsPngExrTiff) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_hm_{}", ::getpid());
  fs::create_directories(dir);
  const int nx = 37, nz = 23;
  const auto h = ramp(nx, nz);
  const float lo = h.front(), hi = h.back();
  for (const char* ext : {".png", ".exr", ".tif"}) {
    const fs::path f = dir / (std::string("h") + ext);
    write_heightmap(f, h, nx, nz);
    const model::HeightMap m = read_heightmap(f);
    ASSERT_EQ(m.width, nx);
    ASSERT_EQ(m.height, nz);
    for (int j = 0; j < nz; ++j)
      for (int i = 0; i < nx; ++i) {
        const float expect = std::string(ext) == ".png" ? (h[size_t(j) * nx + i] - lo) / (hi - lo) : h[size_t(j) * nx + i];
        ASSERT_NEAR(m.at(i, j), expect, std::string(ext) == ".png" ? 1.0f / 65535.0f : 1e-4f) << ext << " " << i << "," << j;
      }
    EXPECT_EQ(m.metres, std::string(ext) != ".png") << ext << ": integer images are normalised, float ones are metres";
  }
  EXPECT_THROW(write_heightmap(dir / "h.bmp", h, nx, nz), InputError);
  fs::remove_all(dir);
}

TEST(HeightmapIo, ReadsTheGeoTiffDemWithItsTexelSize) {
  const model::HeightMap m = read_heightmap(WG_SOURCE_DIR "/data/jacksboro_fault_dem.tif");
  EXPECT_EQ(m.width, 403);
  EXPECT_EQ(m.height, 344);
  EXPECT_TRUE(m.metres);
  EXPECT_EQ(m.min_value(), 236.0f);
  EXPECT_EQ(m.max_value(), 1076.0f);
  // 3 arc-seconds: 92.7 m north–south, 74.4 m east–west at 36.6° N
  EXPECT_NEAR(m.texel_size_z, 92.66, 0.1);
  EXPECT_NEAR(m.texel_size_x, 92.66 * std::cos(36.5896 * 3.14159265358979 / 180.0), 0.1);
}

TEST(HeightmapIo, UnreadableFilesAreInputErrors) {
  EXPECT_THROW(read_heightmap("/nonexistent/map.png"), InputError);
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_bad_{}.tif", ::getpid());
  { std::FILE* fp = std::fopen(f.c_str(), "wb"); std::fputs("II*\0garbage", fp); std::fclose(fp); }
  EXPECT_THROW(read_heightmap(f), InputError);
  fs::remove(f);
}

// An EXR of 16 777 217 × 2 texels (a fuzzing finding, fuzz/regressions/fuzz_heightmap):
// 134 MB of floats, but OpenImageIO decodes 256 rows at a time, 16 GiB. Refused by its header,
// naming the file and the bound.
TEST(HeightmapIo, ImagesTooWideToDecodeAreRefusedByTheirHeader) {
  const fs::path src = fs::path(WG_SOURCE_DIR) / "fuzz" / "regressions" / "fuzz_heightmap" / "exr-16777217-wide-decodes-256-rows-at-once";
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_wide_{}.exr", ::getpid());
  {
    std::FILE* in = std::fopen(src.c_str(), "rb");
    ASSERT_NE(in, nullptr) << src;
    std::FILE* out = std::fopen(f.c_str(), "wb");
    std::fgetc(in);  // the fuzz target's first byte picks the extension
    for (int c; (c = std::fgetc(in)) != EOF;) std::fputc(c, out);
    std::fclose(in);
    std::fclose(out);
  }
  try {
    read_heightmap(f);
    ADD_FAILURE() << "read";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(f.string()), std::string::npos) << what;
    EXPECT_NE(what.find("16777217 × 2"), std::string::npos) << what;
    EXPECT_NE(what.find("at most 1024 MiB"), std::string::npos) << what;
  }
  fs::remove(f);
}

}  // namespace
}  // namespace wg::io
