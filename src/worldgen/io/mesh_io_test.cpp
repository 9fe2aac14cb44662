// Meshes out and back in: binary PLY and OBJ round trips, ASCII PLY with polygons, and bad
// files rejected with the file named.
#include <worldgen/io/mesh_io.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg::io {
namespace {

namespace fs = std::filesystem;

TriangleMesh quad_pair() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0.5f, 1}, {1, 0.25f, 1}};
  m.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  m.indices = {0, 2, 1, 1, 2, 3};
  return m;
}

TEST(MeshIo, PlyAndObjRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_mesh_{}", ::getpid());
  fs::create_directories(dir);
  for (const char* name : {"m.ply", "m.obj"}) {
    write_mesh(dir / name, quad_pair());
    const TriangleMesh back = read_mesh(dir / name);
    const TriangleMesh ref = quad_pair();
    ASSERT_EQ(back.positions.size(), ref.positions.size()) << name;
    ASSERT_EQ(back.indices, ref.indices) << name;
    for (size_t i = 0; i < ref.positions.size(); ++i) {
      EXPECT_EQ(back.positions[i], ref.positions[i]) << name;
      EXPECT_EQ(back.normals[i], ref.normals[i]) << name;
    }
  }
  fs::remove_all(dir);
}

TEST(MeshIo, AsciiPlyPolygonsAreFanned) {
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_ascii_{}.ply", ::getpid());
  std::ofstream(f) << "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n1 1 0\n0.5 1.5 0\n0 1 0\n5 0 1 2 3 4\n";
  const TriangleMesh m = read_mesh(f);
  EXPECT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_TRUE(m.normals.empty());
  fs::remove(f);
}

TEST(MeshIo, BadMeshesNameTheFile) {
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_bad_{}.obj", ::getpid());
  std::ofstream(f) << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  try {
    read_mesh(f);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  fs::remove(f);
  EXPECT_THROW(read_mesh("/nonexistent/m.ply"), InputError);
  EXPECT_THROW(read_mesh(fs::temp_directory_path() / "m.stl"), InputError);
}

}  // namespace
}  // namespace wg::io
