// Untrusted .vdb files (vdb_isolated.cpp): a sound file's grids come back through the child;
// the header checks refuse corrupt counts, lengths, offsets and types by name before OpenVDB
// reads them; the budget refuses a grid by its recorded size; a missing grid is named.
#include <worldgen/volume/grids_impl.h>

#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg::volume {
namespace {

namespace fs = std::filesystem;

struct VdbFile {
  fs::path path;
  std::string bytes;
  VdbFile() {
    ensure_openvdb();
    path = fs::temp_directory_path() / fmt::format("wg_untrusted_{}.vdb", ::getpid());
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName("density");
    auto acc = g->getAccessor();
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) acc.setValue(openvdb::Coord(i, j, 3), float(i + j));
    auto m = openvdb::Int32Grid::create(0);
    m->setName("material");
    m->tree().setValue(openvdb::Coord(1, 2, 3), 7);
    openvdb::io::File out(path.string());
    out.write({g, m});
    out.close();
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  ~VdbFile() { fs::remove(path); }
};

std::string refusal(const std::string& bytes) {
  try {
    check_vdb_header(bytes, "x.vdb");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(UntrustedVdb, SoundFileComesBackWhole) {
  VdbFile f;
  const std::string grid = "density";
  const UntrustedVdb all = read_untrusted_vdb(f.path, nullptr, 0);
  ASSERT_EQ(all.grids.size(), 2u);
  const UntrustedVdb one = read_untrusted_vdb(f.path, &grid, uint64_t(64) << 20);
  ASSERT_EQ(one.grids.size(), 1u);
  auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(one.grids[0]);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->activeVoxelCount(), 400);
  EXPECT_EQ(g->tree().getValue(openvdb::Coord(7, 5, 3)), 12.0f);
  EXPECT_NE(one.version.find("224"), std::string::npos) << one.version;
  EXPECT_EQ(refusal(f.bytes), "");
}

TEST(UntrustedVdb, MissingGridAndBudgetAreNamed) {
  VdbFile f;
  const std::string nope = "temperature";
  try {
    read_untrusted_vdb(f.path, &nope, 0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no grid named 'temperature' (grids: density, material)"), std::string::npos) << e.what();
  }
  const std::string grid = "density";
  try {
    read_untrusted_vdb(f.path, &grid, 1000);  // the grid's file_mem_bytes is several KiB
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("above the budget"), std::string::npos) << e.what();
  }
}

TEST(UntrustedVdb, HeaderChecksNameWhatIsWrong) {
  VdbFile f;
  const auto with = [&](size_t at, const void* v, size_t n) {
    std::string b = f.bytes;
    std::memcpy(b.data() + at, v, n);
    return refusal(b);
  };
  const uint32_t huge = 0x7fffffff;
  EXPECT_NE(refusal("junk").find("shorter than an OpenVDB header"), std::string::npos);
  EXPECT_NE(with(0, "PNG\0", 4).find("not an OpenVDB file"), std::string::npos);
  EXPECT_NE(with(8, &huge, 4).find("file format version 2147483647"), std::string::npos);
  // the grid count right after the file's metadata (an empty MetaMap: 4 bytes)
  const size_t meta = 8 + 4 + 8 + 1 + 36;
  int32_t count = 0;
  std::memcpy(&count, f.bytes.data() + meta, 4);
  ASSERT_EQ(count, 0) << "the test file has no file metadata";
  EXPECT_NE(with(meta, &huge, 4).find("the file's metadata claims 2147483647 entries"), std::string::npos);
  EXPECT_NE(with(meta + 4, &huge, 4).find("2147483647 grids claimed"), std::string::npos);
  // the first grid's name, then its type name's length
  const size_t name = meta + 8;
  EXPECT_EQ(f.bytes.substr(name + 4, 7), "density");
  EXPECT_NE(with(name, &huge, 4).find("a grid name at byte"), std::string::npos);
  const size_t type = name + 4 + 7;
  EXPECT_NE(with(type, &huge, 4).find("a grid type name at byte"), std::string::npos);
  EXPECT_NE(with(type + 4, "Tree_qqqqq", 10).find("unregistered type 'Tree_qqqqq_5_4_3'"), std::string::npos);
  // the grid's offsets: after the type name and the (empty) instance parent name
  const size_t offsets = type + 4 + 16 + 4;
  const int64_t past = int64_t(f.bytes.size()) + 100;
  EXPECT_NE(with(offsets + 16, &past, 8).find("claims bytes"), std::string::npos);
}

}  // namespace
}  // namespace wg::volume
