// Every input a fuzz target ever failed on (fuzz/regressions/<target>/) goes through the same
// reader as that target, in the normal suite and in the sanitized one (scripts/sanitize.sh):
// each is accepted or refused with an InputError naming the source, never a crash, another
// exception, or (under ASan/UBSan) a sanitizer report.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>
#include <worldgen/io/heightmap_io.h>
#include <worldgen/io/mesh_io.h>
#include <worldgen/scene/scene.h>
#include <worldgen/sim/model.h>
#include <worldgen/volume/grids_impl.h>

namespace wg {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> kept(const std::string& target) {
  std::vector<fs::path> out;
  const fs::path d = fs::path(WG_SOURCE_DIR) / "fuzz" / "regressions" / target;
  if (fs::is_directory(d))
    for (const auto& e : fs::directory_iterator(d))
      if (e.is_regular_file()) out.push_back(e.path());
  return out;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

fs::path scratch(const std::string& content, const std::string& ext) {
  const fs::path p = fs::temp_directory_path() / ("wg_kept_" + std::to_string(::getpid()) + ext);
  std::ofstream(p, std::ios::binary).write(content.data(), std::streamsize(content.size()));
  return p;
}

template <class F>
void accepted_or_refused(const fs::path& input, const std::string& source, F&& read) {
  try {
    read();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(source), std::string::npos) << input << ": " << e.what();
  }
}

TEST(FuzzRegressions, EveryKeptInputIsAcceptedOrRefused) {
  size_t n = 0;
  for (const auto& p : kept("fuzz_ply"))
    accepted_or_refused(p, "kept.ply", [&] { io::parse_mesh(bytes_of(p), io::MeshFormat::Ply, "kept.ply"); }), ++n;
  for (const auto& p : kept("fuzz_obj"))
    accepted_or_refused(p, "kept.obj", [&] { io::parse_mesh(bytes_of(p), io::MeshFormat::Obj, "kept.obj"); }), ++n;
  for (const auto& p : kept("fuzz_scene"))
    accepted_or_refused(p, "kept.toml", [&] { scene::parse_scene(bytes_of(p), "kept.toml"); }), ++n;
  for (const auto& p : kept("fuzz_vdb_header"))
    accepted_or_refused(p, "kept.vdb", [&] { volume::check_vdb_header(bytes_of(p), "kept.vdb"); }), ++n;
  for (const auto& p : kept("fuzz_vdb")) {
    const fs::path f = scratch(bytes_of(p), ".vdb");
    accepted_or_refused(p, f.string(), [&] { volume::read_untrusted_vdb(f, nullptr, uint64_t(256) << 20); });
    fs::remove(f);
    ++n;
  }
  static const char* const kExt[] = {".png", ".tif", ".exr", ".asc"};
  for (const auto& p : kept("fuzz_heightmap")) {
    const std::string b = bytes_of(p);
    if (b.empty()) continue;
    const fs::path f = scratch(b.substr(1), kExt[static_cast<unsigned char>(b[0]) % 4]);
    accepted_or_refused(p, f.string(), [&] { io::read_heightmap(f); });
    fs::remove(f);
    ++n;
  }
  {
    sim::ModelSetup set;
    set.shape = {4, 3, 2, 100.0, Vec3d(0.0)};
    set.lateral = sim::Lateral::Periodic;
    sim::Model m(set);
    for (const auto& p : kept("fuzz_state")) {
      try {
        m.restore(bytes_of(p));
      } catch (const std::invalid_argument&) {
      }
      ++n;
    }
  }
  EXPECT_GE(n, 1u) << "fuzz/regressions holds the findings so far";
}

}  // namespace
}  // namespace wg
